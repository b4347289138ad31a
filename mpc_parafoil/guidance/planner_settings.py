"""Settings of the path planner and of re-planning (:class:`PlannerSettings`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

from mpc_parafoil._checks import is_finite, is_integer, short_repr
from mpc_parafoil.errors import GuidanceError

__all__ = ["PlannerSettings"]

_Rule = tuple[str, Callable[[Any], bool]]
_POS: _Rule = ("a positive number", lambda v: v > 0.0)
_NONNEG: _Rule = ("a number >= 0", lambda v: v >= 0.0)
_INTEGERS = ("polygon_sides", "max_loops")


@dataclass(frozen=True)
class PlannerSettings:
    """Settings of :func:`~mpc_parafoil.guidance.planning.plan` and of
    :class:`~mpc_parafoil.guidance.replan.Replanner` (lengths in m, times in s).

    Attributes
    ----------
    margin : float
        Fraction by which every segment's ground glide range is shrunk at both ends for a
        regular plan (default 0.05); a plan that needs the unmargined range is a last resort.
    final_length : float
        Preferred final approach length, m (default 60: about 5 heading-loop time constants of
        ~1.2 s at the fastest still-air ground speed 9.3 m/s).
    min_final_length : float
        Shortest final tried when the preferred one does not fit, m (default 30, <=
        ``final_length``).
    max_brake : float
        Largest symmetric brake the planner plans with, in (0, 1] (default 0.75: the rest is
        left to the controller).
    window_overshoot : float
        Length of the final beyond the facade plane, m (default 3).
    facade_clearance : float
        Smallest distance outside the facade plane of everything before the final, m
        (default 10).
    release_run : float
        Straight run at the release heading before the first turn, m of air path (default 5: about
        0.7 s for the canopy to settle, short so that it does not push the first turn
        past a close final entry).
    polygon_sides : int
        Waypoints per full turn in the air, 8 to 720 (default 36, i.e. 10 deg of heading each).
    max_loops : int
        Most full orbits tried, 0 to 1000 (default 30).
    calm_wind : float
        Horizontal wind below which a ground target is approached straight in, m/s
        (default 0.25).
    min_replan_interval : float
        Shortest time between two re-plans, s (default 1: the energy is managed at 1 Hz).
    wind_change : float
        Change of the wind estimate that triggers a re-plan, m/s (default 1).
    max_deviation : float
        Horizontal distance from ``Gamma(h)`` that triggers a re-plan, m (default 30).
    freeze_height : float
        No re-plan on the final approach below this height above the path's end, m (default 6:
        the last ~2 s, left to the brake and the heading loop).
    authority_tolerance : float
        How far the brake authority the rest of the path needs
        (:class:`~mpc_parafoil.guidance.energy.EnergyState`) may drift from what the plan
        itself needs at that point before the energy is re-planned, in (0, 1] (default 0.25:
        a quarter of the brake's range; on the final only a brake that cannot make it on its
        own, authority outside [0, 1], triggers).
    replan_final_length : float
        Shortest final of a re-plan from inside the final approach, m (default 15: the final
        entry moves ahead of the vehicle and the pattern before it takes the energy).
    wind_time_constant : float
        Time constant of the mean wind the re-plans use
        (:class:`~mpc_parafoil.guidance.mean_wind.MeanWindEstimator`), s (default 5).
    target_authority : float
        Brake authority the plans aim for, in (0, 1) (0 the best ground glide, 1 the steepest;
        default 0.5, the middle: as much brake to stretch the glide as to steepen it). Above
        the middle a plan keeps more of the brake for a vehicle that sinks faster than
        planned; a vehicle that sinks slower can still burn altitude by re-planning.
    """

    margin: float = 0.05
    final_length: float = 60.0
    min_final_length: float = 30.0
    max_brake: float = 0.75
    window_overshoot: float = 3.0
    facade_clearance: float = 10.0
    release_run: float = 5.0
    polygon_sides: int = 36
    max_loops: int = 30
    calm_wind: float = 0.25
    min_replan_interval: float = 1.0
    wind_change: float = 1.0
    max_deviation: float = 30.0
    freeze_height: float = 6.0
    authority_tolerance: float = 0.25
    replan_final_length: float = 15.0
    wind_time_constant: float = 5.0
    target_authority: float = 0.5

    def __post_init__(self) -> None:
        rules: dict[str, _Rule] = {
            "margin": ("in [0, 0.5)", lambda v: 0.0 <= v < 0.5),
            "final_length": _POS, "min_final_length": _POS,
            "max_brake": ("in (0, 1]", lambda v: 0.0 < v <= 1.0),
            "window_overshoot": _POS, "facade_clearance": _NONNEG, "release_run": _NONNEG,
            "polygon_sides": ("an integer in [8, 720]", lambda v: 8 <= v <= 720),
            "max_loops": ("an integer in [0, 1000]", lambda v: 0 <= v <= 1000),
            "calm_wind": _NONNEG,
            "min_replan_interval": _NONNEG, "wind_change": _POS, "max_deviation": _POS,
            "freeze_height": _NONNEG,
            "authority_tolerance": ("in (0, 1]", lambda v: 0.0 < v <= 1.0),
            "replan_final_length": _POS, "wind_time_constant": _POS,
            "target_authority": ("in (0, 1)", lambda v: 0.0 < v < 1.0),
        }
        for f in fields(self):
            value = getattr(self, f.name)
            expected, ok = rules[f.name]
            good_type = is_integer(value) if f.name in _INTEGERS else is_finite(value)
            if not good_type or not ok(value):
                raise GuidanceError(f"PlannerSettings.{f.name}: expected {expected}, "
                                    f"got {short_repr(value)}")
        if self.min_final_length > self.final_length:
            raise GuidanceError(f"PlannerSettings.min_final_length: expected at most "
                                f"final_length = {self.final_length:g} m, "
                                f"got {self.min_final_length:g} m")
