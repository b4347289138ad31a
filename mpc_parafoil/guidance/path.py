"""The path database ``Gamma(h)`` of the seed's section 6.1.

A path is a chain of straight segments between waypoints ``[N, E, U]`` (m, north-east-up) whose
altitude strictly decreases, so that each altitude has exactly one point on the path:
``Gamma(h) = [pN, pE]`` for ``U_last <= h <= U_first``. The vehicle descends along it; the seed's
guidance aims at ``Gamma(h - k a)`` ahead of the current altitude.

Validation (:func:`PathDatabase.validate` and the constructors) raises :class:`GuidanceError`
naming the segment and the numbers when the altitude is not strictly decreasing, when segments
given separately do not join, or when a segment's required ground glide ratio is outside what the
vehicle can fly (its :class:`~mpc_parafoil.guidance.envelope.GlideEnvelope`, in still air or in a
given wind).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import float_array, is_finite, short_repr
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.envelope import GlideEnvelope

__all__ = ["PathDatabase", "PathPoint"]

Array = npt.NDArray[np.float64]

JOIN_TOL = 1e-6  # m, largest gap between consecutive segments that still counts as joined


@dataclass(frozen=True)
class PathPoint:
    """Where a position is relative to the path.

    Attributes
    ----------
    segment : int
        Index of the closest segment.
    along : float
        Horizontal distance along the path from its start to the closest point, m.
    cross : float
        Horizontal cross-track error, m, positive when the position is right of the path.
    altitude_error : float
        Position altitude minus the path altitude at the closest point, m.
    point : (3,) array
        The closest point of the path (horizontal projection), NEU, m.
    track : float
        Ground track of that segment, rad clockwise from north.
    """

    segment: int
    along: float
    cross: float
    altitude_error: float
    point: Array
    track: float


@dataclass(frozen=True)
class PathDatabase:
    """A descending chain of straight segments (see the module docstring).

    Attributes
    ----------
    waypoints : (K, 3) array
        ``[N, E, U]`` of each waypoint, m; ``U`` strictly decreasing.
    """

    waypoints: Array

    def __post_init__(self) -> None:
        wp = float_array(self.waypoints)
        if wp is None:
            raise GuidanceError(f"waypoints: expected a (K >= 2, 3) array of numbers N, E, U in "
                                f"m, got {short_repr(self.waypoints)}")
        wp = wp.copy()  # never freeze the caller's array
        if wp.ndim != 2 or wp.shape[1] != 3 or wp.shape[0] < 2:
            raise GuidanceError(f"waypoints: expected a (K >= 2, 3) array of N, E, U in m, "
                                f"got shape {wp.shape}")
        if not np.all(np.isfinite(wp)):
            raise GuidanceError(f"waypoints: expected finite values, got {wp.tolist()}")
        drops = -np.diff(wp[:, 2])
        bad = np.flatnonzero(drops <= 0.0)
        if bad.size:
            i = int(bad[0])
            raise GuidanceError(
                f"segment {i}: expected the altitude to decrease strictly (one point per "
                f"altitude), got {wp[i, 2]:.3f} m -> {wp[i + 1, 2]:.3f} m"
            )
        wp.flags.writeable = False
        object.__setattr__(self, "waypoints", wp)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_segments(cls, segments: Sequence[tuple[npt.ArrayLike, npt.ArrayLike]]
                      ) -> PathDatabase:
        """Build from ``(start, end)`` pairs, checking that each segment starts where the last
        ended.

        Parameters
        ----------
        segments : sequence of (start, end)
            Each a pair of ``[N, E, U]`` points, m.
        """
        try:
            pairs = [tuple(pair) for pair in segments]
        except TypeError:
            raise GuidanceError(f"segments: expected a sequence of (start, end) pairs, got "
                                f"{short_repr(segments)}") from None
        if len(pairs) == 0:
            raise GuidanceError("segments: expected at least one (start, end) pair, got none")
        points: list[Array] = []
        for i, pair in enumerate(pairs):
            ends = [float_array(e) for e in pair]
            if len(ends) != 2:
                raise GuidanceError(f"segment {i}: expected a (start, end) pair of [N, E, U] "
                                    f"points in m, got {short_repr(pair)}")
            a, b = ends
            if a is None or b is None:
                raise GuidanceError(f"segment {i}: expected two [N, E, U] points of numbers in "
                                    f"m, got {short_repr(pair)}")
            if a.shape != (3,) or b.shape != (3,):
                raise GuidanceError(f"segment {i}: expected two [N, E, U] points, got shapes "
                                    f"{a.shape} and {b.shape}")
            if not points:
                points.append(a)
            gap = float(np.linalg.norm(a - points[-1]))
            if i > 0 and gap > JOIN_TOL:
                raise GuidanceError(
                    f"segment {i}: expected it to start where segment {i - 1} ends "
                    f"{np.round(points[-1], 3).tolist()}, got {np.round(a, 3).tolist()} "
                    f"(a {gap:.3f} m discontinuity)"
                )
            points.append(b)
        return cls(np.array(points))

    # ------------------------------------------------------------------ geometry
    @property
    def n_segments(self) -> int:
        """Number of segments."""
        return int(self.waypoints.shape[0] - 1)

    @property
    def top(self) -> float:
        """Altitude of the first waypoint, m."""
        return float(self.waypoints[0, 2])

    @property
    def bottom(self) -> float:
        """Altitude of the last waypoint, m."""
        return float(self.waypoints[-1, 2])

    def segment_lengths(self) -> Array:
        """Horizontal length of each segment, m."""
        return np.hypot(*np.diff(self.waypoints[:, :2], axis=0).T)

    def lengths_ahead(self, along: float) -> Array:
        """Horizontal length of each segment still ahead of the path point ``along`` m from
        the start (0 behind it, the part beyond it for the segment it is on), m."""
        cum = np.concatenate([[0.0], np.cumsum(self.segment_lengths())])
        return np.clip(cum[1:] - np.maximum(cum[:-1], along), 0.0, None)

    def segment_tracks(self) -> Array:
        """Ground track of each segment, rad clockwise from north (0 for a vertical segment)."""
        d = np.diff(self.waypoints[:, :2], axis=0)
        return np.arctan2(d[:, 1], d[:, 0])

    def required_glide_ratios(self) -> Array:
        """Horizontal length over altitude drop of each segment (seed eq. 6.4)."""
        return self.segment_lengths() / -np.diff(self.waypoints[:, 2])

    def length(self) -> float:
        """Total horizontal length, m."""
        return float(self.segment_lengths().sum())

    def segment_at(self, altitude: float) -> int:
        """Index of the segment that contains ``altitude`` (clipped to the path's range)."""
        h = float(np.clip(altitude, self.bottom, self.top))
        z = self.waypoints[:, 2]
        idx = int(np.searchsorted(-z, -h, side="right") - 1)
        return min(max(idx, 0), self.n_segments - 1)

    def point_at(self, altitude: float) -> Array:
        """``Gamma(h)``: the ``[N, E, U]`` point of the path at an altitude, m.

        Altitudes above the first or below the last waypoint are clipped to the path's ends.

        Parameters
        ----------
        altitude : float
            m, up.
        """
        if not is_finite(altitude):
            raise GuidanceError(f"altitude: expected a finite value in m, got "
                                f"{short_repr(altitude)}")
        h = float(np.clip(altitude, self.bottom, self.top))
        i = self.segment_at(h)
        a, b = self.waypoints[i], self.waypoints[i + 1]
        s = (a[2] - h) / (a[2] - b[2])
        return a + s * (b - a)

    def track_at(self, altitude: float) -> float:
        """Ground track of the segment at an altitude, rad clockwise from north."""
        return float(self.segment_tracks()[self.segment_at(altitude)])

    def glide_ratio_at(self, altitude: float) -> float:
        """Required glide ratio of the segment at an altitude."""
        return float(self.required_glide_ratios()[self.segment_at(altitude)])

    def sample(self, spacing: float = 1.0) -> Array:
        """Points along the path every ``spacing`` metres of horizontal distance (and each
        waypoint), shape (M, 3)."""
        if not (is_finite(spacing) and spacing > 0.0):
            raise GuidanceError(f"spacing: expected > 0 m, got {short_repr(spacing)}")
        out = [self.waypoints[:1]]
        for a, b, L in zip(self.waypoints[:-1], self.waypoints[1:], self.segment_lengths(),
                           strict=True):
            n = max(1, math.ceil(L / spacing))
            s = np.linspace(0.0, 1.0, n + 1)[1:, None]
            out.append(a + s * (b - a))
        return np.vstack(out)

    def locate(self, position: npt.ArrayLike) -> PathPoint:
        """Closest point of the path to a position (horizontally), with the tracking errors.

        Parameters
        ----------
        position : (3,) array
            ``[N, E, U]``, m.
        """
        arr = float_array(position)
        p = arr.ravel() if arr is not None else np.zeros(0)
        if p.size != 3 or not np.all(np.isfinite(p)):
            raise GuidanceError(f"position: expected 3 finite values N, E, U in m, got "
                                f"{short_repr(position)}")
        best: tuple[float, int, float] | None = None
        a_all = self.waypoints[:-1, :2]
        d_all = np.diff(self.waypoints[:, :2], axis=0)
        for i, (a, d) in enumerate(zip(a_all, d_all, strict=True)):
            dd = float(d @ d)
            s = 0.0 if dd == 0.0 else float(np.clip((p[:2] - a) @ d / dd, 0.0, 1.0))
            dist = float(np.linalg.norm(p[:2] - (a + s * d)))
            if best is None or dist < best[0] - 1e-12:
                best = (dist, i, s)
        assert best is not None
        _, i, s = best
        a, b = self.waypoints[i], self.waypoints[i + 1]
        point = a + s * (b - a)
        track = float(self.segment_tracks()[i])
        n_hat = np.array([-math.sin(track), math.cos(track)])
        lengths = self.segment_lengths()
        return PathPoint(
            segment=i,
            along=float(lengths[:i].sum() + s * lengths[i]),
            cross=float((p[:2] - point[:2]) @ n_hat),
            altitude_error=float(p[2] - point[2]),
            point=point,
            track=track,
        )

    # ------------------------------------------------------------------ feasibility
    def validate(self, envelope: GlideEnvelope, wind: npt.ArrayLike | None = None,
                 margin: float = 0.0) -> None:
        """Check every segment against what the vehicle can fly.

        Parameters
        ----------
        envelope : GlideEnvelope
            The vehicle's steady-flight limits.
        wind : (3,) array, optional
            Wind, north-east-up, m/s (still air when omitted).
        margin : float
            Fraction by which the usable glide range is shrunk at both ends (e.g. 0.05).

        Raises
        ------
        GuidanceError
            Naming the first segment that cannot be flown, its required glide ratio and the range
            the vehicle has on that track.
        """
        w = np.zeros(3) if wind is None else np.asarray(wind, dtype=float).ravel()
        where = "still air" if wind is None else f"wind {np.round(w, 2).tolist()} m/s"
        for i, (g, chi) in enumerate(zip(self.required_glide_ratios(), self.segment_tracks(),
                                         strict=True)):
            try:
                lo, hi = envelope.ground_glide_range(float(chi), w)
            except GuidanceError as exc:
                raise GuidanceError(f"segment {i}: {exc}") from None
            lo, hi = lo * (1.0 + margin), hi * (1.0 - margin)
            if not lo <= g <= hi:
                raise GuidanceError(
                    f"segment {i} (track {math.degrees(chi) % 360:.1f} deg): expected a required "
                    f"glide ratio in [{lo:.3f}, {hi:.3f}] in {where}, got {g:.3f}"
                )

    def is_feasible(self, envelope: GlideEnvelope, wind: npt.ArrayLike | None = None,
                    margin: float = 0.0) -> bool:
        """True when :meth:`validate` passes."""
        try:
            self.validate(envelope, wind, margin)
        except GuidanceError:
            return False
        return True

    def to_dict(self) -> dict[str, Any]:
        """JSON form: waypoints and per-segment numbers."""
        return {
            "waypoints": self.waypoints.tolist(),
            "segments": [
                {"index": i, "length_m": float(L), "track_deg": float(math.degrees(c) % 360.0),
                 "glide_ratio": float(g)}
                for i, (L, c, g) in enumerate(zip(self.segment_lengths(), self.segment_tracks(),
                                                  self.required_glide_ratios(), strict=True))
            ],
        }
