"""Heading references over a horizon: :func:`heading_reference` by pursuit or by Lagrange
polynomials (the two methods are described in :mod:`mpc_parafoil.guidance.reference`).

Headings and tracks are rad clockwise from north and continuous (unwrapped from the current
heading); positions ``[N, E]`` m; times s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.geometry import PathGeometry, _hypot_above, _Segments, path_geometry
from mpc_parafoil.guidance.horizon import (
    advance_along,
    along_window,
    arrays_to_dict,
    check_horizon,
    check_settings,
    freeze_arrays,
    locate_vehicle,
    unwrap_from,
)
from mpc_parafoil.guidance.inputs import (
    VehicleInput,
    check_airspeed,
    fly_track,
    vehicle_input,
    wind_triangle_xy,
    wrap_near,
)
from mpc_parafoil.guidance.lookahead_settings import LookaheadSettings
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.progress import PROGRESS_BOUNDS
from mpc_parafoil.world.navigation import Estimate

__all__ = ["METHODS", "HeadingReference", "heading_reference", "smoothed_track"]

Array = npt.NDArray[np.float64]
Method = Literal["pursuit", "lagrange"]
METHODS: tuple[str, ...] = ("pursuit", "lagrange")

PURSUIT_SUBSTEPS = 10  # Euler sub-steps per dt of the pursuit roll-out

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
        freeze_arrays(self)

    def to_dict(self) -> dict[str, Any]:
        """JSON form in SI units (s, rad, m, m/s); non-finite scalars become ``None``."""
        return arrays_to_dict(self)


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
             extend: bool = False, bounded: bool = False) -> tuple[Array, ...]:
    """Roll the line-of-sight law forward; with ``max_turn_rate`` the rolled-out heading turns
    towards the law's heading at most that fast (rad/s) and the position follows the heading.
    ``bounded``: the rolled-out vehicle's path point advances as a
    :class:`~mpc_parafoil.guidance.progress.PathProgress` allows (from what it moved), not
    anywhere within the altitude window."""
    seg = geo._s
    k_a, l_min = settings.lookahead_altitude, settings.min_lookahead_distance
    window = along_window(geo, settings)
    pn, pe = veh.position[:2].astype(float).tolist()
    wn, we = veh.wind[:2].tolist()
    s_prev = s0
    h = dt / PURSUIT_SUBSTEPS
    where = "heading reference (pursuit)"
    behind = ahead = window
    if bounded:  # the most one substep moves the vehicle along the path (PathProgress's rule)
        behind, slack, factor = PROGRESS_BOUNDS
        ahead = slack + factor * h * (airspeed + math.hypot(wn, we))

    def heading_for(chi: float) -> float:
        out = wind_triangle_xy(chi, wn, we, airspeed)
        if out is None:
            out = fly_track(chi, veh.wind, airspeed, where)
        return out[0]

    chi, s_prev, _c = _los_track(seg, pn, pe, s_prev - behind, s_prev + ahead, k_a, l_min,
                                 extend)
    psi = wrap_near(heading_for(chi), veh.heading)
    if max_turn_rate is not None and veh.heading is not None:
        psi = veh.heading
    limit = None if max_turn_rate is None else (-max_turn_rate * h, max_turn_rate * h)
    headings, tracks, v_n, v_e, pos, alongs, crosses = ([] for _ in range(7))
    for _ in range(n):
        for _ in range(PURSUIT_SUBSTEPS):
            chi, s_prev, _c = _los_track(seg, pn, pe, s_prev - behind, s_prev + ahead, k_a,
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
        chi, s_prev, cross = _los_track(seg, pn, pe, s_prev - behind, s_prev + ahead, k_a,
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
    window = along_window(geo, settings)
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
            s_path = advance_along(geo, s_path, remaining, veh.wind, airspeed, where)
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


# ---------------------------------------------------------------------- public
def _check_options(method: str, lagrange_points: int, max_turn_rate: float | None,
                   beyond_end: str) -> float | None:
    """Check :func:`heading_reference`'s method options; the turn-rate limit as a float, rad/s."""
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
    return max_turn_rate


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
    along_range: tuple[float, float] | None = None,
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
    along_range : (lo, hi), optional
        Along-path range, m, to locate the vehicle in (as ``lookahead_command``'s).

    Returns
    -------
    HeadingReference

    Raises
    ------
    GuidanceError
        For ``n < 1``, ``dt <= 0``, a non-finite estimate or wind, an airspeed ``<= 0``, an
        unknown method, or a wind stronger than the airspeed allows on a desired track.
    """
    dt, n = check_horizon(dt, n)
    airspeed = check_airspeed(horizontal_airspeed)
    settings = check_settings(settings)
    max_turn_rate = _check_options(method, lagrange_points, max_turn_rate, beyond_end)
    veh = vehicle_input(estimate, wind)
    geo = path_geometry(path)
    s0 = locate_vehicle(geo, veh, settings, along_range).along
    out = (_pursuit(geo, veh, airspeed, dt, n, settings, s0, max_turn_rate,
                    beyond_end == "extend", along_range is not None) if method == "pursuit"
           else _lagrange(geo, veh, airspeed, dt, n, settings, s0, lagrange_points))
    psi, chi, vg, pos, along, cross = out
    heading = unwrap_from(psi, veh.heading)
    track = heading + _wrap_pi(chi - psi)
    return HeadingReference(
        times=veh.t + dt * np.arange(1, n + 1, dtype=float), heading=heading, positions=pos,
        track=track, ground_speed=vg, along=along, cross_track=cross, method=method, t0=veh.t,
        heading0=math.nan if veh.heading is None else veh.heading,
    )
