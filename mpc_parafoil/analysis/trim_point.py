"""A steady flight condition of a model: :class:`TrimPoint`, what
:func:`~mpc_parafoil.analysis.trim.trim` finds and the linearization, the polars and the performance
of a model start from.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil.model.base import STATE_NAMES

__all__ = ["TrimPoint"]

Array = npt.NDArray[np.float64]

_PHI, _THETA, _U, _V, _W = (STATE_NAMES.index(n) for n in ("phi", "theta", "u", "v", "w"))


@dataclass(frozen=True)
class TrimPoint:
    """A steady flight condition of a model in still air.

    Attributes
    ----------
    formulation, vehicle : str
        Where it came from.
    x : (nx,) array
        Full state of the model (position zero, canopy heading zero).
    u : (2,) array
        ``[delta_s, delta_a]``.
    airspeed : float
        Canopy airspeed, m/s.
    alpha, beta : float
        Canopy angle of attack (from the chord) and sideslip, rad.
    glide_ratio : float
        Horizontal over vertical speed (still air).
    sink_rate : float
        Descent rate, m/s (positive down).
    horizontal_speed : float
        m/s.
    turn_rate : float
        Heading rate ``psi_dot``, rad/s (positive turns right).
    residual : float
        Max-abs of the trimmed derivatives at the solution (eight for 12-state models).
    iterations : int
        Newton iterations taken (all continuation steps together).
    """

    formulation: str
    vehicle: str
    x: Array
    u: Array
    airspeed: float
    alpha: float
    beta: float
    glide_ratio: float
    sink_rate: float
    horizontal_speed: float
    turn_rate: float
    residual: float
    iterations: int

    @property
    def turn_radius(self) -> float:
        """Ground-track turn radius in still air, m (``inf`` for a straight glide)."""
        if abs(self.turn_rate) < 1e-12:
            return float("inf")
        return self.horizontal_speed / abs(self.turn_rate)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form printed by ``mpc-parafoil trim`` (degrees where named ``_deg``)."""
        return {
            "airspeed": self.airspeed,
            "alpha_deg": float(np.rad2deg(self.alpha)),
            "beta_deg": float(np.rad2deg(self.beta)),
            "theta_deg": float(np.rad2deg(self.x[_THETA])),
            "phi_deg": float(np.rad2deg(self.x[_PHI])),
            "u": float(self.x[_U]),
            "v": float(self.x[_V]),
            "w": float(self.x[_W]),
            "glide_ratio": self.glide_ratio,
            "sink_rate": self.sink_rate,
            "turn_rate_deg_s": float(np.rad2deg(self.turn_rate)),
            "x": [float(v) for v in self.x],
            "residual": self.residual,
        }
