"""What would make an out-of-reach release reachable: the planner's refusal message.

A release is *within reach* of the planner when, for some final track, final length (the
preferred and the shortest) and planned brake up to ``max_brake``, the shortest air-frame path
(:meth:`~mpc_parafoil.guidance.air_path.AirProblem.shortest_length`) is no longer than the
air-path length the altitude gives (:func:`~mpc_parafoil.guidance.approach.approach`). The
suggestion is found by bisection on each change alone: the release moved up, moved towards the
target along the straight line, and the wind scaled down (its component against the line from
the release to the target is reported).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from mpc_parafoil.guidance._common import Array, _deg
from mpc_parafoil.guidance.approach import aim_point, approach, final_tracks
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.guidance.planner_settings import PlannerSettings
from mpc_parafoil.guidance.targets import Target, WindowTarget
from mpc_parafoil.guidance.turn_budget import TurnBudget

__all__ = ["gap_message", "reach_suggestion", "within_reach"]

_BISECTIONS = 24


def within_reach(p0: Array, heading: float, target: Target, envelope: GlideEnvelope, w: Array,
                 s: PlannerSettings, budget: TurnBudget) -> bool:
    """True when some final track, final length and brake reaches (module docstring)."""
    for final_length in dict.fromkeys((s.final_length, s.min_final_length)):
        for chi_f in final_tracks(target, p0, w, s):
            for brake in np.linspace(0.0, s.max_brake, 16):
                ap = approach(p0, heading, target, envelope, w, s, budget, chi_f, final_length,
                              float(brake))
                if ap is not None and ap.problem.shortest_length() <= ap.problem.length:
                    return True
    return False


def _smallest(ok: Callable[[float], bool], lo: float, hi: float) -> float | None:
    """Smallest x in [lo, hi] with ok(x), assuming ok is monotone; None if not ok(hi)."""
    if not ok(hi):
        return None
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def _line(p0: Array, target: Target) -> tuple[Array, float, float, Array]:
    """The aim point, the horizontal distance (m) and the height (m) of the release above it,
    and the unit vector ``[N, E]`` from the release towards it."""
    aim = aim_point(target)
    d = aim[:2] - p0[:2]
    dist = float(np.hypot(*d))
    return aim, dist, float(p0[2] - aim[2]), d / dist if dist > 0 else np.array([1.0, 0.0])


def reach_suggestion(p0: Array, heading: float, target: Target, envelope: GlideEnvelope,
                     w: Array, s: PlannerSettings, budget: TurnBudget) -> str:
    """The refusal message: what is out of reach and the change that brings it in reach."""
    _, dist, height, u = _line(p0, target)

    def reach(p: Array, wind: Array) -> bool:
        return within_reach(p, heading, target, envelope, wind, s, budget)

    changes = []
    up = _smallest(lambda dh: reach(p0 + np.array([0.0, 0.0, dh]), w), 0.0, 2000.0)
    if up is not None:
        changes.append(f"at least {math.ceil(up)} m higher")
    if dist > s.min_final_length:
        near = _smallest(lambda dd: reach(np.array([*(p0[:2] + dd * u), p0[2]]), w), 0.0,
                         dist - s.min_final_length)
        if near is not None:
            changes.append(f"{math.ceil(near)} m closer")
    head = float(-(w[:2] @ u)) + 0.0
    head = 0.0 if abs(head) < 5e-3 else head
    text = " or ".join(changes) if changes else "no change of height or distance alone"
    if head > 0.0:
        scale = _smallest(lambda c: reach(p0, (1.0 - c) * w), 0.0, 1.0)
        if scale is not None:
            text += (f", or with a headwind component below "
                     f"{math.floor(10 * head * (1.0 - scale)) / 10:.1f} m/s")
    return (f"target: expected it within reach, got {dist:.1f} m away with {height:.1f} m of "
            f"altitude in the wind {np.round(w, 2).tolist()} m/s (headwind component "
            f"{head:.2f} m/s on the bearing {_deg(math.atan2(u[1], u[0])):.0f} deg): no brake up "
            f"to {s.max_brake:g} with turns of {math.degrees(budget.plan_rate(s.max_brake)):.1f}"
            f" deg/s in the air reaches a final; release {text}")


def _orbit_fits(p0: Array, heading: float, target: Target, envelope: GlideEnvelope, w: Array,
                s: PlannerSettings, budget: TurnBudget) -> bool:
    """Some brake has the length of the shortest path plus one full orbit."""
    for chi_f in final_tracks(target, p0, w, s)[:1]:
        for brake in np.linspace(0.0, s.max_brake, 16):
            ap = approach(p0, heading, target, envelope, w, s, budget, chi_f, s.final_length,
                          float(brake))
            if ap is not None and (ap.problem.shortest_length() + 2 * math.pi * ap.problem.radius
                                   <= ap.problem.length):
                return True
    return False


def _straight_fits(p0: Array, heading: float, target: Target, envelope: GlideEnvelope,
                   w: Array, s: PlannerSettings, budget: TurnBudget) -> bool:
    """At the steepest planned brake the shortest path is at least as long as the air path the
    altitude needs (the preferred final track, either final length): the release is then no
    longer too high for a path without a loop."""
    chi_f = final_tracks(target, p0, w, s)[0]
    for final_length in dict.fromkeys((s.final_length, s.min_final_length)):
        ap = approach(p0, heading, target, envelope, w, s, budget, chi_f, final_length,
                      float(s.max_brake))
        if ap is not None and ap.problem.shortest_length() >= ap.problem.length:
            return True
    return False


def _verified(plans: Callable[[float], bool] | None, start: float | None, hi: float
              ) -> float | None:
    """The smallest change from ``start`` on (found by the geometric criterion, a lower bound)
    after which ``plans`` plans: ``start`` itself, or the first of steps doubling from 5 m
    that plans, bisected back towards the last that did not (to a quarter of the step); ``None``
    when none up to ``hi`` plans. Without ``plans``, ``start`` as it is."""
    if plans is None or start is None or plans(start):
        return start
    lo, step = start, 5.0
    while lo < hi:
        x = min(lo + step, hi)
        if plans(x):
            for _ in range(2):
                mid = 0.5 * (lo + x)
                lo, x = (lo, mid) if plans(mid) else (mid, x)
            return x
        lo, step = x, 2.0 * step
    return None


def _burn_hints(p0: Array, heading: float, target: Target, envelope: GlideEnvelope, w: Array,
                s: PlannerSettings, budget: TurnBudget,
                plans: Callable[[Array], bool] | None = None) -> list[str]:
    """The changes that take the excess height away instead: the release moved away from the
    target along the line to it, or lower (bisection, to 0.1 m, on the shortest path at the
    steepest planned brake; then, with ``plans``, moved on until the planner plans there:
    that the shortest path is long enough does not make a pattern of it fit)."""
    _, _, drop, u = _line(p0, target)
    out = []

    def farther(dd: float) -> Array:
        return np.array([*(p0[:2] - dd * u), p0[2]])

    def lower(dh: float) -> Array:
        return p0 - np.array([0.0, 0.0, dh])

    far = _smallest(lambda dd: _straight_fits(farther(dd), heading, target, envelope, w, s,
                                              budget), 0.0, 2000.0)
    far = _verified(None if plans is None else lambda dd: plans(farther(dd)), far, 2000.0)
    if far is not None:
        out.append(f"{math.ceil(far)} m farther out")
    top = max(drop - 1.0, 0.0)
    low = _smallest(lambda dh: _straight_fits(lower(dh), heading, target, envelope, w, s,
                                              budget), 0.0, top)
    low = _verified(None if plans is None else lambda dh: plans(lower(dh)), low, top)
    if low is not None and low > 0.0:
        out.append(f"{math.ceil(low)} m lower")
    return out


def _gap_lengths(p0: Array, heading: float, target: Target, envelope: GlideEnvelope,
                 w: Array, s: PlannerSettings, budget: TurnBudget
                 ) -> tuple[float, float, float, float] | None:
    """At the brake whose need is nearest the shortest path (16 brakes, the final track of
    preference, the shortest final): the brake, the air path the descent needs, the
    shortest path and the orbit's length, m."""
    best = None
    chi_f = final_tracks(target, p0, w, s)[0]
    for brake in np.linspace(0.0, s.max_brake, 16):
        ap = approach(p0, heading, target, envelope, w, s, budget, chi_f, s.min_final_length,
                      float(brake))
        if ap is None or not math.isfinite(ap.problem.shortest_length()):
            continue
        excess = ap.problem.length - ap.problem.shortest_length()
        if excess >= 0.0 and (best is None or excess < best[0]):
            best = (excess, float(brake), ap.problem.length, ap.problem.shortest_length(),
                    2.0 * math.pi * ap.problem.radius)
    return None if best is None else best[1:]


