"""Lookahead guidance of the seed's section 6.1: aim at ``Gamma(h - k a)``, fly the track to it.

The seed (eqs. 6.2-6.4) aims the vehicle at the path point ``k a`` metres of altitude below it
and commands the ground track and the glide ratio to that point:

.. math::

    [p_{N,n}, p_{E,n}, p_{U,n}] = \\Gamma(h - k_a), \\qquad
    \\psi_g = \\operatorname{atan2}(p_{E,n} - p_{E,p},\\; p_{N,n} - p_{N,p}), \\qquad
    \\frac{U}{V} = \\frac{\\sqrt{(p_{N,n} - p_{N,p})^2 + (p_{E,n} - p_{E,p})^2}}
                      {p_{U,p} - p_{U,n}}.

:func:`lookahead_command` computes these and then departs from the seed in three places:

1. **Heading, not track.** The seed commands the track over ground; a parafoil steers its
   heading, and in a wind the two differ by the crab angle. The command therefore also carries
   the heading that flies ``psi_g`` in the estimated wind (the wind triangle of
   :func:`~mpc_parafoil.guidance.envelope.wind_triangle`) and the ground speed it gives. The
   heading is unwrapped to within ``pi`` of the current heading, because the model's ``psi`` is
   continuous and a controller must never see a ``2 pi`` jump.
2. **The aim point is never behind the vehicle.** When the vehicle is more than ``k a`` above
   the path (it glides better than the path descends), ``Gamma(h - k a)`` lies behind it and the
   seed's law turns it round. Here the aim point is the further along of ``Gamma(h - k a)`` and
   the path point ``min_lookahead_distance`` beyond the vehicle's closest point; surplus
   altitude shows up in the glide-ratio command (eq. 6.4 to that point), which a controller
   tracks with symmetric brake, and is otherwise left to the planner. Past the path's end the aim
   is the end point, so a vehicle that arrives high turns back to it and loiters.
3. **Locating on overlapping paths.** The closest path point (for the cross-track error and the
   minimum lookahead) is searched only among path points within ``locate_altitude_window`` of
   the vehicle's altitude, so a descending spiral whose turns lie over each other is located on
   the right turn.

Angles are rad clockwise from north; positions ``[N, E, U]`` in m; winds north-east-up in m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.geometry import PathGeometry as PathGeometry
from mpc_parafoil.guidance.geometry import path_geometry
from mpc_parafoil.guidance.horizon import locate_vehicle
from mpc_parafoil.guidance.inputs import VehicleInput as VehicleInput
from mpc_parafoil.guidance.inputs import (
    check_airspeed,
    fly_track,
    vehicle_input,
    wrap_near,
)
from mpc_parafoil.guidance.inputs import wind_triangle_xy as wind_triangle_xy
from mpc_parafoil.guidance.lookahead_settings import LookaheadSettings
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.world.navigation import Estimate

__all__ = [
    "LookaheadCommand",
    "LookaheadSettings",
    "PathGeometry",
    "lookahead_command",
]

Array = npt.NDArray[np.float64]

_TINY = 1e-9  # m, aim distance below which the track to the aim point is undefined


@dataclass(frozen=True, eq=False)
class LookaheadCommand:
    """What the lookahead guidance asks for at one instant.

    Attributes
    ----------
    t : float
        Time of the estimate, s (0 when only a position was given).
    position : (3,) array
        Vehicle position used, ``[N, E, U]``, m.
    aim_point : (3,) array
        The point aimed at, ``[N, E, U]``, m (``Gamma(h - k a)`` or further, see the module).
    aim_along : float
        Horizontal distance along the path from its start to the aim point, m.
    aim_distance : float
        Horizontal distance from the vehicle to the aim point, m.
    track : float
        Desired ground track ``psi_g`` (seed eq. 6.3), rad clockwise from north, on the same
        branch as ``heading`` (``track = heading - crab_angle``).
    glide_ratio : float
        Desired ground glide ratio (seed eq. 6.4) to the aim point; ``inf`` when the aim point
        is not below the vehicle.
    heading : float
        Heading command, rad clockwise from north, within ``pi`` of the current heading (in
        ``[-pi, pi)`` when no heading was given).
    crab_angle : float
        ``heading - track``, rad; negative when the wind blows from the left of the track (the
        vehicle heads left, into it).
    ground_speed : float
        Expected ground speed along ``track`` in the estimated wind, m/s.
    along : float
        Horizontal distance along the path to the vehicle's closest point, m.
    cross_track : float
        Horizontal distance from the path, m, positive right of it.
    altitude_error : float
        Vehicle altitude minus the path altitude at the closest point, m (positive: high).
    segment : int
        Path segment of the closest point.

    Compare with :meth:`to_dict` (instances compare by identity: they hold arrays).
    """

    t: float
    position: Array
    aim_point: Array
    aim_along: float
    aim_distance: float
    track: float
    glide_ratio: float
    heading: float
    crab_angle: float
    ground_speed: float
    along: float
    cross_track: float
    altitude_error: float
    segment: int

    def to_dict(self) -> dict[str, Any]:
        """JSON form in SI units (rad, m, m/s); non-finite numbers become ``None``."""
        out: dict[str, Any] = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if isinstance(value, np.ndarray):
                out[name] = [float(v) for v in value]
            elif isinstance(value, int):
                out[name] = value
            else:
                out[name] = float(value) if math.isfinite(value) else None
        return out

# ---------------------------------------------------------------------- the command
def lookahead_command(
    path: PathDatabase,
    estimate: Estimate | npt.ArrayLike,
    wind: npt.ArrayLike | None = None,
    settings: LookaheadSettings | None = None,
    horizontal_airspeed: float | None = None,
    along_range: tuple[float, float] | None = None,
) -> LookaheadCommand:
    """The seed's lookahead guidance (eqs. 6.2-6.4) with the heading that flies it in the wind.

    Parameters
    ----------
    path : PathDatabase
        The path ``Gamma(h)``.
    estimate : Estimate or (12,) or (3,) array
        The navigation estimate, a model state (``x[0:3]`` position NEU m, ``x[5]`` heading
        rad) or just a position ``[N, E, U]`` (m; the heading command is then in ``[-pi, pi)``).
    wind : (2,) or (3,) array, optional
        Estimated wind, north-east(-up), m/s; default the estimate's wind (still air for an
        array).
    settings : LookaheadSettings, optional
        ``k a`` and the other tuning; default :class:`LookaheadSettings()`.
    horizontal_airspeed : float
        Horizontal airspeed of the vehicle, m/s (e.g. ``TrimPoint.horizontal_speed``).
        Required.
    along_range : (lo, hi), optional
        Distances along the path, m, that the vehicle's path point is searched within (with
        the altitude window): the progress an autopilot allows since its last step, so that
        the vehicle is not located on a later part of the path that passes near it (the far
        side of an orbit it has not flown), e.g. from
        :class:`~mpc_parafoil.guidance.progress.PathProgress`.

    Returns
    -------
    LookaheadCommand

    Raises
    ------
    GuidanceError
        For a non-finite estimate or wind, a non-positive airspeed, or a wind stronger than
        the airspeed allows on the desired track.

    Notes
    -----
    With the vehicle at ``p`` and altitude ``h``, closest path point at distance ``s_v`` along
    the path, the aim point is at ``s_aim = max(s(h - k a), s_v + min_lookahead_distance)``
    (clipped to the path's end), where ``s(h)`` is the distance along the path of
    ``Gamma(h)``. When the first term wins the aim point is exactly the seed's
    ``Gamma(h - k a)``. ``psi_g`` and ``U/V`` are eqs. 6.3-6.4 to it; the heading is
    ``psi_g - asin(w_n / V_h)`` with ``w_n`` the wind to the right of ``psi_g``.
    """
    settings = LookaheadSettings() if settings is None else settings
    if not isinstance(settings, LookaheadSettings):
        raise GuidanceError(f"settings: expected LookaheadSettings, got {type(settings).__name__}")
    airspeed = check_airspeed(horizontal_airspeed)
    veh = vehicle_input(estimate, wind)
    p = veh.position
    geo = path_geometry(path)
    seg = geo._s
    pn, pe, pu = p.tolist()
    here = locate_vehicle(geo, veh, settings, along_range)
    h_aim = pu - settings.lookahead_altitude
    s_seed = seg.along_at_altitude(h_aim)
    s_min = min(here.along + settings.min_lookahead_distance, seg.total)
    if s_seed >= s_min:
        s_aim, aim = s_seed, path.point_at(h_aim)
    else:
        s_aim, aim = s_min, np.array(seg.point(s_min))
    an, ae, au = aim.tolist()
    dn, de = an - pn, ae - pe
    dist = float(np.hypot(dn, de))
    track = math.atan2(de, dn) if dist > _TINY else seg.track(s_aim)
    drop = pu - au
    glide = dist / drop if drop > 0.0 else math.inf
    psi, ground = fly_track(track, veh.wind, airspeed, "lookahead command")
    crab = psi - track
    heading = wrap_near(psi, veh.heading)
    return LookaheadCommand(
        t=veh.t, position=p, aim_point=aim, aim_along=float(s_aim),
        aim_distance=dist, track=heading - crab, glide_ratio=glide, heading=heading,
        crab_angle=crab, ground_speed=ground, along=here.along, cross_track=here.cross,
        altitude_error=here.altitude_error, segment=here.segment,
    )
