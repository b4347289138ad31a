"""The turn-rate budget shared by the planner and the autopilots' references.

One object says how fast the vehicle may be asked to turn:

* ``controller_rate``: the most a heading reference may ask of a controller,
  ``fraction`` times the steady full-asymmetric-brake turn rate at the controller's design brake
  (0.8 x 17.7 deg/s = 14.2 deg/s for warg-2006 at ``delta_s = 0.5``, the cap the autopilots
  use today);
* ``plan_rate(brake)``: what the planner plans its turns with, at the planned brake: the smaller of
  ``controller_rate`` and ``fraction`` times the steady rate at that brake, divided by
  ``1 + margin`` so that a path flown off its plan (a gust, a late turn) can still be caught up
  within what the controller may do.

Turns are planned relative to the air: at a constant turn rate ``omega`` and horizontal
airspeed ``V`` the vehicle flies a circle of radius ``V / omega`` in the frame moving with
the wind, a trochoid over the ground, and needs the same turn rate on its upwind and its
downwind side. A ground circle would need ``(V + |w|)^2 / (V R)`` on its downwind side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from mpc_parafoil._checks import float_array, is_finite, short_repr
from mpc_parafoil.analysis.performance import performance
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance._common import Array

if TYPE_CHECKING:
    from mpc_parafoil.guidance.envelope import GlideEnvelope
    from mpc_parafoil.model import ParafoilModel

__all__ = ["TurnBudget"]


@dataclass(frozen=True)
class TurnBudget:
    """How fast the planner and the references may turn (module docstring).

    Attributes
    ----------
    delta_s : (K,) array
        Symmetric brakes at which the steady turn rate is known, increasing.
    steady_rate : (K,) array
        Steady turn rate at full asymmetric brake there, rad/s (> 0).
    fraction : float
        Share of the steady rate a controller may use, in (0, 1] (default 0.8: the autopilots'
        cap, which leaves the last fifth of the asymmetric brake for disturbances).
    margin : float
        Planner margin on the controller's rate, >= 0 (default 0.1: planned turns at 1/1.1 of
        what the controller may do, 12.9 deg/s for warg-2006).
    control_brake : float
        Symmetric brake at which ``controller_rate`` is taken (default 0.5, the design brake of
        the autopilots).
    turn_sink : (K,) array or None
        Extra sink of the steady full-asymmetric-brake turn at each brake, as a fraction of the
        straight glide's sink there (``s_turn / s - 1 >= 0``; ``None``: not known, turns planned
        at the straight glide's sink). A turn at the rate ``r`` sinks at
        ``s (1 + k (r / r_full)^2)`` (:meth:`sink_factor`).
    """

    delta_s: Array
    steady_rate: Array
    fraction: float = 0.8
    margin: float = 0.1
    control_brake: float = 0.5
    turn_sink: Array | None = None

    def __post_init__(self) -> None:
        ds, rate = float_array(self.delta_s), float_array(self.steady_rate)
        if (ds is None or rate is None or ds.ndim != 1 or ds.shape != rate.shape or ds.size == 0
                or not np.all(np.isfinite(ds)) or np.any(np.diff(ds) <= 0)
                or not np.all(np.isfinite(rate) & (rate > 0))):
            raise GuidanceError(
                f"TurnBudget: expected increasing brakes and as many positive steady turn rates "
                f"in rad/s, got {short_repr(self.delta_s)} and {short_repr(self.steady_rate)}")
        object.__setattr__(self, "delta_s", ds)
        object.__setattr__(self, "steady_rate", rate)
        if self.turn_sink is not None:
            k = float_array(self.turn_sink)
            if k is None or k.shape != ds.shape or not np.all(np.isfinite(k) & (k >= 0)):
                raise GuidanceError(
                    f"TurnBudget.turn_sink: expected None or {ds.size} extra sink fractions "
                    f">= 0 (one per brake), got {short_repr(self.turn_sink)}")
            object.__setattr__(self, "turn_sink", k)
        checks = (("fraction", 0.0 < self.fraction <= 1.0 if is_finite(self.fraction) else False,
                   "in (0, 1]"),
                  ("margin", self.margin >= 0.0 if is_finite(self.margin) else False,
                   "a number >= 0"),
                  ("control_brake", 0.0 <= self.control_brake <= 1.0
                   if is_finite(self.control_brake) else False, "in [0, 1]"))
        for name, ok, expected in checks:
            if not ok:
                raise GuidanceError(f"TurnBudget.{name}: expected {expected}, "
                                    f"got {short_repr(getattr(self, name))}")

    @classmethod
    def from_model(cls, model: ParafoilModel, brakes: tuple[float, ...] = (0.0, 0.25, 0.5, 0.75,
                                                                          1.0),
                   **kwargs: Any) -> TurnBudget:
        """Trim the steady turn at full asymmetric brake (``delta_a = 1``) at each brake (the
        model's :class:`~mpc_parafoil.analysis.performance.Performance`: trimmed once per
        model, so every plan and re-plan of a flight shares them)."""
        perf = performance(model)
        turns = [perf.trim(float(b), 1.0) for b in brakes]
        rates = [abs(float(tp.turn_rate)) for tp in turns]
        sink = [max(float(tp.sink_rate) / float(perf.trim(float(b), 0.0).sink_rate) - 1.0, 0.0)
                for b, tp in zip(brakes, turns, strict=True)]
        kwargs.setdefault("turn_sink", np.asarray(sink))
        return cls(np.asarray(brakes, dtype=float), np.asarray(rates), **kwargs)

    @classmethod
    def from_envelope(cls, envelope: GlideEnvelope, **kwargs: Any) -> TurnBudget:
        """From the single largest turn rate of an envelope (taken at every brake)."""
        if not envelope.max_turn_rate > 0.0:
            raise GuidanceError(
                "envelope: expected turn performance (a positive max_turn_rate) to size the "
                f"turns, got {envelope.max_turn_rate} rad/s (build it with "
                "GlideEnvelope.from_polar(polar, turns), or give a TurnBudget)")
        return cls(np.array([0.0]), np.array([envelope.max_turn_rate]), **kwargs)

    def steady(self, brake: float) -> float:
        """Steady full-aileron turn rate at a brake (linear in brake, held beyond the ends)."""
        return float(np.interp(brake, self.delta_s, self.steady_rate))

    @property
    def controller_rate(self) -> float:
        """Largest turn rate a reference may ask, rad/s."""
        return self.fraction * self.steady(self.control_brake)

    def plan_rate(self, brake: float) -> float:
        """Turn rate of the planned turns at a planned brake, rad/s."""
        return min(self.controller_rate, self.fraction * self.steady(brake)) / (1.0 + self.margin)

    def sink_factor(self, rate: float, brake: float) -> float:
        """Sink of a steady turn at ``rate`` (rad/s) over the straight glide's at a brake:
        ``1 + k (rate / steady)^2`` (1 without ``turn_sink``)."""
        if self.turn_sink is None:
            return 1.0
        k = float(np.interp(brake, self.delta_s, self.turn_sink))
        return 1.0 + k * (float(rate) / self.steady(brake)) ** 2

    def air_radius(self, airspeed: float, brake: float) -> float:
        """Radius in the air of a planned turn at a horizontal airspeed (m/s) and brake, m."""
        return float(airspeed) / self.plan_rate(brake)

    def to_dict(self) -> dict[str, Any]:
        """JSON form (deg/s)."""
        return {"controller_rate_deg_s": math.degrees(self.controller_rate),
                "fraction": self.fraction, "margin": self.margin,
                "control_brake": self.control_brake,
                "steady_rate_deg_s": np.degrees(self.steady_rate).tolist(),
                "delta_s": self.delta_s.tolist()}
