r"""References over a prediction horizon: the heading and the positions an MPC should track.

Both look ``N`` steps of ``dt`` ahead from the current estimate and predict the vehicle's
progress along the path with the ground speed of the wind triangle (the estimated wind, the
vehicle's horizontal airspeed, the track flown).

:func:`heading_reference` gives the desired heading ``psi_d[k]``, ``k = 1..N``, for a
heading-tracking MPC such as Slegers and Costello's (cost ``sum Q (psi_d - psi)^2 + R
delta_a^2``, 1 s steps, 10 s horizon; REFERENCES.md section 3). Two ways to map the desired
``x-y`` path into it:

``method="pursuit"`` (default)
    Roll a kinematic vehicle forward under the line-of-sight law that combines the path's
    track with a pursuit of the path:

    .. math::

        \chi_d = \chi_p(s) - \arctan(e / L), \qquad L = \max(k_a G, L_{min}),

    with ``e`` the cross-track error (positive right), ``s`` the closest point, ``chi_p`` the
    path's track there (each corner spread over ``L`` of path) and ``L`` the seed's lookahead
    distance (``G`` the segment glide ratio; ``chi_d`` points at the point ``L`` ahead on the
    path's tangent). ``psi_d[k]`` is the heading that flies ``chi_d`` in the wind at the
    predicted position ``k``. A cross-track error decays like ``exp(-s / L)`` with no
    overshoot; on a curve the law follows the tangent, so, unlike a pursuit of a point on the
    path, it does not cut inside. Past the path's end it heads back to the end point. With
    ``max_turn_rate`` the roll-out starts at the current heading and turns at most that fast,
    so the reference is one the vehicle can fly.

``method="lagrange"``
    Slegers and Costello's mapping as we read it: Lagrange interpolating polynomials
    ``N(sigma)``, ``E(sigma)`` through the current position and ``lagrange_points`` path
    points spaced ``L`` apart ahead of the closest point (``sigma`` the chord length between
    them), the vehicle advanced along the curve at the wind-triangle ground speed, and
    ``psi_d`` the heading that flies the curve's tangent; after the last node the path itself.
    The paper fits ``y(x)``; the parametric form here also works for paths that run
    north-south or turn back. The published details beyond REFERENCES.md are unverified.

Both reproduce a straight path exactly when the vehicle is on it. docs/guidance.md compares
them on a point-mass glider (smoothness of the reference, cross-track error of a glider that
follows ``psi_d[1]`` each second). Pursuit is the default: its reference asks for 0.35-0.6 of
the Lagrange reference's heading rate and 0.35-0.55 of its heading acceleration (Lagrange asks
for up to 2.3 times the vehicle's largest turn rate), and it does not overshoot a line;
Lagrange captures the path faster.

:func:`position_reference` gives the path points the vehicle should pass over the horizon, for a
position-tracking NMPC.

Headings and tracks are rad clockwise from north and continuous (unwrapped from the current
heading); positions ``[N, E, U]`` m; times s.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.lookahead import (
    LookaheadSettings,
    PathGeometry,
    VehicleInput,
    _hypot_above,
    _Segments,
    check_airspeed,
    fly_track,
    path_geometry,
    vehicle_input,
    wind_triangle_xy,
    wrap_near,
)
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.navigation import Estimate

__all__ = [
    "METHODS",
    "HeadingReference",
    "PositionReference",
    "heading_reference",
    "position_reference",
]

Array = npt.NDArray[np.float64]
Method = Literal["pursuit", "lagrange"]
METHODS: tuple[str, ...] = ("pursuit", "lagrange")

PURSUIT_SUBSTEPS = 10  # Euler sub-steps per dt of the pursuit roll-out


def _arrays_to_dict(obj: Any) -> dict[str, Any]:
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


def _freeze(obj: Any) -> None:
    for name in obj.__dataclass_fields__:
        value = getattr(obj, name)
        if isinstance(value, np.ndarray):
            arr = np.array(value, dtype=float)
            arr.flags.writeable = False
            object.__setattr__(obj, name, arr)


@dataclass(frozen=True, eq=False)
class HeadingReference:
    """Desired heading over a horizon (see :func:`heading_reference`).

    Attributes
    ----------
    times : (N,) array
        ``t0 + k dt`` for ``k = 1..N``, s.
    heading : (N,) array
        ``psi_d[k]``, rad clockwise from north, continuous with the current heading
        (``|heading[0] - heading0| < pi``, steps below ``pi``).
    positions : (N, 2) array
        Predicted ground position ``[N, E]`` at each time, m.
    track : (N,) array
        Desired ground track at each time, rad, on the branch of ``heading``.
    ground_speed : (N,) array
        Expected ground speed at each time, m/s.
    along : (N,) array
        Distance along the path of the closest point to each predicted position, m.
    cross_track : (N,) array
        Cross-track error of each predicted position, m, positive right of the path.
    method : str
        ``"pursuit"`` or ``"lagrange"``.
    t0 : float
        Time of the estimate, s.
    heading0 : float
        Current heading, rad (NaN when only a position was given).
    """

    times: Array
    heading: Array
    positions: Array
    track: Array
    ground_speed: Array
    along: Array
    cross_track: Array
    method: str
    t0: float
    heading0: float

    def __post_init__(self) -> None:
        _freeze(self)

    def to_dict(self) -> dict[str, Any]:
        """JSON form in SI units (s, rad, m, m/s); non-finite scalars become ``None``."""
        return _arrays_to_dict(self)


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
        _freeze(self)

    def to_dict(self) -> dict[str, Any]:
        """JSON form in SI units (s, rad, m, m/s)."""
        return _arrays_to_dict(self)


# ---------------------------------------------------------------------- validation
def _check_horizon(dt: float, n: int) -> tuple[float, int]:
    if not (isinstance(dt, int | float | np.floating) and math.isfinite(dt) and dt > 0.0):
        raise GuidanceError(f"dt: expected a finite step > 0 s, got {dt!r}")
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise GuidanceError(f"n: expected an integer number of steps >= 1, got {n!r}")
    return float(dt), int(n)


def _check_settings(settings: LookaheadSettings | None) -> LookaheadSettings:
    settings = LookaheadSettings() if settings is None else settings
    if not isinstance(settings, LookaheadSettings):
        raise GuidanceError(f"settings: expected LookaheadSettings, got {type(settings).__name__}")
    return settings


def _along_window(geo: PathGeometry, settings: LookaheadSettings) -> float:
    """Half-width in distance along the path of the altitude window, m."""
    return settings.locate_altitude_window * max(geo.max_glide_ratio, 1.0)


def _ground_speed(track: float, wind: Array, wn: float, we: float, airspeed: float,
                  where: str) -> float:
    """Wind-triangle ground speed along ``track`` (:func:`fly_track`'s, and its errors)."""
    out = wind_triangle_xy(track, wn, we, airspeed)
    if out is None:
        out = fly_track(track, wind, airspeed, where)
    return out[1]


def _advance_along(geo: PathGeometry, s: float, dt: float, wind: Array, airspeed: float,
                   where: str) -> float:
    """Distance along the path after ``dt`` s at the wind-triangle ground speed of each
    segment, joints crossed exactly; held at the path's end."""
    seg = geo._s
    cum, total = seg.cum, seg.total
    wn, we = float(wind[0]), float(wind[1])
    remaining = dt
    while remaining > 1e-12 and s < total - 1e-9:
        vg = _ground_speed(seg.track(s), wind, wn, we, airspeed, where)
        joint = cum[bisect_right(cum, s + 1e-9)]
        to_joint = joint - s
        if vg * remaining <= to_joint:
            return min(s + vg * remaining, total)
        s = joint
        remaining -= to_joint / vg
    return min(s, total)


def _time_to_end(geo: PathGeometry, s: float, wind: Array, airspeed: float) -> float:
    """Time from ``s`` to the path's end at the wind-triangle ground speed of each segment, s."""
    seg = geo._s
    cum, t = seg.cum, 0.0
    wn, we = float(wind[0]), float(wind[1])
    while s < seg.total - 1e-9:
        vg = _ground_speed(seg.track(s), wind, wn, we, airspeed, "position reference")
        joint = cum[bisect_right(cum, s + 1e-9)]
        t += (joint - s) / vg
        s = joint
    return t


# ---------------------------------------------------------------------- pursuit
def smoothed_track(geo: PathGeometry, along: float, half_width: float) -> float:
    """Direction of the chord from ``along - half_width`` to ``along + half_width`` (clipped to
    the path), rad: the path's track, with each corner spread over ``2 half_width`` of path.

    Parameters
    ----------
    geo : PathGeometry
        The path.
    along : float
        m.
    half_width : float
        m.
    """
    return _smoothed_track(geo._s, float(along), float(half_width))


def _smoothed_track(seg: _Segments, along: float, half_width: float) -> float:
    an, ae = seg.xy(max(along - half_width, 0.0))
    bn, be = seg.xy(min(along + half_width, seg.total))
    dn, de = bn - an, be - ae
    if not _hypot_above(dn, de, 1e-9):
        return seg.track(along)
    return math.atan2(de, dn)


def _los_track(seg: _Segments, pn: float, pe: float, s_lo: float, s_hi: float, k_a: float,
               l_min: float, extend: bool = False) -> tuple[float, float, float]:
    """Line-of-sight track ``chi_path - atan(e / L)`` at ``[pn, pe]``; past the path's end the
    track to the end point or (``extend``) the same law on the last segment's line extended;
    (track, along, cross). ``k_a`` and ``l_min`` are the lookahead settings."""
    _, _, along, cross, qn, qe = seg.locate(pn, pe, s_lo, s_hi)
    total = seg.total
    if along >= total - 1e-9 and not extend:
        dn, de = qn - pn, qe - pe
        if _hypot_above(dn, de, 1e-9):
            return math.atan2(de, dn), along, cross
    elif along >= total - 1e-9:
        chi_end = seg.end_track
        dn, de = pn - seg.end_xy[0], pe - seg.end_xy[1]
        past = math.cos(chi_end) * dn + math.sin(chi_end) * de
        if past > 1e-9:
            cross = -math.sin(chi_end) * dn + math.cos(chi_end) * de
            dist = seg.lookahead(total, k_a, l_min)
            return chi_end - math.atan2(cross, dist), total + past, cross
    dist = seg.lookahead(along, k_a, l_min)
    chi_path = _smoothed_track(seg, along, 0.5 * dist)
    return chi_path - math.atan2(cross, dist), along, cross


def _pursuit(geo: PathGeometry, veh: VehicleInput, airspeed: float, dt: float, n: int,
             settings: LookaheadSettings, s0: float, max_turn_rate: float | None,
             extend: bool = False) -> tuple[Array, ...]:
    """Roll the line-of-sight law forward; with ``max_turn_rate`` the rolled-out heading turns
    towards the law's heading at most that fast (rad/s) and the position follows the heading."""
    seg = geo._s
    k_a, l_min = settings.lookahead_altitude, settings.min_lookahead_distance
    window = _along_window(geo, settings)
    pn, pe = veh.position[:2].astype(float).tolist()
    wn, we = veh.wind[:2].tolist()
    s_prev = s0
    h = dt / PURSUIT_SUBSTEPS
    where = "heading reference (pursuit)"

    def heading_for(chi: float) -> float:
        out = wind_triangle_xy(chi, wn, we, airspeed)
        if out is None:
            out = fly_track(chi, veh.wind, airspeed, where)
        return out[0]

    chi, s_prev, _c = _los_track(seg, pn, pe, s_prev - window, s_prev + window, k_a, l_min,
                                 extend)
    psi = wrap_near(heading_for(chi), veh.heading)
    if max_turn_rate is not None and veh.heading is not None:
        psi = veh.heading
    limit = None if max_turn_rate is None else (-max_turn_rate * h, max_turn_rate * h)
    headings, tracks, v_n, v_e, pos, alongs, crosses = ([] for _ in range(7))
    for _ in range(n):
        for _ in range(PURSUIT_SUBSTEPS):
            chi, s_prev, _c = _los_track(seg, pn, pe, s_prev - window, s_prev + window, k_a,
                                         l_min, extend)
            want = wrap_near(heading_for(chi), psi)
            if limit is None:
                psi = want
                pn = pn + h * (airspeed * math.cos(psi) + wn)
                pe = pe + h * (airspeed * math.sin(psi) + we)
            else:  # turn at the limited rate, heading at the midpoint for the position
                step = min(max(want - psi, limit[0]), limit[1])
                mid = psi + 0.5 * step
                pn = pn + h * (airspeed * math.cos(mid) + wn)
                pe = pe + h * (airspeed * math.sin(mid) + we)
                psi += step
        chi, s_prev, cross = _los_track(seg, pn, pe, s_prev - window, s_prev + window, k_a,
                                        l_min, extend)
        want = wrap_near(heading_for(chi), psi)
        if limit is None:
            psi = want
        vn, ve = airspeed * math.cos(psi) + wn, airspeed * math.sin(psi) + we
        headings.append(psi)
        tracks.append(math.atan2(ve, vn))
        v_n.append(vn)
        v_e.append(ve)
        pos.append((pn, pe))
        alongs.append(s_prev)
        crosses.append(cross)
    speeds = np.hypot(np.array(v_n, dtype=float), np.array(v_e, dtype=float))
    return (np.array(headings, dtype=float), np.array(tracks, dtype=float), speeds,
            np.array(pos, dtype=float), np.array(alongs, dtype=float),
            np.array(crosses, dtype=float))


# ---------------------------------------------------------------------- Lagrange
def _lagrange_eval(nodes_t: Array, nodes_xy: Array, t: float) -> tuple[Array, Array]:
    """Value and derivative at ``t`` of the Lagrange interpolating polynomial (each column)."""
    m = nodes_t.size
    value = np.zeros(nodes_xy.shape[1])
    deriv = np.zeros(nodes_xy.shape[1])
    for j in range(m):
        others = [i for i in range(m) if i != j]
        denom = float(np.prod([nodes_t[j] - nodes_t[i] for i in others]))
        factors = [t - nodes_t[i] for i in others]
        lj = float(np.prod(factors))
        dlj = sum(float(np.prod([f for q, f in enumerate(factors) if q != r]))
                  for r in range(len(factors)))
        value += lj / denom * nodes_xy[j]
        deriv += dlj / denom * nodes_xy[j]
    return value, deriv


def _lagrange(geo: PathGeometry, veh: VehicleInput, airspeed: float, dt: float, n: int,
              settings: LookaheadSettings, s0: float, points: int) -> tuple[Array, ...]:
    total = geo.length
    spacing = geo.lookahead_distance(s0, settings)
    p0 = veh.position[:2].astype(float)
    node_s = [min(s0 + spacing * j, total) for j in range(1, points + 1)]
    xy = [p0] + [geo.point_at_along(s)[:2] for s in node_s]
    keep = [0]  # drop nodes that coincide (clipped at the path's end)
    for j in range(1, len(xy)):
        if np.hypot(*(xy[j] - xy[keep[-1]])) > 1e-6:
            keep.append(j)
    nodes_xy = np.array([xy[j] for j in keep])
    last_s = node_s[keep[-1] - 1] if len(keep) > 1 else s0
    sigma_nodes = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(nodes_xy, axis=0).T))])
    sigma_end = float(sigma_nodes[-1])
    window = _along_window(geo, settings)
    where = "heading reference (lagrange)"

    def tangent(sig: float) -> tuple[float, float]:
        """Track of the curve at ``sig`` and ``d sigma / dt`` flying it at the ground speed."""
        _, d = _lagrange_eval(sigma_nodes, nodes_xy, sig)
        chi = math.atan2(d[1], d[0])
        return chi, fly_track(chi, veh.wind, airspeed, where)[1] / max(float(np.hypot(*d)),
                                                                      1e-9)

    headings, tracks, speeds, pos, alongs, crosses = ([] for _ in range(6))
    sigma, s_path, s_prev = 0.0, last_s, s0
    on_path = len(keep) < 2
    for _ in range(n):
        remaining = dt
        if not on_path:  # along the curve, midpoint rule in sigma
            _, rate = tangent(sigma)
            _, rate = tangent(min(sigma + 0.5 * rate * remaining, sigma_end))
            if sigma + rate * remaining < sigma_end:
                sigma += rate * remaining
                remaining = 0.0
            else:
                remaining -= (sigma_end - sigma) / rate
                sigma, on_path = sigma_end, True
        if on_path:  # after the last node: the path itself
            s_path = _advance_along(geo, s_path, remaining, veh.wind, airspeed, where)
            p = geo.point_at_along(s_path)[:2]
            chi = geo.track_at_along(s_path)
        else:
            p, _ = _lagrange_eval(sigma_nodes, nodes_xy, sigma)
            chi, _ = tangent(sigma)
        psi, vg = fly_track(chi, veh.wind, airspeed, where)
        here = geo.locate_near(np.array([p[0], p[1], 0.0]), s_prev - window, s_prev + window)
        s_prev = here.along
        headings.append(psi)
        tracks.append(chi)
        speeds.append(vg)
        pos.append(np.asarray(p, dtype=float).copy())
        alongs.append(here.along)
        crosses.append(here.cross)
    return tuple(np.array(v, dtype=float) for v in (headings, tracks, speeds, pos, alongs,
                                                   crosses))


