"""What the vehicle can fly: glide ratios, speeds and turns, in still air and in a wind.

:class:`GlideEnvelope` is built from a glide polar (and optionally the turn performance) of a
model, so every feasibility limit in the guidance layer comes from trims of the one model.

Wind triangle (horizontal, north-east components, track angle ``chi`` and heading ``psi``
clockwise from north): with the along-track and right-of-track wind components
``w_t = w . t``, ``w_n = w . n`` (``t = [cos chi, sin chi]``, ``n = [-sin chi, cos chi]``), flying
the track needs the heading ``psi = chi - asin(w_n / V_h)`` and gives the ground speed
``V_g = sqrt(V_h^2 - w_n^2) + w_t``; it is impossible when ``|w_n| >= V_h`` or ``V_g <= 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import float_array, is_finite, is_real, short_repr
from mpc_parafoil.analysis.polar import GlidePolar, TurnPerformance
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance._common import _vec3

__all__ = ["GlideEnvelope", "glide_limits", "ground_speeds", "wind_triangle"]

Array = npt.NDArray[np.float64]


def wind_triangle(track: float, wind: npt.ArrayLike, horizontal_airspeed: float
                  ) -> tuple[float, float]:
    """Heading and ground speed that fly a ground track in a horizontal wind.

    Parameters
    ----------
    track : float
        Desired ground track, rad clockwise from north.
    wind : (2,) or (3,) array
        Wind north, east (, up), m/s.
    horizontal_airspeed : float
        Horizontal speed through the air, m/s.

    Returns
    -------
    heading : float
        rad clockwise from north.
    ground_speed : float
        m/s along the track.

    Raises
    ------
    GuidanceError
        When the cross-track wind is at least the airspeed or the wind pushes the vehicle
        backwards along the track.
    """
    w = np.asarray(wind, dtype=float).ravel()[:2]
    if not (np.all(np.isfinite(w)) and math.isfinite(track)):
        raise GuidanceError(f"wind triangle: expected finite track and wind, got {track}, {w}")
    if not horizontal_airspeed > 0.0:
        raise GuidanceError(f"horizontal_airspeed: expected > 0 m/s, got {horizontal_airspeed}")
    t_hat = np.array([math.cos(track), math.sin(track)])
    n_hat = np.array([-math.sin(track), math.cos(track)])
    w_t, w_n = float(w @ t_hat), float(w @ n_hat)
    if abs(w_n) >= horizontal_airspeed:
        raise GuidanceError(
            f"wind triangle: expected a cross-track wind below the horizontal airspeed "
            f"{horizontal_airspeed:.2f} m/s, got {abs(w_n):.2f} m/s (the track "
            f"{math.degrees(track) % 360:.1f} deg cannot be held)"
        )
    ground = math.sqrt(horizontal_airspeed**2 - w_n**2) + w_t
    if ground <= 0.0:
        raise GuidanceError(
            f"wind triangle: expected a positive ground speed along the track "
            f"{math.degrees(track) % 360:.1f} deg, got {ground:.2f} m/s (headwind "
            f"{-w_t:.2f} m/s against {horizontal_airspeed:.2f} m/s of airspeed)"
        )
    return track - math.asin(w_n / horizontal_airspeed), ground


@dataclass(frozen=True)
class GlideEnvelope:
    """Steady-flight limits of a vehicle, from its trims.

    Attributes
    ----------
    delta_s : (K,) array
        Symmetric brake settings of the polar.
    horizontal_speed : (K,) array
        Horizontal airspeed in a straight glide, m/s.
    sink_rate : (K,) array
        Still-air sink rate, m/s (positive down).
    min_turn_radius : float
        Smallest still-air turn radius, m (``inf`` if no turn data).
    max_turn_rate : float
        Largest turn rate, rad/s (0 if no turn data).
    """

    delta_s: Array
    horizontal_speed: Array
    sink_rate: Array
    min_turn_radius: float = math.inf
    max_turn_rate: float = 0.0

    def __post_init__(self) -> None:
        ds = float_array(self.delta_s)
        if ds is None or ds.ndim != 1 or not np.all((ds >= 0.0) & (ds <= 1.0)):
            raise GuidanceError(f"GlideEnvelope.delta_s: expected a (K,) array of symmetric "
                                f"brake settings in [0, 1], got {short_repr(self.delta_s)}")
        n = ds.size
        if n == 0:
            raise GuidanceError("GlideEnvelope.delta_s: expected at least one brake setting, "
                                "got none")
        object.__setattr__(self, "delta_s", ds)
        for name in ("horizontal_speed", "sink_rate"):
            arr = float_array(getattr(self, name))
            if arr is None or arr.shape != (n,) or not np.all(np.isfinite(arr)) \
                    or np.any(arr <= 0):
                raise GuidanceError(f"GlideEnvelope.{name}: expected {n} positive values (one "
                                    f"per delta_s), got {short_repr(getattr(self, name))}")
            object.__setattr__(self, name, arr)
        radius = self.min_turn_radius
        if not ((is_finite(radius) or (is_real(radius) and radius == math.inf))
                and radius > 0.0):
            raise GuidanceError(f"GlideEnvelope.min_turn_radius: expected > 0 m, "
                                f"got {short_repr(radius)}")
        if not (is_finite(self.max_turn_rate) and self.max_turn_rate >= 0.0):
            raise GuidanceError(f"GlideEnvelope.max_turn_rate: expected a finite value >= 0 "
                                f"rad/s, got {short_repr(self.max_turn_rate)}")

    @classmethod
    def from_polar(cls, polar: GlidePolar, turns: TurnPerformance | None = None
                   ) -> GlideEnvelope:
        """Build from a glide polar and, optionally, the turn performance.

        Parameters
        ----------
        polar : GlidePolar
            Straight glides over symmetric brake.
        turns : TurnPerformance, optional
            Steady turns (for the minimum turn radius and the maximum turn rate).
        """
        return cls(
            delta_s=np.asarray(polar.delta_s, dtype=float),
            horizontal_speed=np.asarray(polar.horizontal_speed, dtype=float),
            sink_rate=np.asarray(polar.sink_rate, dtype=float),
            min_turn_radius=turns.min_turn_radius() if turns is not None else math.inf,
            max_turn_rate=turns.max_turn_rate() if turns is not None else 0.0,
        )

    def still_air_glide_range(self) -> tuple[float, float]:
        """Smallest and largest still-air glide ratio over the brake range."""
        g = self.horizontal_speed / self.sink_rate
        return float(g.min()), float(g.max())

    def ground_glide_ratios(self, track: float, wind: npt.ArrayLike) -> Array:
        """Ground glide ratio along ``track`` (rad) in ``wind`` (NEU m/s) for each brake setting;
        NaN where the track cannot be held."""
        w = np.zeros(3)
        w_in = np.asarray(wind, dtype=float).ravel()
        w[: w_in.size] = w_in
        out = np.full(self.delta_s.shape, np.nan)
        for i, (vh, sink) in enumerate(zip(self.horizontal_speed, self.sink_rate, strict=True)):
            eff_sink = sink - w[2]
            if eff_sink <= 0.0:
                continue  # rising air stronger than the sink: no glide slope defined
            try:
                _, vg = wind_triangle(track, w, float(vh))
            except GuidanceError:
                continue
            out[i] = vg / eff_sink
        return out

    def ground_glide_range(self, track: float, wind: npt.ArrayLike = (0.0, 0.0, 0.0)
                           ) -> tuple[float, float]:
        """Smallest and largest ground glide ratio that holds ``track`` (rad) in ``wind``.

        Parameters
        ----------
        track : float
            Ground track, rad clockwise from north.
        wind : (3,) array
            Wind, north-east-up, m/s.

        Raises
        ------
        GuidanceError
            If no brake setting can hold the track in that wind.
        """
        g = self.ground_glide_ratios(track, wind)
        if np.all(np.isnan(g)):
            raise GuidanceError(
                f"track {math.degrees(track) % 360:.1f} deg: expected a brake setting that holds "
                f"it in the wind {np.round(np.asarray(wind, float), 2).tolist()} m/s, got none "
                f"(horizontal airspeed {self.horizontal_speed.min():.2f} to "
                f"{self.horizontal_speed.max():.2f} m/s)"
            )
        return float(np.nanmin(g)), float(np.nanmax(g))


# ---------------------------------------------------------------------------- ground glide limits
def ground_speeds(tracks: Array, wind: Array, horizontal_speed: Array) -> tuple[Array, Array]:
    """Wind triangle of many tracks and airspeeds at once (vectorised :func:`wind_triangle`).

    Parameters
    ----------
    tracks : (M,) array
        Ground tracks, rad clockwise from north.
    wind : (2,) or (3,) array
        Wind north, east (, up), m/s; only the horizontal part is used.
    horizontal_speed : (K,) array
        Horizontal airspeeds, m/s.

    Returns
    -------
    ground_speed : (M, K) array
        m/s along each track at each airspeed (meaningless where not ``holds``).
    holds : (M, K) bool array
        Where the track can be held with headway: cross-track wind below the airspeed and a
        positive ground speed.
    """
    chi = np.asarray(tracks, dtype=float)[:, None]
    w_t = wind[0] * np.cos(chi) + wind[1] * np.sin(chi)
    w_n = -wind[0] * np.sin(chi) + wind[1] * np.cos(chi)
    vh = np.asarray(horizontal_speed, dtype=float)[None, :]
    vg = np.sqrt(np.maximum(vh**2 - w_n**2, 0.0)) + w_t
    return vg, (np.abs(w_n) < vh) & (vg > 0.0)


def glide_limits(envelope: GlideEnvelope, tracks: npt.ArrayLike, wind: npt.ArrayLike,
                 margin: float = 0.0) -> Array:
    """Margined ground glide range of many tracks at once (vectorised
    :meth:`GlideEnvelope.ground_glide_range`).

    Parameters
    ----------
    envelope : GlideEnvelope
        The vehicle's straight-glide limits.
    tracks : (M,) array
        Ground tracks, rad clockwise from north.
    wind : (3,) array
        Wind, north-east-up, m/s.
    margin : float
        As in :meth:`PathDatabase.validate`.

    Returns
    -------
    (M, 2) array
        ``[lo (1 + margin), hi (1 - margin)]`` per track; NaN where no brake holds the track.
    """
    w = _vec3("wind", wind)
    vg, ok = ground_speeds(np.atleast_1d(np.asarray(tracks, dtype=float)), w,
                           envelope.horizontal_speed)
    sink = envelope.sink_rate[None, :] - w[2]
    ok &= sink > 0.0
    g = np.where(ok, vg / np.where(sink > 0.0, sink, 1.0), np.nan)
    any_ok = ok.any(axis=1)
    lo = np.where(any_ok, np.where(ok, g, np.inf).min(axis=1), np.nan)
    hi = np.where(any_ok, np.where(ok, g, -np.inf).max(axis=1), np.nan)
    return np.column_stack([lo * (1.0 + margin), hi * (1.0 - margin)])
