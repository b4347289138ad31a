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
from bisect import bisect_left, bisect_right
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite, short_repr
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.envelope import wind_triangle
from mpc_parafoil.guidance.path import PathDatabase, PathPoint
from mpc_parafoil.navigation import Estimate

__all__ = [
    "LookaheadCommand",
    "LookaheadSettings",
    "PathGeometry",
    "lookahead_command",
]

Array = npt.NDArray[np.float64]

TWO_PI = 2.0 * math.pi
_TINY = 1e-9  # m, aim distance below which the track to the aim point is undefined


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


# ---------------------------------------------------------------------- path geometry by distance
def _hypot_above(dx: float, dy: float, tol: float) -> bool:
    """``np.hypot(dx, dy) > tol``, with ``np.hypot`` only evaluated near the threshold."""
    q = dx * dx + dy * dy
    t2 = tol * tol
    if q > 1.000001 * t2:
        return True
    if q < 0.999999 * t2:
        return False
    return float(np.hypot(dx, dy)) > tol


@dataclass(frozen=True)
class PathGeometry:
    """A path indexed by horizontal distance along it, with its per-segment numbers computed once.

    The guidance works in ``s``, the horizontal distance from the path's start (m), as well as
    in altitude. A vertical segment (zero horizontal length) is passed over: ``s`` there maps to
    its top.

    Attributes
    ----------
    path : PathDatabase
        The path.
    """

    path: PathDatabase
    _lengths: Array = field(init=False, repr=False, compare=False)
    _cum: Array = field(init=False, repr=False, compare=False)
    _tracks: Array = field(init=False, repr=False, compare=False)
    _glide: Array = field(init=False, repr=False, compare=False)
    _last: int = field(init=False, repr=False, compare=False)
    _start: Array = field(init=False, repr=False, compare=False)
    _delta: Array = field(init=False, repr=False, compare=False)
    _safe: Array = field(init=False, repr=False, compare=False)
    _s: _Segments = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.path, PathDatabase):
            raise GuidanceError(f"path: expected a PathDatabase, got {type(self.path).__name__}")
        lengths = self.path.segment_lengths()
        nonzero = np.flatnonzero(lengths > 0.0)
        object.__setattr__(self, "_lengths", lengths)
        object.__setattr__(self, "_cum", np.concatenate([[0.0], np.cumsum(lengths)]))
        object.__setattr__(self, "_tracks", self.path.segment_tracks())
        object.__setattr__(self, "_glide", self.path.required_glide_ratios())
        object.__setattr__(self, "_last", int(nonzero[-1]) if nonzero.size else
                           self.path.n_segments - 1)
        object.__setattr__(self, "_start", self.path.waypoints[:-1, :2].copy())
        object.__setattr__(self, "_delta", np.diff(self.path.waypoints[:, :2], axis=0))
        object.__setattr__(self, "_safe", np.where(lengths > 0.0, lengths, 1.0))
        object.__setattr__(self, "_s", _Segments(self))

    @property
    def length(self) -> float:
        """Total horizontal length, m."""
        return self._s.total

    @property
    def cumulative(self) -> Array:
        """``s`` of each waypoint, m."""
        return self._cum

    @property
    def max_glide_ratio(self) -> float:
        """Largest required glide ratio of the path's segments."""
        return self._s.max_glide

    def segment_at_along(self, along: float) -> tuple[int, float]:
        """Segment containing ``s = along`` and the fraction of it.

        Parameters
        ----------
        along : float
            m, clipped to the path; at a joint the later segment is returned, and a vertical
            segment is never returned unless the path has nothing else.
        """
        return self._s.segment(float(along))

    def along_at_altitude(self, altitude: float) -> float:
        """``s`` of ``Gamma(h)``, m.

        Parameters
        ----------
        altitude : float
            ``h``, m, clipped to the path's altitudes.
        """
        if not math.isfinite(altitude):
            self.path.point_at(altitude)  # raises, naming the altitude
        return self._s.along_at_altitude(float(altitude))

    def point_at_along(self, along: float) -> Array:
        """Path point ``[N, E, U]`` (m) at ``s = along``.

        Parameters
        ----------
        along : float
            m, clipped to the path.
        """
        return np.array(self._s.point(float(along)))

    def track_at_along(self, along: float) -> float:
        """Ground track of the segment at ``s = along``, rad clockwise from north.

        Parameters
        ----------
        along : float
            m, clipped to the path.
        """
        s = self._s
        return s.tracks[s.segment(float(along))[0]]

    def glide_ratio_at_along(self, along: float) -> float:
        """Required glide ratio of the segment at ``s = along``.

        Parameters
        ----------
        along : float
            m, clipped to the path.
        """
        s = self._s
        return s.glide[s.segment(float(along))[0]]

    def lookahead_distance(self, along: float, settings: LookaheadSettings) -> float:
        """``max(k a G, min_lookahead_distance)``, m: the seed's lookahead distance for a
        vehicle on the path at its altitude.

        Parameters
        ----------
        along : float
            ``s``, m; ``G`` is the required glide ratio of the segment there.
        settings : LookaheadSettings
            ``k a`` and the minimum distance.
        """
        s = self._s
        return max(settings.lookahead_altitude * s.glide[s.segment(float(along))[0]],
                   settings.min_lookahead_distance)

    def locate_near(self, position: npt.ArrayLike, along_min: float = 0.0,
                    along_max: float = math.inf) -> PathPoint:
        """Closest path point (horizontally) with ``along_min <= s <= along_max``.

        :meth:`PathDatabase.locate` restricted to a stretch of the path (clipped to it), so
        that a path whose horizontal projection overlaps itself is located on the intended
        stretch. Ties go to the earlier segment.

        Parameters
        ----------
        position : (3,) array
            ``[N, E, U]``, m.
        along_min, along_max : float
            The stretch searched, m.
        """
        p = np.asarray(position, dtype=float).ravel()
        if p.size != 3 or not np.all(np.isfinite(p)):
            raise GuidanceError(f"position: expected 3 finite values N, E, U in m, got {p}")
        lo, hi = float(along_min), float(along_max)
        if math.isnan(lo) or math.isnan(hi):
            return self._locate_near_arrays(p, lo, hi)
        pn, pe, pu = p.tolist()
        return self._s.path_point(pn, pe, pu, lo, hi)

    def _locate_near_arrays(self, p: Array, along_min: float, along_max: float) -> PathPoint:
        """:meth:`locate_near` over all segments at once (kept for NaN bounds)."""
        cum, lengths = self._cum, self._lengths
        lo = min(max(along_min, 0.0), float(cum[-1]))
        hi = min(max(along_max, lo), float(cum[-1]))
        i, f = _locate_arrays(self._s.arrays, float(p[0]), float(p[1]), lo, hi)
        a, b = self.path.waypoints[i], self.path.waypoints[i + 1]
        point = a + f * (b - a)
        track = float(self._tracks[i])
        n_hat = np.array([-math.sin(track), math.cos(track)])
        return PathPoint(segment=i, along=float(cum[i] + f * lengths[i]),
                         cross=float((p[:2] - point[:2]) @ n_hat),
                         altitude_error=float(p[2] - point[2]), point=point, track=track)

    def locate_by_altitude(self, position: npt.ArrayLike, window: float) -> PathPoint:
        """:meth:`locate_near` among the path points within ``window`` of the altitude of
        ``position``.

        Parameters
        ----------
        position : (3,) array
            ``[N, E, U]``, m.
        window : float
            m.
        """
        p = np.asarray(position, dtype=float).ravel()
        h = float(p[2])
        return self.locate_near(p, self.along_at_altitude(h + window),
                                self.along_at_altitude(h - window))


