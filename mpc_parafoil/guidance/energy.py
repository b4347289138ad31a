"""Energy in flight: the altitude band the brake alone can bring to the end of the path.

From a point ``s`` along a planned path (ground waypoints ``[N, E, U]`` in m) the rest of the
path, ``L(s)`` m over the ground, is flown at a ground glide ratio ``G_k`` per segment that the
symmetric brake sets between the steepest ``G_lo(chi_k)`` and the flattest ``G_hi(chi_k)`` of the
glide envelope on that segment's track ``chi_k`` in the (mean, horizontal) wind. The drop the
brake can take over the rest of the path is therefore the band

.. math::

    D_{flat} = \\sum_k \\ell_k / G_{hi}(\\chi_k) \\;\\le\\; D \\;\\le\\;
    D_{steep} = \\sum_k \\ell_k / G_{lo}(\\chi_k),

and the *brake authority* used is ``f = (h - D_flat) / (D_steep - D_flat)`` for a height ``h``
above the path's end: ``f = 0`` needs the flattest glide all the way, ``f = 1`` the steepest,
``f < 0`` arrives low whatever the brake does and ``f > 1`` high. :class:`EnergyState` holds
the numbers; the re-planner (:class:`~mpc_parafoil.guidance.replan.Replanner`) re-plans when
``f`` leaves a band around the middle, so that the brake keeps authority for the gusts still
to come. The band counts straight glides only (the extra sink of turns is not in the polar).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite, short_repr
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance._common import _vec3
from mpc_parafoil.guidance.envelope import GlideEnvelope, glide_limits
from mpc_parafoil.guidance.path import PathDatabase

__all__ = ["EnergyState", "energy_state"]


@dataclass(frozen=True)
class EnergyState:
    """Where the vehicle's height stands in the brake's band (module docstring).

    Attributes
    ----------
    height : float
        Height above the path's end, m.
    remaining : float
        Ground length of the rest of the path, m.
    drop_flat, drop_steep : float
        Drop over the rest of the path at the flattest and at the steepest glide, m
        (``inf`` for the flattest when a segment's track cannot be held).
    """

    height: float
    remaining: float
    drop_flat: float
    drop_steep: float

    @property
    def authority(self) -> float:
        """Brake authority the rest of the path needs: 0 flattest, 1 steepest (< 0: low,
        > 1: high; 0.5 when the band is empty)."""
        band = self.drop_steep - self.drop_flat
        if not (math.isfinite(band) and band > 1e-9):
            return 0.5 if self.height <= self.drop_steep else math.inf
        return (self.height - self.drop_flat) / band

    @property
    def excess(self) -> float:
        """Height above the band's middle, m (positive: energy to burn)."""
        return self.height - 0.5 * (self.drop_flat + self.drop_steep)


def energy_state(path: PathDatabase, along: float, altitude: float, envelope: GlideEnvelope,
                 wind: npt.ArrayLike) -> EnergyState:
    """The energy state of a vehicle ``along`` m down a path at ``altitude`` m.

    Parameters
    ----------
    path : PathDatabase
        The path being flown.
    along : float
        Ground distance from the path's start to the vehicle's path point, m (clipped to the
        path).
    altitude : float
        The vehicle's altitude U, m.
    envelope : GlideEnvelope
        The vehicle's straight-glide limits.
    wind : (3,) array
        Mean wind, north-east-up m/s; its vertical part is not used (a gust is not planned
        with).
    """
    if not isinstance(path, PathDatabase):
        raise GuidanceError(f"path: expected a PathDatabase, got {type(path).__name__}")
    if not (is_finite(along) and is_finite(altitude)):
        raise GuidanceError(f"along, altitude: expected finite numbers in m, got "
                            f"{short_repr(along)}, {short_repr(altitude)}")
    w = _vec3("wind", wind)
    rest = path.lengths_ahead(float(along))
    keep = rest > 0.0
    height = float(altitude) - path.bottom
    if not np.any(keep):
        return EnergyState(height, 0.0, 0.0, 0.0)
    limits = glide_limits(envelope, path.segment_tracks()[keep], [w[0], w[1], 0.0])
    with np.errstate(divide="ignore", invalid="ignore"):
        flat = np.where(np.isfinite(limits[:, 1]), rest[keep] / limits[:, 1], math.inf)
        steep = np.where(np.isfinite(limits[:, 0]), rest[keep] / limits[:, 0], math.inf)
    return EnergyState(height, float(rest.sum()), float(flat.sum()), float(steep.sum()))

