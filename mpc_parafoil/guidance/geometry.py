"""A path indexed by horizontal distance along it: :class:`PathGeometry` and its segment cache.

The lookahead command and the references evaluate the path a few hundred times per step;
:class:`PathGeometry` computes the per-segment numbers once, keeps them as Python floats
(``_Segments``) and is itself kept with its path (:func:`path_geometry`).

Positions ``[N, E, U]`` in m, distances along the path ``s`` in m (horizontal, from the path's
start), tracks rad clockwise from north.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.lookahead_settings import LookaheadSettings
from mpc_parafoil.guidance.path import PathDatabase, PathPoint

__all__ = ["PathGeometry", "path_geometry"]

Array = npt.NDArray[np.float64]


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

    def by_altitude(self, pn: float, pe: float, pu: float, window: float,
                    along_range: tuple[float, float] | None = None) -> PathPoint:
        """:meth:`PathGeometry.locate_by_altitude` of a checked position; with
        ``along_range`` (m along the path, ``lo <= hi``) the search is also kept within it
        (the range alone when the two do not overlap)."""
        lo, hi = self.along_at_altitude(pu + window), self.along_at_altitude(pu - window)
        if along_range is not None:
            a, b = along_range
            lo, hi = (max(lo, a), min(hi, b)) if max(lo, a) <= min(hi, b) else (a, b)
        return self.path_point(pn, pe, pu, lo, hi)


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