def _locate_arrays(arrays: tuple[Array, ...], pn: float, pe: float, lo: float, hi: float
                   ) -> tuple[int, float]:
    """Segment and fraction of the closest point of ``[pn, pe]`` with ``lo <= s <= hi`` (both
    clipped to the path), over all segments at once; ties go to the earlier segment."""
    cum, lengths, a_all, d_all, safe = arrays
    f_lo = np.minimum(np.maximum((lo - cum[:-1]) / safe, 0.0), 1.0)
    f_hi = np.minimum(np.maximum((hi - cum[:-1]) / safe, 0.0), 1.0)
    rel = np.array([pn, pe]) - a_all
    proj = (rel[:, 0] * d_all[:, 0] + rel[:, 1] * d_all[:, 1]) / safe**2
    frac = np.where(lengths > 0.0, np.minimum(np.maximum(proj, f_lo), f_hi), 0.0)
    gap = rel - frac[:, None] * d_all
    dist = np.sqrt(gap[:, 0] ** 2 + gap[:, 1] ** 2)
    dist = np.where((cum[1:] >= lo) & (cum[:-1] <= hi), dist, np.inf)
    i = int(np.flatnonzero(dist <= dist.min() + 1e-12)[0])
    return i, float(frac[i])


class _Segments:
    """The per-segment numbers of a :class:`PathGeometry` as Python floats (internal).

    The guidance evaluates the path a few hundred times per step on one or two points at a
    time; plain ``float`` arithmetic on these lists does the same operations, in the same
    order, as the array expressions they replace, in a fraction of the time.
    """

    def __init__(self, geo: PathGeometry) -> None:
        wp = geo.path.waypoints
        self.wp_source = wp
        self.arrays = (geo._cum, geo._lengths, geo._start, geo._delta, geo._safe)
        self.cum: list[float] = geo._cum.tolist()
        self.cum_inner: list[float] = self.cum[:-1]
        self.lengths: list[float] = geo._lengths.tolist()
        self.tracks: list[float] = geo._tracks.tolist()
        self.sin = [math.sin(t) for t in self.tracks]
        self.cos = [math.cos(t) for t in self.tracks]
        self.glide: list[float] = geo._glide.tolist()
        self.last = geo._last
        self.n = geo.path.n_segments
        self.total = float(geo._cum[-1])
        self.max_glide = float(geo._glide.max())
        self.wp: list[tuple[float, float, float]] = [(r[0], r[1], r[2]) for r in wp.tolist()]
        self.start_n: list[float] = geo._start[:, 0].tolist()
        self.start_e: list[float] = geo._start[:, 1].tolist()
        self.d_n: list[float] = geo._delta[:, 0].tolist()
        self.d_e: list[float] = geo._delta[:, 1].tolist()
        self.safe: list[float] = geo._safe.tolist()
        self.safe2 = [v * v for v in self.safe]  # as numpy's safe**2
        self.rows = list(zip(self.cum_inner, self.safe, self.safe2,
                             [not v > 0.0 for v in self.lengths], self.start_n, self.start_e,
                             self.d_n, self.d_e, strict=True))
        self.neg_z: list[float] = (-wp[:, 2]).tolist()
        self.bottom, self.top = float(wp[-1, 2]), float(wp[0, 2])
        self.end_xy = self.xy(self.total)
        self.end_track = self.track(self.total)

    def segment(self, along: float) -> tuple[int, float]:
        """:meth:`PathGeometry.segment_at_along` of a float."""
        cum, total = self.cum, self.total
        s = 0.0 if 0.0 > along else along  # min(max(along, 0.0), total), NaN included
        s = total if total < s else s
        i = bisect_right(cum, s) - 1
        if i >= self.n or self.lengths[i] <= 0.0:
            return self.last, 1.0
        return i, (s - cum[i]) / self.lengths[i]

    def point(self, along: float) -> tuple[float, float, float]:
        """:meth:`PathGeometry.point_at_along` of a float, as a tuple."""
        i, f = self.segment(along)
        a, b = self.wp[i], self.wp[i + 1]
        return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2]))

    def xy(self, along: float) -> tuple[float, float]:
        """The ``N, E`` of :meth:`point`."""
        i, f = self.segment(along)
        a, b = self.wp[i], self.wp[i + 1]
        return a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])

    def track(self, along: float) -> float:
        """:meth:`PathGeometry.track_at_along` of a float."""
        return self.tracks[self.segment(along)[0]]

    def lookahead(self, along: float, k_a: float, minimum: float) -> float:
        """:meth:`PathGeometry.lookahead_distance` with the settings' two numbers."""
        return max(k_a * self.glide[self.segment(along)[0]], minimum)

    def along_at_altitude(self, altitude: float) -> float:
        """:meth:`PathGeometry.along_at_altitude` of a finite float."""
        # PathDatabase.point_at, then segment_at of the point's altitude
        h = min(max(altitude, self.bottom), self.top)
        i = self._segment_at(h)
        a, b = self.wp[i], self.wp[i + 1]
        f = (a[2] - h) / (a[2] - b[2])
        pn, pe, pu = a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])
        j = self._segment_at(min(max(pu, self.bottom), self.top))
        w = self.wp[j]
        return self.cum[j] + float(np.hypot(pn - w[0], pe - w[1]))

    def _segment_at(self, h: float) -> int:
        """:meth:`PathDatabase.segment_at` of an altitude already clipped to the path."""
        idx = bisect_right(self.neg_z, -h) - 1
        return min(max(idx, 0), self.n - 1)

    def locate(self, pn: float, pe: float, along_min: float, along_max: float
               ) -> tuple[int, float, float, float, float, float]:
        """:meth:`PathGeometry.locate_near` of ``[pn, pe]`` for finite bounds: segment,
        fraction, ``along``, ``cross`` and the closest point's ``N``, ``E``.

        The same arithmetic, operation for operation, as the array form over all segments
        (``np.maximum(x, y)`` is ``x if x >= y else y`` for numbers), done only on the
        segments that overlap the stretch: the others are never chosen, and the stretch
        always overlaps at least one segment.
        """
        cum, total = self.cum, self.total
        # Python's min(max(along_min, 0.0), total) and min(max(along_max, lo), total)
        lo = 0.0 if 0.0 > along_min else along_min
        lo = total if total < lo else lo
        hi = lo if lo > along_max else along_max
        hi = total if total < hi else hi
        first = bisect_left(cum, lo, 1) - 1
        stop = bisect_right(self.cum_inner, hi)
        # the answer is the first segment within 1e-12 m of the smallest distance: kept in one
        # pass unless a new smallest distance comes within 1e-12 m of the previous one
        best_d, best_k, best_f = math.inf, first, 0.0
        tie = False
        rows = self.rows
        for k in range(first, stop):
            c, sk, s2, flat, sn, se, dn, de = rows[k]
            rn, re = pn - sn, pe - se
            if flat:
                frac = 0.0
            else:
                if c >= lo:  # (lo - c) / sk <= 0: np.maximum(., 0.0) is +0.0
                    f_lo = 0.0
                else:
                    f_lo = (lo - c) / sk
                    f_lo = f_lo if f_lo <= 1.0 else 1.0
                f_hi = (hi - c) / sk
                f_hi = f_hi if f_hi >= 0.0 else 0.0
                f_hi = f_hi if f_hi <= 1.0 else 1.0
                frac = (rn * dn + re * de) / s2
                frac = frac if frac >= f_lo else f_lo
                frac = frac if frac <= f_hi else f_hi
            gn, ge = rn - frac * dn, re - frac * de
            dist = math.sqrt(gn * gn + ge * ge)
            if dist < best_d:
                if dist + 1e-12 >= best_d:
                    tie = True
                best_d, best_k, best_f = dist, k, frac
        if tie:
            best_k, best_f = _locate_arrays(self.arrays, pn, pe, lo, hi)
        a, b = self.wp[best_k], self.wp[best_k + 1]
        qn, qe = a[0] + best_f * (b[0] - a[0]), a[1] + best_f * (b[1] - a[1])
        cross = (pn - qn) * -self.sin[best_k] + (pe - qe) * self.cos[best_k]
        return (best_k, best_f, cum[best_k] + best_f * self.lengths[best_k], cross, qn, qe)

    def path_point(self, pn: float, pe: float, pu: float, along_min: float,
                   along_max: float) -> PathPoint:
        """:meth:`PathGeometry.locate_near` of a checked position."""
        i, f, along, cross, qn, qe = self.locate(pn, pe, along_min, along_max)
        a, b = self.wp[i], self.wp[i + 1]
        qu = a[2] + f * (b[2] - a[2])
        return PathPoint(segment=i, along=along, cross=cross, altitude_error=pu - qu,
                         point=np.array([qn, qe, qu]), track=self.tracks[i])

    def by_altitude(self, pn: float, pe: float, pu: float, window: float) -> PathPoint:
        """:meth:`PathGeometry.locate_by_altitude` of a checked position."""
        return self.path_point(pn, pe, pu, self.along_at_altitude(pu + window),
                               self.along_at_altitude(pu - window))


