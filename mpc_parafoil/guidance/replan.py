"""Re-planning in flight: when the vehicle or the wind has left the plan, plan again.

:class:`Replanner` checks the estimate against the plan being flown and calls
:func:`~mpc_parafoil.guidance.planning.plan` (rate-limited); each attempt is a
:class:`ReplanEvent`. Positions are ``[N, E, U]`` in m, angles rad clockwise from north, winds
north-east-up in m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance._common import _vec3
from mpc_parafoil.guidance.envelope import GlideEnvelope, glide_limits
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


class Replanner:
    """Decide in flight when to re-plan, and do it (rate-limited).

    Triggers, checked in this order at each :meth:`update`: the wind estimate differs from
    the plan's by more than ``wind_change``; the vehicle is more than ``max_deviation`` from
    ``Gamma(h)`` (the path point at its altitude); the ground glide ratio needed to rejoin the
    path at ``Gamma(h - rejoin_drop)`` is outside the envelope in the estimated wind. None is
    acted on less than ``min_replan_interval`` after the current plan was made or after the
    last attempt, nor on the final approach below ``freeze_height`` above the path's end.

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

    def reason(self, estimate_position: npt.ArrayLike, wind: npt.ArrayLike, current_plan: Plan
               ) -> str | None:
        """Why the current plan should be replaced, or ``None`` (no rate limit applied).

        Parameters
        ----------
        estimate_position : (3,) array
            Estimated ``[N, E, U]``, m.
        wind : (3,) array
            Estimated wind, north-east-up, m/s.
        current_plan : Plan
            The plan being flown.
        """
        s, p, w = self.settings, _vec3("estimate_position", estimate_position), _vec3("wind", wind)
        dw = float(np.hypot(*(w[:2] - current_plan.wind[:2])))
        if dw > s.wind_change:
            return f"wind changed by {dw:.2f} m/s"
        path = current_plan.path
        dev = float(np.hypot(*(p[:2] - path.point_at(p[2])[:2])))
        if dev > s.max_deviation:
            return f"{dev:.1f} m from the path at this altitude"
        aim = path.point_at(p[2] - s.rejoin_drop)
        d = aim[:2] - p[:2]
        need = float(np.hypot(*d)) / max(p[2] - aim[2], 1e-9)
        lo, hi = glide_limits(self.envelope, [math.atan2(d[1], d[0])], w)[0]
        if not lo <= need <= hi:
            return (f"rejoin glide ratio {need:.2f} outside [{lo:.2f}, {hi:.2f}]"
                    if math.isfinite(lo) else "rejoin track cannot be held in this wind")
        return None

    def update(self, t: float, estimate_position: npt.ArrayLike, heading: float,
               wind: npt.ArrayLike, current_plan: Plan) -> Plan:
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
            Estimated wind, north-east-up, m/s.
        current_plan : Plan
            The plan being flown.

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
        why = self.reason(p, wind, current_plan)
        if why is None:
            return current_plan
        self._last_attempt = float(t)
        try:
            new = plan(p, heading, self.target, self.envelope, wind, s, time=t,
                       budget=self.budget or current_plan.budget)
        except GuidanceError as exc:
            self.events.append(ReplanEvent(float(t), why, False, str(exc)))
            return current_plan
        self.events.append(ReplanEvent(float(t), why, True))
        return new
