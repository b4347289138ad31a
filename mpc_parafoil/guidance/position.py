"""Position references over a horizon: :func:`position_reference`, the path points a
position-tracking NMPC should pass.

Positions ``[N, E, U]`` m, distances along the path m, times s, tracks rad clockwise from north.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.geometry import PathGeometry, path_geometry
from mpc_parafoil.guidance.horizon import (
    advance_along,
    arrays_to_dict,
    check_horizon,
    check_settings,
    freeze_arrays,
    locate_vehicle,
    time_to_end,
    track_ground_speed,
    unwrap_from,
)
from mpc_parafoil.guidance.inputs import (
    VehicleInput,
    check_airspeed,
    vehicle_input,
)
from mpc_parafoil.guidance.lookahead_settings import LookaheadSettings
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.world.navigation import Estimate

__all__ = ["PositionReference", "position_reference"]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class PositionReference:
    """Where the vehicle should be over a horizon (see :func:`position_reference`).

    Attributes
    ----------
    times : (N,) array
        ``t0 + k dt`` for ``k = 1..N``, s.
    positions : (N, 3) array
        Path points ``[N, E, U]`` to be at, m; ``U`` is the desired altitude.
    along : (N,) array
        Their distance along the path, m (clipped at the path's length).
    altitude : (N,) array
        Desired altitude (the path's altitude there), m.
    track : (N,) array
        Path track there, rad, continuous with the current heading.
    ground_speed : (N,) array
        Ground speed along the path there, m/s.
    predicted_altitude : (N,) array
        Altitude the vehicle will have descending at ``sink_rate`` in the vertical wind, m.
    altitude_error : (N,) array
        ``predicted_altitude - altitude``, m (positive: the vehicle will be high, its glide is
        better than the path's).
    t0 : float
        Time of the estimate, s.
    """

    times: Array
    positions: Array
    along: Array
    altitude: Array
    track: Array
    ground_speed: Array
    predicted_altitude: Array
    altitude_error: Array
    t0: float

    def __post_init__(self) -> None:
        freeze_arrays(self)

    def to_dict(self) -> dict[str, Any]:
        """JSON form in SI units (s, rad, m, m/s)."""
        return arrays_to_dict(self)


def _roll_out(path: PathDatabase, geo: PathGeometry, veh: VehicleInput, airspeed: float,
              s0: float, dt: float, n: int, extend: bool
              ) -> tuple[list[tuple[float, float, float]], list[float], list[float], list[float]]:
    """:func:`position_reference`'s ``n`` steps from ``s0`` (m along the path): the positions,
    distances along, tracks and ground speeds; past the end held or (``extend``) extended."""
    seg = geo._s
    s = s0
    total = seg.total
    chi_end = seg.end_track
    last = path.waypoints[-1] - path.waypoints[-2]
    end_dir = (math.cos(chi_end), math.sin(chi_end),
               float(last[2] / max(float(np.hypot(last[0], last[1])), 1e-9)))
    wn, we = float(veh.wind[0]), float(veh.wind[1])
    where = "position reference"
    vg_end = track_ground_speed(chi_end, veh.wind, wn, we, airspeed, where)
    positions: list[tuple[float, float, float]] = []
    alongs: list[float] = []
    tracks: list[float] = []
    speeds: list[float] = []
    for _ in range(n):
        if extend and s >= total - 1e-9:
            s += vg_end * dt
        else:
            s_new = advance_along(geo, s, dt, veh.wind, airspeed, where)
            if extend and s_new >= total - 1e-9:
                # the time left of the step after reaching the end, flown on the final track
                t_left = dt - time_to_end(geo, s, veh.wind, airspeed)
                s_new = total + vg_end * max(t_left, 0.0)
            s = s_new
        on = min(s, total)
        qn, qe, qu = seg.point(on)
        beyond = max(s - total, 0.0)
        positions.append((qn + end_dir[0] * beyond, qe + end_dir[1] * beyond,
                          qu + end_dir[2] * beyond))
        chi = seg.track(on)
        alongs.append(s)
        tracks.append(chi)
        speeds.append(track_ground_speed(chi, veh.wind, wn, we, airspeed, where))
    return positions, alongs, tracks, speeds


def position_reference(
    path: PathDatabase,
    estimate: Estimate | npt.ArrayLike,
    wind: npt.ArrayLike | None,
    horizontal_airspeed: float,
    sink_rate: float,
    dt: float,
    n: int,
    *,
    settings: LookaheadSettings | None = None,
    beyond_end: Literal["hold", "extend"] = "hold",
    along_range: tuple[float, float] | None = None,
) -> PositionReference:
    """Path points the vehicle should be at over the horizon.

    From the vehicle's closest path point, the reference advances along the path at the
    ground speed of the wind triangle on each segment's track, ``s[k] = s[k-1] + V_g dt``, and
    descends with the path (its glide ratio): the desired altitude is the path's altitude at
    ``s[k]``. The vehicle's own descent at ``sink_rate`` gives ``predicted_altitude`` and the
    altitude error the horizon will end with. Past the path's end the reference holds the end
    point (``beyond_end="hold"``) or goes on along the last segment's track and slope at its
    ground speed (``"extend"``: a vehicle flies through a window, it does not stop in it; a
    horizon that reaches past the end then asks for the same straight final, not a halt).

    Parameters
    ----------
    path : PathDatabase
        The path.
    estimate : Estimate or (12,) or (3,) array
        The navigation estimate, a model state or a position ``[N, E, U]``, m.
    wind : (2,) or (3,) array or None
        Estimated wind, north-east(-up), m/s; ``None`` takes the estimate's wind.
    horizontal_airspeed : float
        m/s.
    sink_rate : float
        Still-air sink rate of the vehicle, m/s, positive down (e.g. ``TrimPoint.sink_rate``).
    dt : float
        Step of the horizon, s.
    n : int
        Number of steps.
    settings : LookaheadSettings, optional
        Only its locating window is used.
    beyond_end : {"hold", "extend"}
        What the reference does past the path's end.
    along_range : (lo, hi), optional
        Distances along the path, m, that the vehicle's path point is searched within (as in
        :func:`~mpc_parafoil.guidance.lookahead.lookahead_command`).

    Returns
    -------
    PositionReference

    Raises
    ------
    GuidanceError
        For ``n < 1``, ``dt <= 0``, a non-finite estimate or wind, an airspeed or sink rate
        ``<= 0``, or a wind stronger than the airspeed allows on a segment of the path.
    """
    dt, n = check_horizon(dt, n)
    airspeed = check_airspeed(horizontal_airspeed)
    if not (isinstance(sink_rate, int | float | np.floating) and math.isfinite(sink_rate)
            and sink_rate > 0.0):
        raise GuidanceError(f"sink_rate: expected a finite value > 0 m/s (positive down), "
                            f"got {sink_rate!r}")
    settings = check_settings(settings)
    if beyond_end not in ("hold", "extend"):
        raise GuidanceError(f"beyond_end: expected 'hold' or 'extend', got {beyond_end!r}")
    veh = vehicle_input(estimate, wind)
    geo = path_geometry(path)
    s0 = locate_vehicle(geo, veh, settings, along_range).along
    positions, alongs, tracks, speeds = _roll_out(path, geo, veh, airspeed, s0, dt, n,
                                                  beyond_end == "extend")
    pos = np.array(positions, dtype=float)
    times = veh.t + dt * np.arange(1, n + 1, dtype=float)
    predicted = veh.position[2] - (sink_rate - veh.wind[2]) * (times - veh.t)
    return PositionReference(
        times=times, positions=pos, along=np.array(alongs), altitude=pos[:, 2].copy(),
        track=unwrap_from(np.array(tracks), veh.heading), ground_speed=np.array(speeds),
        predicted_altitude=predicted, altitude_error=predicted - pos[:, 2], t0=veh.t,
    )