class _GeometryCache:
    """Holds a path's :class:`PathGeometry` on the path object; pickled and copied empty."""

    def __init__(self, geometry: PathGeometry | None = None) -> None:
        self.geometry = geometry

    def __reduce__(self) -> tuple[type[_GeometryCache], tuple[()]]:
        return _GeometryCache, ()


_CACHE_KEY = "_guidance_geometry"


def path_geometry(path: PathDatabase) -> PathGeometry:
    """The :class:`PathGeometry` of ``path``, built on first use and kept with the path.

    Parameters
    ----------
    path : PathDatabase
        The path (frozen, with read-only waypoints, so its geometry stays valid). A copy or an
        unpickled path builds its own on first use.
    """
    holder = getattr(path, "__dict__", {}).get(_CACHE_KEY)
    if isinstance(holder, _GeometryCache):
        geo = holder.geometry
        if geo is not None and geo.path is path and geo._s.wp_source is path.waypoints:
            return geo
    geo = PathGeometry(path)
    try:
        object.__setattr__(path, _CACHE_KEY, _GeometryCache(geo))
    except AttributeError:  # a path type without an instance dict: no cache
        pass
    return geo


# ---------------------------------------------------------------------- inputs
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


# ---------------------------------------------------------------------- the command
def lookahead_command(
    path: PathDatabase,
    estimate: Estimate | npt.ArrayLike,
    wind: npt.ArrayLike | None = None,
    settings: LookaheadSettings | None = None,
    horizontal_airspeed: float | None = None,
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
    here = seg.by_altitude(pn, pe, pu, settings.locate_altitude_window)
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
