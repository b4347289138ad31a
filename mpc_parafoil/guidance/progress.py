"""The vehicle's progress along the path it flies, kept from one autopilot step to the next.

Locating the vehicle on its path by the closest point (within an altitude window) is
stateless, and on a path that crosses or passes near itself it can pick a later part: the far
side of an orbit, the return leg of a trombone. The vehicle is then "located" tens of metres
further along than it has flown, the references skip the part of the pattern in between, and
the energy it was to burn is not burned (measured: a calm-air drop from 150 m in a 5 m/s wind
arrived 15 m high after its located position jumped 73 m in one 0.25 s step).

:class:`PathProgress` keeps the last located position ``s`` (m along the path) and where the
vehicle was then, and gives the range the next search may use: from ``s - back`` to
``s + slack + factor d``, with ``d`` the ground distance the vehicle has moved since (the
projection on a path runs faster than the vehicle only inside a turn: ``R / (R - e)`` for a
vehicle ``e`` m inside a turn of radius ``R``; ``factor = 1.5`` allows ``e`` up to ``R / 3``).
The slack is per step and small, so a vehicle that leaves its path is pursued back to where it
left it, not forward to where the path happens to come close. A new path (a re-plan) or a
reset starts without a range.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.path import PathDatabase

__all__ = ["PROGRESS_BOUNDS", "PathProgress"]

PROGRESS_BOUNDS = (10.0, 1.0, 1.5)  # the defaults: back (m), slack per step (m), factor


class PathProgress:
    """Where along its path the vehicle was at the last step (module docstring).

    Parameters
    ----------
    back : float
        How far behind the last position the search may go, m (the vehicle can fall back
        along a turn it overshoots).
    slack : float
        Extra range ahead per step, m.
    factor : float
        Multiplier (>= 1) on the ground distance moved since the last step.
    """

    def __init__(self, back: float = PROGRESS_BOUNDS[0], slack: float = PROGRESS_BOUNDS[1],
                 factor: float = PROGRESS_BOUNDS[2]) -> None:
        for name, value, low in (("back", back, 0.0), ("slack", slack, 0.0),
                                 ("factor", factor, 1.0)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= low):
                raise GuidanceError(f"{name}: expected a finite number >= {low:g}, "
                                    f"got {value!r}")
        self.back, self.slack, self.factor = float(back), float(slack), float(factor)
        self.reset()

    def reset(self) -> None:
        """Forget the last position (the next search is unrestricted)."""
        self._path: PathDatabase | None = None
        self._along = math.nan
        self._where = np.full(2, np.nan)

    def window(self, path: PathDatabase, position: npt.ArrayLike) -> tuple[float, float] | None:
        """The along-path range, m, to search the vehicle in on ``path`` at ``position``
        (``[N, E, ...]``, m), or ``None`` (first step, new path, non-finite position)."""
        if path is not self._path:
            return None
        p = np.asarray(position, dtype=float)[:2]
        moved = float(np.hypot(*(p - self._where)))
        if not math.isfinite(moved):
            return None
        return self._along - self.back, self._along + self.slack + self.factor * moved

    def update(self, path: PathDatabase, along: float, position: npt.ArrayLike) -> None:
        """Record the vehicle ``along`` m down ``path`` at ``position`` (``[N, E, ...]``, m)."""
        p = np.asarray(position, dtype=float)[:2]
        if math.isfinite(along) and bool(np.all(np.isfinite(p))):
            self._path, self._along, self._where = path, float(along), p.copy()
