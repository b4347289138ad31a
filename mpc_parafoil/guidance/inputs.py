"""What the guidance reads of the vehicle: the checked estimate, airspeed and wind, the wind
triangle on floats, and headings unwrapped near the current one.

Angles are rad clockwise from north; positions ``[N, E, U]`` in m; winds north-east-up in m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.envelope import wind_triangle
from mpc_parafoil.world.navigation import Estimate

__all__ = [
    "VehicleInput",
    "check_airspeed",
    "check_along_range",
    "fly_track",
    "vehicle_input",
    "wind_triangle_xy",
    "wrap_near",
]

Array = npt.NDArray[np.float64]

TWO_PI = 2.0 * math.pi


def wrap_near(angle: float, reference: float | None) -> float:
    """``angle`` shifted by a multiple of ``2 pi`` to lie within ``[-pi, pi)`` of ``reference``.

    Parameters
    ----------
    angle : float
        rad.
    reference : float or None
        rad; ``None`` wraps to ``[-pi, pi)``.
    """
    ref = 0.0 if reference is None else reference
    return ref + (angle - ref + math.pi) % TWO_PI - math.pi


def check_along_range(along_range: object) -> tuple[float, float] | None:
    """``along_range`` as ``(lo, hi)`` floats in m along the path, or ``None``.

    Parameters
    ----------
    along_range : (lo, hi) or None
        Finite, ``lo <= hi``.
    """
    if along_range is None:
        return None
    try:
        lo, hi = (float(v) for v in along_range)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        raise GuidanceError(f"along_range: expected (lo, hi) in m along the path, "
                            f"got {along_range!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise GuidanceError(f"along_range: expected finite lo <= hi in m, got ({lo}, {hi})")
    return lo, hi


@dataclass(frozen=True)
class VehicleInput:
    """The parts of an estimate the guidance uses (internal).

    Attributes
    ----------
    t : float
        s.
    position : (3,) array
        NEU, m.
    heading : float or None
        rad, ``None`` when only a position was given.
    wind : (3,) array
        NEU, m/s.
    """

    t: float
    position: Array
    heading: float | None
    wind: Array


_STATE_NAMES = ("pN", "pE", "pU", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")


def vehicle_input(estimate: Estimate | npt.ArrayLike, wind: npt.ArrayLike | None
                  ) -> VehicleInput:
    """Check and unpack an :class:`Estimate`, a (12,) model state or a (3,) position.

    Parameters
    ----------
    estimate : Estimate or (12,) or (3,) array
        The vehicle.
    wind : (2,) or (3,) array or None
        NEU m/s; ``None`` takes the estimate's wind (still air for an array).
    """
    t = 0.0
    est_wind: Array | None = None
    if isinstance(estimate, Estimate):
        t = float(estimate.t)
        x = np.asarray(estimate.x, dtype=float).ravel()
        est_wind = np.asarray(estimate.wind, dtype=float).ravel()
        if x.size != 12:
            raise GuidanceError(f"estimate.x: expected 12 states, got {x.size}")
        if not math.isfinite(t):
            raise GuidanceError(f"estimate.t: expected a finite time in s, got {t}")
    else:
        try:
            x = np.asarray(estimate, dtype=float).ravel()
        except (TypeError, ValueError) as exc:
            raise GuidanceError(f"estimate: expected an Estimate, a (12,) state or a (3,) "
                                f"position N, E, U in m, got {estimate!r}") from exc
        if x.size not in (3, 12):
            raise GuidanceError(f"estimate: expected an Estimate, a (12,) state or a (3,) "
                                f"position N, E, U in m, got {x.size} values")
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        names = ", ".join(_STATE_NAMES[i] for i in bad)
        raise GuidanceError(f"estimate: expected finite values, got {x[bad].tolist()} in {names}")
    if wind is None:
        w = np.zeros(3) if est_wind is None else est_wind
        source = "estimate.wind"
    else:
        w = np.asarray(wind, dtype=float).ravel()
        source = "wind"
    if w.size not in (2, 3) or not np.all(np.isfinite(w)):
        raise GuidanceError(f"{source}: expected 2 or 3 finite values N, E(, U) in m/s, "
                            f"got {w.tolist()}")
    w3 = np.zeros(3)
    w3[: w.size] = w
    heading = float(x[5]) if x.size == 12 else None
    return VehicleInput(t=t, position=x[:3].copy(), heading=heading, wind=w3)


def check_airspeed(horizontal_airspeed: float | None) -> float:
    """Validate the horizontal airspeed (m/s) and return it as a float.

    Parameters
    ----------
    horizontal_airspeed : float or None
        m/s.
    """
    v = horizontal_airspeed
    if isinstance(v, bool) or not (isinstance(v, int | float | np.floating)
                                   and math.isfinite(v) and v > 0.0):
        raise GuidanceError(f"horizontal_airspeed: expected a finite value > 0 m/s, got {v!r}")
    return float(v)


def wind_triangle_xy(track: float, wind_n: float, wind_e: float, airspeed: float
                     ) -> tuple[float, float] | None:
    """:func:`wind_triangle` on floats, the same arithmetic; ``None`` where it would raise.

    Parameters
    ----------
    track : float
        Desired ground track, rad.
    wind_n, wind_e : float
        Wind north and east, m/s.
    airspeed : float
        Horizontal airspeed, m/s (> 0).
    """
    if not (math.isfinite(track) and math.isfinite(wind_n) and math.isfinite(wind_e)):
        return None
    c, s = math.cos(track), math.sin(track)
    w_t = wind_n * c + wind_e * s
    w_n = wind_n * -s + wind_e * c
    if abs(w_n) >= airspeed:
        return None
    ground = math.sqrt(airspeed**2 - w_n**2) + w_t
    if ground <= 0.0:
        return None
    return track - math.asin(w_n / airspeed), ground


def fly_track(track: float, wind: Array, airspeed: float, where: str) -> tuple[float, float]:
    """:func:`wind_triangle` with the failure explained in the guidance's terms.

    Parameters
    ----------
    track : float
        Desired ground track, rad.
    wind : (3,) array
        NEU m/s.
    airspeed : float
        Horizontal airspeed, m/s.
    where : str
        What asked, for the message.
    """
    if airspeed > 0.0 and len(wind) >= 2:
        out = wind_triangle_xy(track, float(wind[0]), float(wind[1]), airspeed)
        if out is not None:
            return out
    try:
        return wind_triangle(track, wind, airspeed)
    except GuidanceError as exc:
        raise GuidanceError(
            f"{where}: the estimated wind {np.round(wind[:2], 2).tolist()} m/s "
            f"({float(np.hypot(*wind[:2])):.2f} m/s) is stronger than the horizontal airspeed "
            f"{airspeed:.2f} m/s allows on the desired track; {exc}"
        ) from exc
