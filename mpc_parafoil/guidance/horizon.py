"""What the references share over a prediction horizon: its checks, the vehicle's progress
along the path at the wind-triangle ground speed, headings unwrapped from the current one, and
the frozen array form of a reference.

Distances along the path in m, times s, speeds m/s, angles rad clockwise from north.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.geometry import PathGeometry
from mpc_parafoil.guidance.inputs import (
    VehicleInput,
    check_along_range,
    fly_track,
    wind_triangle_xy,
    wrap_near,
)
from mpc_parafoil.guidance.lookahead_settings import LookaheadSettings
from mpc_parafoil.guidance.path import PathPoint

__all__ = [
    "advance_along",
    "along_window",
    "arrays_to_dict",
    "check_horizon",
    "check_settings",
    "freeze_arrays",
    "locate_vehicle",
    "time_to_end",
    "track_ground_speed",
    "unwrap_from",
]

Array = npt.NDArray[np.float64]


def arrays_to_dict(obj: Any) -> dict[str, Any]:
    """JSON form of a reference dataclass: arrays as lists, non-finite scalars as ``None``.

    Parameters
    ----------
    obj : dataclass instance
        A reference (its fields are arrays, strings, integers or floats).
    """
    out: dict[str, Any] = {}
    for name in obj.__dataclass_fields__:
        value = getattr(obj, name)
        if isinstance(value, np.ndarray):
            out[name] = value.tolist()
        elif isinstance(value, str | int):
            out[name] = value
        else:
            out[name] = float(value) if math.isfinite(value) else None
    return out


def freeze_arrays(obj: Any) -> None:
    """Replace each array field of a frozen dataclass by a read-only float copy.

    Parameters
    ----------
    obj : dataclass instance
        A reference, from its ``__post_init__``.
    """
    for name in obj.__dataclass_fields__:
        value = getattr(obj, name)
        if isinstance(value, np.ndarray):
            arr = np.array(value, dtype=float)
            arr.flags.writeable = False
            object.__setattr__(obj, name, arr)


def check_horizon(dt: float, n: int) -> tuple[float, int]:
    """The horizon's step and number of steps, checked.

    Parameters
    ----------
    dt : float
        Step, s (finite, > 0).
    n : int
        Number of steps (>= 1).
    """
    if not (isinstance(dt, int | float | np.floating) and math.isfinite(dt) and dt > 0.0):
        raise GuidanceError(f"dt: expected a finite step > 0 s, got {dt!r}")
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise GuidanceError(f"n: expected an integer number of steps >= 1, got {n!r}")
    return float(dt), int(n)


def check_settings(settings: LookaheadSettings | None) -> LookaheadSettings:
    """The lookahead settings, checked; ``None`` gives the defaults.

    Parameters
    ----------
    settings : LookaheadSettings or None
        The tuning.
    """
    settings = LookaheadSettings() if settings is None else settings
    if not isinstance(settings, LookaheadSettings):
        raise GuidanceError(f"settings: expected LookaheadSettings, got {type(settings).__name__}")
    return settings


def along_window(geo: PathGeometry, settings: LookaheadSettings) -> float:
    """Half-width in distance along the path of the altitude window, m.

    Parameters
    ----------
    geo : PathGeometry
        The path (its largest required glide ratio).
    settings : LookaheadSettings
        The locating window, m of altitude.
    """
    return settings.locate_altitude_window * max(geo.max_glide_ratio, 1.0)


def locate_vehicle(geo: PathGeometry, veh: VehicleInput, settings: LookaheadSettings,
                   along_range: object = None) -> PathPoint:
    """The vehicle's path point: the closest within ``settings.locate_altitude_window`` of its
    altitude and, with ``along_range`` (checked by
    :func:`~mpc_parafoil.guidance.inputs.check_along_range`), within that range along the path.

    Parameters
    ----------
    geo : PathGeometry
        The path.
    veh : VehicleInput
        The checked estimate.
    settings : LookaheadSettings
        Its locating window.
    along_range : (lo, hi) or None
        Distances along the path, m.
    """
    pn, pe, pu = veh.position.tolist()
    return geo._s.by_altitude(pn, pe, pu, settings.locate_altitude_window,
                              check_along_range(along_range))


def track_ground_speed(track: float, wind: Array, wn: float, we: float, airspeed: float,
                       where: str) -> float:
    """Wind-triangle ground speed along ``track`` (:func:`fly_track`'s, and its errors), m/s.

    Parameters
    ----------
    track : float
        Ground track, rad clockwise from north.
    wind : (3,) array
        NEU m/s.
    wn, we : float
        Its north and east components, m/s.
    airspeed : float
        Horizontal airspeed, m/s.
    where : str
        What asked, for the message.
    """
    out = wind_triangle_xy(track, wn, we, airspeed)
    if out is None:
        out = fly_track(track, wind, airspeed, where)
    return out[1]


def advance_along(geo: PathGeometry, s: float, dt: float, wind: Array, airspeed: float,
                  where: str) -> float:
    """Distance along the path after ``dt`` s at the wind-triangle ground speed of each
    segment, joints crossed exactly; held at the path's end, m.

    Parameters
    ----------
    geo : PathGeometry
        The path.
    s : float
        Start, m along the path.
    dt : float
        s.
    wind : (3,) array
        NEU m/s.
    airspeed : float
        Horizontal airspeed, m/s.
    where : str
        What asked, for the message.
    """
    seg = geo._s
    cum, total = seg.cum, seg.total
    wn, we = float(wind[0]), float(wind[1])
    remaining = dt
    while remaining > 1e-12 and s < total - 1e-9:
        vg = track_ground_speed(seg.track(s), wind, wn, we, airspeed, where)
        joint = cum[bisect_right(cum, s + 1e-9)]
        to_joint = joint - s
        if vg * remaining <= to_joint:
            return min(s + vg * remaining, total)
        s = joint
        remaining -= to_joint / vg
    return min(s, total)


def time_to_end(geo: PathGeometry, s: float, wind: Array, airspeed: float) -> float:
    """Time from ``s`` to the path's end at the wind-triangle ground speed of each segment, s.

    Parameters
    ----------
    geo : PathGeometry
        The path.
    s : float
        Start, m along the path.
    wind : (3,) array
        NEU m/s.
    airspeed : float
        Horizontal airspeed, m/s.
    """
    seg = geo._s
    cum, t = seg.cum, 0.0
    wn, we = float(wind[0]), float(wind[1])
    while s < seg.total - 1e-9:
        vg = track_ground_speed(seg.track(s), wind, wn, we, airspeed, "position reference")
        joint = cum[bisect_right(cum, s + 1e-9)]
        t += (joint - s) / vg
        s = joint
    return t


def unwrap_from(angles: Array, start: float | None) -> Array:
    """Angles made continuous, each within ``pi`` of the one before, the first of ``start``.

    Parameters
    ----------
    angles : (N,) array
        rad.
    start : float or None
        rad; ``None`` puts the first angle in ``[-pi, pi)``.
    """
    out: list[float] = []
    ref = start
    for a in np.asarray(angles, dtype=float).tolist():
        ref = wrap_near(a, ref)
        out.append(ref)
    return np.array(out, dtype=float)
