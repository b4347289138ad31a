"""Small helpers shared by the guidance modules: 3-vectors, unit vectors of a track, angles.

Positions are ``[N, E, U]`` in m, angles rad clockwise from north.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import float_array, short_repr
from mpc_parafoil.errors import GuidanceError

Array = npt.NDArray[np.float64]
TWO_PI = 2.0 * math.pi


def _vec3(name: str, value: Any) -> Array:
    arr = float_array(value)
    if arr is None:
        raise GuidanceError(f"{name}: expected 3 numbers N, E, U, got {short_repr(value)}")
    v = np.array(arr, dtype=float).ravel()
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise GuidanceError(f"{name}: expected 3 finite values N, E, U, got {v.tolist()}")
    v.flags.writeable = False
    return v


def _t(chi: float) -> Array:
    return np.array([math.cos(chi), math.sin(chi)])


def _n(chi: float) -> Array:
    """Unit vector to the right of the track ``chi``."""
    return np.array([-math.sin(chi), math.cos(chi)])


def _deg(chi: float) -> float:
    return math.degrees(chi) % 360.0