def _wrap_pi(a: Array) -> Array:
    return np.asarray((a + math.pi) % (2.0 * math.pi) - math.pi, dtype=float)


def _unwrap_from(angles: Array, start: float | None) -> Array:
    out: list[float] = []
    ref = start
    for a in np.asarray(angles, dtype=float).tolist():
        ref = wrap_near(a, ref)
        out.append(ref)
    return np.array(out, dtype=float)


# ---------------------------------------------------------------------- public
def heading_reference(
    path: PathDatabase,
    estimate: Estimate | npt.ArrayLike,
    wind: npt.ArrayLike | None,
    horizontal_airspeed: float,
    dt: float,
    n: int,
    *,
    method: Method = "pursuit",
    settings: LookaheadSettings | None = None,
    lagrange_points: int = 3,
    max_turn_rate: float | None = None,
    beyond_end: Literal["hold", "extend"] = "hold",
) -> HeadingReference:
    """Desired heading ``psi_d[k]``, ``k = 1..N``, that follows the path over the horizon.

    Parameters
    ----------
    path : PathDatabase
        The path.
    estimate : Estimate or (12,) or (3,) array
        The navigation estimate, a model state or a position ``[N, E, U]`` (m; the reference
        then starts in ``[-pi, pi)``).
    wind : (2,) or (3,) array or None
        Estimated wind, north-east(-up), m/s; ``None`` takes the estimate's wind.
    horizontal_airspeed : float
        m/s.
    dt : float
        Step of the horizon, s (1 s in Slegers and Costello).
    n : int
        Number of steps (10 in Slegers and Costello).
    method : {"pursuit", "lagrange"}
        How the path is mapped into a heading (see the module docstring).
    settings : LookaheadSettings, optional
        Lookahead distance (``k a``, minimum) and the locating window.
    lagrange_points : int
        Path points of the Lagrange polynomial (its degree; ``method="lagrange"`` only).
    max_turn_rate : float, optional
        rad/s (``method="pursuit"`` only; e.g. ``GlideEnvelope.max_turn_rate``): the rolled-out
        heading starts at the current heading and turns towards the line of sight at most this
        fast, and the predicted positions follow it, so the reference is one the vehicle can
        fly. Default: no limit (the heading is the line-of-sight heading at every step).
    beyond_end : {"hold", "extend"}
        Past the path's end the line of sight aims back at the end point (``"hold"``) or
        follows the last segment's line extended (``"extend"``, ``method="pursuit"`` only: a
        window is flown through, and a horizon that reaches past it asks for the straight
        final, not a turn back).

    Returns
    -------
    HeadingReference

    Raises
    ------
    GuidanceError
        For ``n < 1``, ``dt <= 0``, a non-finite estimate or wind, an airspeed ``<= 0``, an
        unknown method, or a wind stronger than the airspeed allows on a desired track.
    """
    dt, n = _check_horizon(dt, n)
    airspeed = check_airspeed(horizontal_airspeed)
    settings = _check_settings(settings)
    if method not in METHODS:
        raise GuidanceError(f"method: expected one of {METHODS}, got {method!r}")
    if isinstance(lagrange_points, bool) or not isinstance(lagrange_points, int) \
            or lagrange_points < 1:
        raise GuidanceError(f"lagrange_points: expected an integer >= 1, got {lagrange_points!r}")
    if max_turn_rate is not None:
        if method != "pursuit":
            raise GuidanceError(f"max_turn_rate: expected None with method={method!r} (the "
                                f"limit applies to method='pursuit'), got {max_turn_rate!r}")
        if not (isinstance(max_turn_rate, int | float | np.floating)
                and math.isfinite(max_turn_rate) and max_turn_rate > 0.0):
            raise GuidanceError(f"max_turn_rate: expected a finite value > 0 rad/s, "
                                f"got {max_turn_rate!r}")
        max_turn_rate = float(max_turn_rate)
    if beyond_end not in ("hold", "extend"):
        raise GuidanceError(f"beyond_end: expected 'hold' or 'extend', got {beyond_end!r}")
    if beyond_end == "extend" and method != "pursuit":
        raise GuidanceError(f"beyond_end: expected 'hold' with method={method!r} (the "
                            f"extension applies to method='pursuit'), got 'extend'")
    veh = vehicle_input(estimate, wind)
    geo = path_geometry(path)
    pn, pe, pu = veh.position.tolist()
    s0 = geo._s.by_altitude(pn, pe, pu, settings.locate_altitude_window).along
    if method == "pursuit":
        psi, chi, vg, pos, along, cross = _pursuit(geo, veh, airspeed, dt, n, settings, s0,
                                                   max_turn_rate, beyond_end == "extend")
    else:
        psi, chi, vg, pos, along, cross = _lagrange(geo, veh, airspeed, dt, n, settings, s0,
                                                    lagrange_points)
    heading = _unwrap_from(psi, veh.heading)
    track = heading + _wrap_pi(chi - psi)
    return HeadingReference(
        times=veh.t + dt * np.arange(1, n + 1, dtype=float), heading=heading, positions=pos,
        track=track, ground_speed=vg, along=along, cross_track=cross, method=method, t0=veh.t,
        heading0=math.nan if veh.heading is None else veh.heading,
    )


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

    Returns
    -------
    PositionReference

    Raises
    ------
    GuidanceError
        For ``n < 1``, ``dt <= 0``, a non-finite estimate or wind, an airspeed or sink rate
        ``<= 0``, or a wind stronger than the airspeed allows on a segment of the path.
    """
    dt, n = _check_horizon(dt, n)
    airspeed = check_airspeed(horizontal_airspeed)
    if not (isinstance(sink_rate, int | float | np.floating) and math.isfinite(sink_rate)
            and sink_rate > 0.0):
        raise GuidanceError(f"sink_rate: expected a finite value > 0 m/s (positive down), "
                            f"got {sink_rate!r}")
    settings = _check_settings(settings)
    if beyond_end not in ("hold", "extend"):
        raise GuidanceError(f"beyond_end: expected 'hold' or 'extend', got {beyond_end!r}")
    veh = vehicle_input(estimate, wind)
    geo = path_geometry(path)
    seg = geo._s
    pn, pe, pu = veh.position.tolist()
    s = seg.by_altitude(pn, pe, pu, settings.locate_altitude_window).along
    total = seg.total
    chi_end = seg.end_track
    last = path.waypoints[-1] - path.waypoints[-2]
    end_dir = (math.cos(chi_end), math.sin(chi_end),
               float(last[2] / max(float(np.hypot(last[0], last[1])), 1e-9)))
    wn, we = float(veh.wind[0]), float(veh.wind[1])
    where = "position reference"
    vg_end = _ground_speed(chi_end, veh.wind, wn, we, airspeed, where)
    positions, alongs, tracks, speeds = [], [], [], []
    for _ in range(n):
        if beyond_end == "extend" and s >= total - 1e-9:
            s += vg_end * dt
        else:
            s_new = _advance_along(geo, s, dt, veh.wind, airspeed, where)
            if beyond_end == "extend" and s_new >= total - 1e-9:
                # the time left of the step after reaching the end, flown on the final track
                t_left = dt - _time_to_end(geo, s, veh.wind, airspeed)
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
        speeds.append(_ground_speed(chi, veh.wind, wn, we, airspeed, where))
    pos = np.array(positions, dtype=float)
    times = veh.t + dt * np.arange(1, n + 1, dtype=float)
    predicted = veh.position[2] - (sink_rate - veh.wind[2]) * (times - veh.t)
    return PositionReference(
        times=times, positions=pos, along=np.array(alongs), altitude=pos[:, 2].copy(),
        track=_unwrap_from(np.array(tracks), veh.heading), ground_speed=np.array(speeds),
        predicted_altitude=predicted, altitude_error=predicted - pos[:, 2], t0=veh.t,
    )
