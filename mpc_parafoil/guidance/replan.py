"""Re-planning in flight: when the vehicle or the wind has left the plan, plan again.

:class:`Replanner` checks the estimate against the plan being flown and calls
:func:`~mpc_parafoil.guidance.planning.plan` (rate-limited); each attempt is a
:class:`ReplanEvent`. Positions are ``[N, E, U]`` in m, angles rad clockwise from north, winds
north-east-up in m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance._common import Array, _vec3
from mpc_parafoil.guidance.approach import aim_point
from mpc_parafoil.guidance.energy import energy_state
from mpc_parafoil.guidance.envelope import GlideEnvelope, wind_triangle
from mpc_parafoil.guidance.geometry import path_geometry
from mpc_parafoil.guidance.plan import Plan
from mpc_parafoil.guidance.planner_settings import PlannerSettings
from mpc_parafoil.guidance.planning import plan
from mpc_parafoil.guidance.targets import Target
from mpc_parafoil.guidance.turn_budget import TurnBudget

__all__ = ["ReplanEvent", "Replanner"]


@dataclass(frozen=True)
class ReplanEvent:
    """One re-plan attempt.

    Attributes
    ----------
    time : float
        s.
    reason : str
        What triggered it.
    success : bool
        False when :func:`~mpc_parafoil.guidance.planning.plan` raised (the message is kept and
        the old plan flown on).
    message : str
        The planner's error, or ``""``.
    """

    time: float
    reason: str
    success: bool
    message: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form (``time_s``, ``reason``, ``success``, ``message``)."""
        return {"time_s": self.time, "reason": self.reason, "success": self.success,
                "message": self.message}