def gap_message(p0: Array, heading: float, target: Target, envelope: GlideEnvelope, w: Array,
                s: PlannerSettings, budget: TurnBudget, searched: bool = True,
                plans: Callable[[Array], bool] | None = None) -> str:
    """The refusal of a release in a pattern gap (within reach of the shortest path, but no
    path of the families between it and a full orbit has the length). When the full rate and
    the turns' extra sink were ``searched`` too, as out of reach: a path of bounded curvature
    between two poses this close cannot be stretched by more than a few metres without
    turning through a full circle, and the release is too low for that circle; else as a
    pattern gap of the planner. Names the height that fits a full orbit, and the release
    moved farther out or lower by the least that the shortest path at the steepest planned
    brake needs, moved on until ``plans`` (the planner's regular search from the moved
    release, when given) plans there."""
    if not searched:
        return _pattern_gap(p0, heading, target, envelope, w, s, budget)
    full = replace(budget, margin=0.0)
    up = _smallest(lambda dh: _orbit_fits(p0 + np.array([0.0, 0.0, dh]), heading, target,
                                          envelope, w, s, full), 0.0, 2000.0)
    _, dist, height, _ = _line(p0, target)
    where = f" clear of the facade by {s.facade_clearance:g} m" if isinstance(
        target, WindowTarget) else ""
    lengths = _gap_lengths(p0, heading, target, envelope, w, s, full)
    why = ("" if lengths is None else
           f" (at brake {lengths[0]:.2f} the descent needs {lengths[1]:.0f} m of air path, the "
           f"shortest path to a {s.min_final_length:g} m final is {lengths[2]:.0f} m and a full "
           f"orbit adds {lengths[3]:.0f} m)")
    options = [f"at least {b}" for b in _burn_hints(p0, heading, target, envelope, w, s, full,
                                                    plans)]
    if up:
        options.append(f"at least {math.ceil(up)} m higher (room for a full orbit)")
    hint = "release " + (" or ".join(options) if options else "higher")
    return (f"target: expected it within reach, got {dist:.1f} m away with {height:.1f} m of "
            f"altitude in the wind {(np.round(w, 2) + 0.0).tolist()} m/s: too high for the "
            f"shortest paths and too low for a full orbit, with turns of "
            f"{math.degrees(full.controller_rate):.1f} deg/s or less and their extra sink no "
            f"path{where} of a vehicle with this minimum turn radius has the length the "
            f"altitude needs{why}; {hint}")


def _pattern_gap(p0: Array, heading: float, target: Target, envelope: GlideEnvelope, w: Array,
                 s: PlannerSettings, budget: TurnBudget) -> str:
    up = _smallest(lambda dh: _orbit_fits(p0 + np.array([0.0, 0.0, dh]), heading, target,
                                          envelope, w, s, budget), 0.0, 2000.0)
    where = f" clear of the facade by {s.facade_clearance:g} m" if isinstance(
        target, WindowTarget) else ""
    hint = f"; release at least {math.ceil(up)} m higher (room for a full orbit)" if up else ""
    return (f"plan: expected a pattern{where} that burns the altitude with turns of "
            f"{math.degrees(budget.controller_rate):.1f} deg/s or less, got none: the release is "
            f"too high for the shortest paths and their S-turns and too low for a full orbit "
            f"(a pattern gap of a vehicle with a minimum turn radius){hint}")
