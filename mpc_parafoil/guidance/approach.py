"""The final approach and the air-frame problem of one planned brake.

:func:`approach` places the final (``final_length`` on the final track at the ground glide of
the planned brake, ending on a ground target or ``window_overshoot`` past a window) and turns
the rest of the descent into an :class:`~mpc_parafoil.guidance.air_path.AirProblem`;
:func:`final_tracks` lists the final tracks a target allows; :func:`brake_part` is one brake's
straight glide and turn radius (also the two-brake fallback's parts). Positions ``[N, E, U]``
in m, angles rad clockwise from north, winds north-east-up in m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpc_parafoil.guidance._common import TWO_PI, Array, _t
from mpc_parafoil.guidance.air_path import AirProblem
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.guidance.planner_settings import PlannerSettings
from mpc_parafoil.guidance.targets import Target, WindowTarget
from mpc_parafoil.guidance.turn_budget import TurnBudget

__all__ = ["Approach", "BrakePart", "aim_point", "approach", "brake_part", "final_tracks"]


@dataclass(frozen=True)
class Approach:
    """The air-frame problem of one final track, final length and brake, and its final.

    Attributes
    ----------
    problem : AirProblem
        The air-frame path problem.
    brake, airspeed, sink : float
        Planned brake, its horizontal airspeed and sink, m/s.
    chi_f, glide_final : float
        Final track (rad) and its ground glide ratio.
    final_entry : (3,) array
        ``[N, E, U]`` of the final entry, m.
    ends : tuple of (3,) arrays
        The aim point (and the overshoot point of a window).
    """

    problem: AirProblem
    brake: float
    airspeed: float
    sink: float
    chi_f: float
    glide_final: float
    final_entry: Array  # ground [N, E, U]
    ends: tuple[Array, ...]  # aim point (and the overshoot point of a window)


@dataclass(frozen=True)
class BrakePart:
    """One planned brake's straight glide and turns.

    Attributes
    ----------
    brake : float
        Symmetric brake.
    speed, sink : float
        Horizontal airspeed and sink of the straight glide there, m/s (the polar, linear in
        brake between its rows).
    radius : float
        Air radius of a planned turn there, m (:meth:`TurnBudget.air_radius`).
    """

    brake: float
    speed: float
    sink: float
    radius: float


def brake_part(envelope: GlideEnvelope, budget: TurnBudget, brake: float) -> BrakePart:
    """The straight glide and the turn radius of a planned brake."""
    v = float(np.interp(brake, envelope.delta_s, envelope.horizontal_speed))
    sink = float(np.interp(brake, envelope.delta_s, envelope.sink_rate))
    return BrakePart(float(brake), v, sink, budget.air_radius(v, brake))


def aim_point(target: Target) -> Array:
    return target.centre if isinstance(target, WindowTarget) else target.position


def approach(p0: Array, psi0: float, target: Target, envelope: GlideEnvelope, w: Array,
             s: PlannerSettings, budget: TurnBudget, chi_f: float, final_length: float,
             brake: float, turn_sink: bool = False) -> Approach | None:
    """The air-frame problem at one brake (``None`` when the final track cannot be held or the
    release is below the final entry); with ``turn_sink`` its turns sink faster than the
    straight glide by the budget's :meth:`~TurnBudget.sink_factor` at the planned rate (the
    end is then placed for the time of a straight glide; :func:`planning.search` moves it to
    the time of the path found)."""
    part = brake_part(envelope, budget, brake)
    v, sink = part.speed, part.sink
    u = _t(chi_f)
    w_n, w_t = float(w[:2] @ np.array([-u[1], u[0]])), float(w[:2] @ u)
    if abs(w_n) >= v or math.sqrt(v * v - w_n * w_n) + w_t <= 0.0:
        return None
    psi_f = chi_f - math.asin(w_n / v)
    g_f = (math.sqrt(v * v - w_n * w_n) + w_t) / sink
    aim = aim_point(target)
    fe = np.array([*(aim[:2] - final_length * u), aim[2] + final_length / g_f])
    ends = [np.array(aim, dtype=float)]
    if isinstance(target, WindowTarget):
        ends.append(np.array([*(aim[:2] + s.window_overshoot * u),
                              aim[2] - s.window_overshoot / g_f]))
    drop = float(p0[2] - fe[2])
    if drop <= 0.0:
        return None
    t_total = drop / sink
    pb = AirProblem(start=p0[:2].copy(), psi0=psi0, run=s.release_run,
                    end=fe[:2] - w[:2] * t_total, psi_f=psi_f,
                    radius=part.radius, length=v * t_total,
                    turn_sink=(budget.sink_factor(budget.plan_rate(brake), brake) - 1.0
                               if turn_sink else 0.0))
    return Approach(pb, brake, v, sink, chi_f, g_f, fe, tuple(ends))


def final_tracks(target: Target, p0: Array, wind: Array, settings: PlannerSettings
                 ) -> list[float]:
    """Final tracks to try, in order of preference, rad: a window's approach track; a ground
    target's given track, or into the wind (straight in from the release in calm air), then
    30, 60, ... 180 deg either side."""
    if isinstance(target, WindowTarget):
        return [target.approach_track]
    if target.final_track_deg is not None:
        return [math.radians(target.final_track_deg) % TWO_PI]
    d = target.position[:2] - p0[:2]
    if math.hypot(wind[0], wind[1]) >= settings.calm_wind:
        first = math.atan2(-wind[1], -wind[0])
    else:
        first = math.atan2(d[1], d[0]) if np.hypot(*d) > 1e-9 else 0.0
    steps = [0.0, *(sign * a for a in range(30, 180, 30) for sign in (1, -1)), 180.0]
    return [(first + math.radians(a)) % TWO_PI for a in steps]