class Replanner:
    """Decide in flight when to re-plan, and do it (rate-limited).

    Triggers, checked in this order at each :meth:`update`: the (mean) wind differs from
    the plan's by more than ``wind_change``; the vehicle is more than ``max_deviation`` from
    its path point (at ``along``, or without it ``Gamma(h)``, the path point at its altitude);
    the brake authority the rest of the path
    needs (:func:`~mpc_parafoil.guidance.energy.energy_state`, when the autopilot's path
    position ``along`` is given) is outside :meth:`authority_band`. None is acted on less
    than ``min_replan_interval`` after the current plan was made or after the last attempt,
    nor below ``freeze_height`` above the path's end on the final.

    A re-plan starts at the vehicle's estimated position, with the air heading of the
    current path's track there (:meth:`start_heading`). Its finals are at most
    as long as the distance left to the target along the final track (less the release run
    and ``replan_final_length``), so a vehicle already on the final gets a shorter final with
    a pattern before it that takes up the energy. An energy re-plan is kept only when it
    brings the authority nearer ``target_authority`` (the middle of the band by default) than
    the path being flown.

    Parameters
    ----------
    settings : PlannerSettings
        Planner and re-planning settings.
    envelope : GlideEnvelope
        The vehicle's limits.
    target : GroundTarget or WindowTarget
        The target of every plan.
    budget : TurnBudget, optional
        Turn-rate budget of the new plans (default: the current plan's).
    """

    def __init__(self, settings: PlannerSettings, envelope: GlideEnvelope, target: Target,
                 budget: TurnBudget | None = None) -> None:
        if not isinstance(settings, PlannerSettings):
            raise GuidanceError(f"settings: expected PlannerSettings, "
                                f"got {type(settings).__name__}")
        self.settings, self.envelope, self.target = settings, envelope, target
        self.budget = budget
        self.events: list[ReplanEvent] = []
        self._last_attempt = -math.inf

    @property
    def count(self) -> int:
        """Number of successful re-plans."""
        return sum(e.success for e in self.events)

    def reason(self, estimate_position: npt.ArrayLike, wind: npt.ArrayLike, current_plan: Plan,
               along: float | None = None) -> str | None:
        """Why the current plan should be replaced, or ``None`` (no rate limit applied).

        Parameters
        ----------
        estimate_position : (3,) array
            Estimated ``[N, E, U]``, m.
        wind : (3,) array
            Mean wind, north-east-up, m/s (its vertical part is not planned with).
        current_plan : Plan
            The plan being flown.
        along : float, optional
            The vehicle's position along the path, m (the autopilot's); without it the
            energy is not checked.
        """
        s, p, w = self.settings, _vec3("estimate_position", estimate_position), _vec3("wind", wind)
        dw = float(np.hypot(*(w[:2] - current_plan.wind[:2])))
        if dw > s.wind_change:
            return f"wind changed by {dw:.2f} m/s"
        path = current_plan.path
        if along is None:
            dev, where = float(np.hypot(*(p[:2] - path.point_at(p[2])[:2]))), "at this altitude"
        else:  # off the track, whatever the height (the height is the energy's business)
            q = path_geometry(path).point_at_along(along)
            dev, where = float(np.hypot(p[0] - q[0], p[1] - q[1])), "here"
        if dev > s.max_deviation:
            return f"{dev:.1f} m from the path {where}"
        if along is not None:
            f = energy_state(path, along, p[2], self.envelope, w).authority
            lo, hi = self.authority_band(current_plan, along, w)
            if not lo <= f <= hi:
                return f"brake authority {f:.2f} outside [{lo:.2f}, {hi:.2f}]"
        return None

    def authority_band(self, current_plan: Plan, along: float, wind: Array
                       ) -> tuple[float, float]:
        """The brake authority accepted without re-planning at ``along``: within
        ``authority_tolerance`` of what the plan itself needs there (the plan's schedule at its
        own altitude), clipped to [0, 1]; on the final (``along`` past its entry), [0, 1]."""
        path, tol = current_plan.path, self.settings.authority_tolerance
        geo = path_geometry(path)
        s = float(np.clip(along, 0.0, geo.length))
        if s >= float(geo.cumulative[current_plan.legs[-1].first_segment]):
            return 0.0, 1.0
        own = float(geo.point_at_along(s)[2])
        f0 = energy_state(path, s, own, self.envelope, wind).authority
        return max(f0 - tol, 0.0), min(f0 + tol, 1.0)

    def final_lengths(self, position: Array, current_plan: Plan) -> tuple[float, ...]:
        """Finals a re-plan from ``position`` may use, longest first, m (empty: too close)."""
        s = self.settings
        u = np.array([math.cos(current_plan.final_track), math.sin(current_plan.final_track)])
        aim = aim_point(self.target)
        room = float((aim[:2] - position[:2]) @ u) - s.release_run
        wanted = (s.final_length, s.min_final_length, s.replan_final_length)
        out = tuple(L for L in dict.fromkeys(wanted) if L <= room - s.replan_final_length)
        if not out and room >= 2.0 * s.replan_final_length:
            out = (0.5 * room,)
        return out

    def start_heading(self, heading: float, current_plan: Plan, along: float | None,
                      wind: Array) -> float:
        """Heading a re-plan starts with, rad: the air heading that flies the current path's
        track at ``along`` in the mean wind at the plan's airspeed (the estimated heading
        swings with the gusts and the turns' oscillation), else ``heading``."""
        if along is None or not math.isfinite(current_plan.airspeed):
            return float(heading)
        chi = path_geometry(current_plan.path).track_at_along(along)
        try:
            return wind_triangle(chi, wind, current_plan.airspeed)[0]
        except GuidanceError:
            return float(heading)

    def update(self, t: float, estimate_position: npt.ArrayLike, heading: float,
               wind: npt.ArrayLike, current_plan: Plan, along: float | None = None) -> Plan:
        """The plan to fly from now on: ``current_plan`` or a new one.

        Parameters
        ----------
        t : float
            Time, s.
        estimate_position : (3,) array
            Estimated ``[N, E, U]``, m.
        heading : float
            Estimated heading, rad clockwise from north.
        wind : (3,) array
            Mean wind, north-east-up, m/s.
        current_plan : Plan
            The plan being flown.
        along : float, optional
            The vehicle's position along the current path, m (enables the energy trigger).

        Returns
        -------
        Plan
            A new plan (made at ``t``) when re-planning was due and succeeded, else
            ``current_plan``.
        """
        if not isinstance(current_plan, Plan):
            raise GuidanceError(f"current_plan: expected a Plan, "
                                f"got {type(current_plan).__name__}")
        if not math.isfinite(t):
            raise GuidanceError(f"t: expected a finite time in s, got {t}")
        s, p = self.settings, _vec3("estimate_position", estimate_position)
        if t - max(self._last_attempt, current_plan.time) < s.min_replan_interval:
            return current_plan
        if (p[2] <= current_plan.final_entry[2]
                and p[2] - current_plan.path.bottom < s.freeze_height):
            return current_plan
        why = self.reason(p, wind, current_plan, along)
        if why is None:
            return current_plan
        self._last_attempt = float(t)
        finals = self.final_lengths(p, current_plan)
        if not finals:
            self.events.append(ReplanEvent(float(t), why, False, "too close to the target"))
            return current_plan
        w = _vec3("wind", wind)
        psi = self.start_heading(heading, current_plan, along, w)
        try:
            new = plan(p, psi, self.target, self.envelope, w, s, time=t,
                       budget=self.budget or current_plan.budget, final_lengths=finals,
                       fallbacks=False)
        except GuidanceError as exc:
            self.events.append(ReplanEvent(float(t), why, False, str(exc)))
            return current_plan
        if along is not None and why.startswith("brake authority"):
            old = energy_state(current_plan.path, along, p[2], self.envelope, w).authority
            got = energy_state(new.path, 0.0, p[2], self.envelope, w).authority
            mid = s.target_authority
            if abs(got - mid) >= abs(old - mid):
                self.events.append(ReplanEvent(float(t), why, False,
                                               f"no plan nearer the target authority {mid:.2f} "
                                               f"(best {got:.2f})"))
                return current_plan
        self.events.append(ReplanEvent(float(t), why, True))
        return new
