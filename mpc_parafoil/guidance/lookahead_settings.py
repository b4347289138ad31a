"""Tuning of the lookahead guidance: :class:`LookaheadSettings` (``k a``, minimum distance,
locating window), shared by the lookahead command, the path geometry and the references.

Distances in m.
"""

from __future__ import annotations

from dataclasses import dataclass

from mpc_parafoil._checks import is_finite, short_repr
from mpc_parafoil.errors import GuidanceError

__all__ = ["LookaheadSettings"]


@dataclass(frozen=True)
class LookaheadSettings:
    """Tuning of the lookahead guidance.

    Attributes
    ----------
    lookahead_altitude : float
        The seed's ``k a``, m: the aim point is ``Gamma(h - k a)``. On a path of glide ratio
        ``G`` the aim point is ``L = k a G`` ahead, and pursuit of it closes a cross-track error
        with the time constant ``L / V_g``; with a heading response of time constant ``tau`` the
        loop is ``tau y'' + y' + (V / L) y = 0``, damping ``zeta = 0.5 sqrt(L / (V tau))``. The
        default 10 m gives, on a path flown at the warg-2006 trim glide ratio 2.76 and 9.3 m/s,
        ``L = 27.6 m`` (3 s to the aim point) and ``zeta = 0.86`` for ``tau = 1 s``: well
        damped, and corners are cut by about ``L``. Halving it (with a minimum distance below
        13.8 m) makes the loop under-damped (``zeta = 0.61``); doubling it doubles the corner
        cutting.
    min_lookahead_distance : float
        m, the aim point is at least this far along the path beyond the vehicle's closest point.
        Keeps the pursuit damped on steep segments (``G = 1.5`` gives ``k a G = 15 m`` only) and
        the aim point ahead when the vehicle is high. The default 20 m gives ``zeta >= 0.73``
        at 9.3 m/s with ``tau = 1 s``.
    locate_altitude_window : float
        m, the closest path point is searched among path points within this altitude of the
        vehicle. It must exceed the altitude errors worth tracking and stay below half the
        altitude a spiral path loses per turn, or the turns cannot be told apart. The
        tightest still-air turn of warg-2006 (rigid6, full asymmetric brake: radius 24.7 m,
        9.7 m/s, sink 3.9 m/s, ground glide 2.5) loses 62 m per turn, so the default 25 m
        separates the turns of any spiral the vehicle can fly; an altitude error of more
        than 25 m is a case for re-planning, not for tracking.
    """

    lookahead_altitude: float = 10.0
    min_lookahead_distance: float = 20.0
    locate_altitude_window: float = 25.0

    def __post_init__(self) -> None:
        for name, low, strict in (("lookahead_altitude", 0.0, True),
                                  ("min_lookahead_distance", 0.0, False),
                                  ("locate_altitude_window", 0.0, True)):
            value = getattr(self, name)
            ok = is_finite(value) and (value > low if strict else value >= low)
            if not ok:
                rel = ">" if strict else ">="
                raise GuidanceError(f"LookaheadSettings.{name}: expected a finite value "
                                    f"{rel} {low} m, got {short_repr(value)}")
            object.__setattr__(self, name, float(value))

    def to_dict(self) -> dict[str, float]:
        """JSON form, m."""
        return {"lookahead_altitude": self.lookahead_altitude,
                "min_lookahead_distance": self.min_lookahead_distance,
                "locate_altitude_window": self.locate_altitude_window}
