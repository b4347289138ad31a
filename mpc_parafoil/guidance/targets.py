"""What a path delivers to: a point on the ground or a window in a vertical facade.

:class:`GroundTarget` and :class:`WindowTarget` are the targets of
:func:`~mpc_parafoil.guidance.planner.plan`; :meth:`WindowTarget.crossing` finds where a path
crosses the facade plane (a :class:`WindowCrossing`). Positions are ``[N, E, U]`` in m, angles
clockwise from north.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite, short_repr
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance._common import TWO_PI, Array, _n, _t, _vec3

__all__ = ["GroundTarget", "Target", "WindowCrossing", "WindowTarget"]


@dataclass(frozen=True)
class GroundTarget:
    """A point on the ground to land on.

    Attributes
    ----------
    position : (3,) array
        ``[N, E, U]`` of the target, m; ``U`` is the ground elevation there (0 for flat ground
        at the release datum). The path ends on this point.
    final_track_deg : float or None
        Ground track of the final approach, deg clockwise from north; ``None`` (default) flies
        the final into the wind, or straight in from the release in calm air.
    """

    position: Array
    final_track_deg: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec3("GroundTarget.position", self.position))
        if self.final_track_deg is not None and not is_finite(self.final_track_deg):
            raise GuidanceError(f"GroundTarget.final_track_deg: expected a finite angle in deg "
                                f"or None, got {short_repr(self.final_track_deg)}")

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return {"kind": "ground", "position": self.position.tolist(),
                "final_track_deg": self.final_track_deg}


@dataclass(frozen=True)
class WindowCrossing:
    """Where a path crosses a facade plane.

    Attributes
    ----------
    point : (3,) array
        Crossing point ``[N, E, U]``, m.
    lateral : float
        Offset from the window centre along the facade, m, positive to the right seen from
        outside looking in.
    vertical : float
        Offset from the window centre, m, positive up.
    segment : int
        Index of the path segment that crosses.
    inside : bool
        True when the crossing is inside the window rectangle.
    """

    point: Array
    lateral: float
    vertical: float
    segment: int
    inside: bool


@dataclass(frozen=True)
class WindowTarget:
    """A window in a vertical facade, to be flown through from outside.

    Attributes
    ----------
    centre : (3,) array
        ``[N, E, U]`` of the window centre, m.
    normal_deg : float
        Outward normal of the facade (from the building to the outside), deg clockwise from
        north. The final approach flies against it, on the track ``normal_deg + 180``.
    width : float
        Horizontal size of the window, m (default 1).
    height : float
        Vertical size of the window, m (default 1).
    """

    centre: Array
    normal_deg: float
    width: float = 1.0
    height: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _vec3("WindowTarget.centre", self.centre))
        if not is_finite(self.normal_deg):
            raise GuidanceError(f"WindowTarget.normal_deg: expected a finite angle in deg, "
                                f"got {short_repr(self.normal_deg)}")
        for name in ("width", "height"):
            value = getattr(self, name)
            if not (is_finite(value) and value > 0.0):
                raise GuidanceError(f"WindowTarget.{name}: expected a positive size in m, "
                                    f"got {short_repr(value)}")

    @property
    def normal(self) -> Array:
        """Outward unit normal, ``[N, E]``."""
        return _t(math.radians(self.normal_deg))

    @property
    def approach_track(self) -> float:
        """Final approach ground track, rad clockwise from north (against the normal)."""
        return math.radians(self.normal_deg + 180.0) % TWO_PI

    def outside_distance(self, points: npt.ArrayLike) -> Array:
        """Horizontal distance of points ``(M, 2 or 3)`` outside the facade plane, m (negative
        inside the building)."""
        p = np.atleast_2d(np.asarray(points, dtype=float))[:, :2]
        return np.asarray((p - self.centre[:2]) @ self.normal, dtype=float)

    def crossing(self, waypoints: npt.ArrayLike) -> WindowCrossing | None:
        """The first crossing of the facade plane from outside by a polyline, or ``None``.

        Parameters
        ----------
        waypoints : (K, 3) array
            ``[N, E, U]`` polyline, m.
        """
        wp = np.asarray(waypoints, dtype=float)
        d = self.outside_distance(wp)
        for i in range(len(wp) - 1):
            if d[i] > 0.0 >= d[i + 1]:
                p = wp[i] + d[i] / (d[i] - d[i + 1]) * (wp[i + 1] - wp[i])
                lateral = float((p[:2] - self.centre[:2]) @ _n(self.approach_track))
                vertical = float(p[2] - self.centre[2])
                inside = abs(lateral) <= 0.5 * self.width and abs(vertical) <= 0.5 * self.height
                return WindowCrossing(p, lateral, vertical, i, inside)
        return None

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return {"kind": "window", "centre": self.centre.tolist(), "normal_deg": self.normal_deg,
                "width": self.width, "height": self.height}


Target = GroundTarget | WindowTarget
