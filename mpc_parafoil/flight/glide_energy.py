"""The glide polar's speeds and the energy feedforward brake of the autopilots.

:class:`SpeedTable` holds the straight glide's horizontal airspeed and sink over the symmetric
brake (the glide polar) and finds the brake whose glide ends the rest of a path at its end
altitude (:meth:`SpeedTable.energy_brake`): along the current track, or segment by segment
with the turn budget's extra sink in the turns. :func:`expected_updraft` is the vertical wind
it plans that glide with. Speeds in m/s, brakes in [0, 1], tracks rad clockwise from north.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.performance import performance
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.envelope import ground_speeds, wind_triangle
from mpc_parafoil.guidance.lookahead import LookaheadCommand
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.turn_budget import TurnBudget
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.world.navigation import Estimate

__all__ = ["SpeedTable", "expected_updraft"]

Array = npt.NDArray[np.float64]
T = TypeVar("T")


def expected_updraft(updraft: float, height: float, airspeed: float, time_to_go: float
                     ) -> float:
    """The vertical wind to plan the rest of the glide with, m/s: the mean over the time to go
    of a first-order vertical gust that is ``updraft`` now.

    A vertical gust of the low-altitude Dryden model (MIL-F-8785C) has the length scale
    ``L_w = h``, the height above the ground, so it decorrelates in ``tau = h / V`` (3-7 s at
    20-60 m for warg-2006); its expected value ``T`` s ahead is ``w exp(-T / tau)``, and the
    mean over the next ``T`` s is ``w (tau / T) (1 - exp(-T / tau))``. Planning the brake with
    the gust of the moment (the estimate's vertical wind, the true one with perfect navigation)
    steepens or flattens the whole remaining glide for a gust that is gone in a few seconds
    (measured, 16 seeded light-turbulence default drops, lmpc: median |vertical| at the window
    4.4 m with the gust of the moment, 4.0 m with this mean, mean 5.6 and 5.0 m; 9 drops
    better, 6 worse; the median miss distance stays 4.5 m, the lateral moving 0.72 to 0.88 m).

    Parameters
    ----------
    updraft : float
        Vertical wind now, m/s (positive up).
    height : float
        Height above the ground, m (floored at 3 m).
    airspeed : float
        Airspeed the gust is flown through at, m/s.
    time_to_go : float
        Time to the end of the path, s (``inf``: the gust is not planned with at all).
    """
    tau = max(height, 3.0) / max(airspeed, 1e-3)
    if not time_to_go > 0.0:
        return updraft
    if not math.isfinite(time_to_go):
        return 0.0
    x = time_to_go / tau
    return updraft * (-math.expm1(-x)) / x


class SpeedTable:
    """Horizontal airspeed and sink of the straight glide at a symmetric brake (glide polar):
    the wind triangle needs the speed the vehicle flies now, not the design point's."""

    def __init__(self, model: ParafoilModel) -> None:
        polar = performance(model).speed_polar
        self.brakes = np.asarray(polar.delta_s)
        self.speeds = np.asarray(polar.horizontal_speed)
        self.sinks = np.asarray(polar.sink_rate)
        self.best = int(np.argmax(self.speeds / self.sinks))
        budget = TurnBudget.from_model(model)
        k = budget.turn_sink if budget.turn_sink is not None else np.zeros(budget.delta_s.size)
        # extra sink of a turn, s (1 + k (r / r_full)^2), at the table's brakes
        self.turn_k = np.interp(self.brakes, budget.delta_s, k)
        self.full_rate = np.interp(self.brakes, budget.delta_s, budget.steady_rate)

    def __call__(self, delta_s: float) -> float:
        return float(np.interp(delta_s, self.brakes, self.speeds))

    def guide(self, guidance: Callable[[float], T], airspeed: float) -> T:
        """Run ``guidance(airspeed)``; when a gust (or the wind estimate) is stronger than that
        airspeed allows, run it again at the fastest airspeed, which the glide loop then asks
        for. A second GuidanceError propagates."""
        try:
            return guidance(airspeed)
        except GuidanceError:
            return guidance(float(self.speeds.max()))

    def energy_brake(self, path: PathDatabase, cmd: LookaheadCommand, estimate: Estimate,
                     default: float, expected_gust: bool = True,
                     feedforward: str = "track") -> float:
        """Brake for the ground glide ratio that ends the remaining path at its end altitude
        (``default`` within 1 m of the end altitude or 5 m of the end), in the estimated
        horizontal wind and the vertical wind expected over the time to go
        (:func:`expected_updraft`; time to go and gust time constant at the polar's mean
        horizontal airspeed), not the gust of the moment; with ``expected_gust=False`` the
        estimate's vertical wind as it is. ``feedforward="track"``: the whole rest of the path
        at the ground speed of the current track; ``"path"``: each remaining segment on its
        own track, turns with their extra sink (:meth:`brake_for_path_drop`)."""
        remaining = max(path.length() - cmd.along, 0.0)
        drop = float(estimate.x[2] - path.bottom)
        if drop > 1.0 and remaining > 5.0:
            wind = np.array(estimate.wind, dtype=float)
            speed = float(self.speeds.mean())  # the polar's mean horizontal airspeed
            if expected_gust:
                wind[2] = expected_updraft(float(wind[2]), float(estimate.x[2]), speed,
                                           remaining / speed)
            if feedforward == "path":
                return self.brake_for_path_drop(path, cmd.along, drop, wind)
            return self.brake_for_ground_glide(remaining / drop, cmd.track, wind)
        return default

    def brake_for_path_drop(self, path: PathDatabase, along: float, drop: float,
                            wind: Array) -> float:
        """One brake for the rest of ``path`` from ``along`` (m over the ground) that takes
        ``drop`` m over it, each segment flown on its own track through the wind triangle, on
        the branch from best glide to full brake (clipped to it). A turn ahead counts at the
        ground speeds of its own tracks: the tailwind side of an orbit does not set the brake
        for the whole of it. A segment that turns sinks more, by the turn budget's
        ``1 + k (r / r_full)^2`` at the rate ``r`` its track changes at (half the turn at each
        of its ends, over its flight time)."""
        lengths, rest = path.segment_lengths(), path.lengths_ahead(along)
        keep = rest > 0.0
        if not np.any(keep):
            return float(self.brakes[-1])
        tracks = path.segment_tracks()
        turn = np.abs(np.angle(np.exp(1j * np.diff(tracks))))  # at the inner waypoints, rad
        turn = 0.5 * (np.concatenate([[0.0], turn]) + np.concatenate([turn, [0.0]]))
        vg, holds = ground_speeds(tracks[keep], wind, self.speeds[self.best:])
        sink = self.sinks[None, self.best:] - wind[2]
        ok = np.all(holds, axis=0) & (sink[0] > 0.0)
        if not np.any(ok):
            return float(self.brakes[-1])
        vg = np.where(vg > 0.0, vg, 1.0)
        rate = turn[keep][:, None] * vg / np.maximum(lengths[keep][:, None], 1e-9)
        factor = 1.0 + self.turn_k[None, self.best:] * (rate / self.full_rate[None, self.best:])**2
        drops = (rest[keep][:, None] * sink * factor / vg).sum(axis=0)
        db, bb = drops[ok], self.brakes[self.best:][ok]  # drop grows with brake on this branch
        return float(np.interp(drop, np.maximum.accumulate(db), bb))

    def brake_for_ground_glide(self, glide: float, track: float, wind: Array) -> float:
        """Brake whose ground glide ratio along ``track`` in ``wind`` is ``glide``, on the
        branch from best glide to full brake (clipped to it)."""
        g = np.full(self.brakes.size, np.nan)
        for i, (vh, sink) in enumerate(zip(self.speeds, self.sinks, strict=True)):
            try:
                _, vg = wind_triangle(track, wind, float(vh))
            except GuidanceError:
                continue
            if sink - wind[2] > 0:
                g[i] = vg / (sink - wind[2])
        gb, bb = g[self.best:], self.brakes[self.best:]
        ok = np.isfinite(gb)
        if not np.any(ok):
            return float(self.brakes[-1])
        gb, bb = gb[ok][::-1], bb[ok][::-1]  # increasing glide ratio
        return float(np.interp(glide, gb, bb))
