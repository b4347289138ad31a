"""Helpers shared by :mod:`mpc_parafoil.world.wind` and :mod:`mpc_parafoil.world.turbulence`
(private).

Validation of wind-field settings (every failure a :class:`~mpc_parafoil.errors.WindError` naming
the class, the field and its unit) and the meteorological direction convention: ``from_deg`` is
where the wind blows **from**, degrees clockwise from north.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite, short_repr
from mpc_parafoil.errors import WindError

Array = npt.NDArray[np.float64]

Rule = tuple[str, Callable[[float], bool]]
_SPEED: Rule = (">= 0 m/s", lambda v: v >= 0.0)
_DIRECTION: Rule = ("in [0, 360] deg (direction the wind blows from, clockwise from north)",
                    lambda v: 0.0 <= v <= 360.0)


def _number(owner: str, name: str, value: Any, expected: str, ok: Callable[[float], bool]) -> float:
    """``float(value)`` if it is a finite real number satisfying ``ok``, else a WindError."""
    if not is_finite(value):  # also a bool, a non-number or an integer beyond the float range
        raise WindError(f"{owner}.{name}: expected a finite number {expected}, "
                        f"got {short_repr(value)}")
    v = float(value)
    if not (math.isfinite(v) and ok(v)):
        raise WindError(f"{owner}.{name}: expected a finite number {expected}, got {v!r}")
    return v


def _set(obj: object, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


def _validate(obj: object, rules: dict[str, Rule]) -> None:
    """Check the fields named in ``rules`` in order and store them as floats."""
    for name, (expected, ok) in rules.items():
        _set(obj, name, _number(type(obj).__name__, name, getattr(obj, name), expected, ok))


def _time(t: Any) -> float:
    if not is_finite(t):
        raise WindError(f"t: expected a finite time in s, got {t!r}")
    return float(t)


def _altitude(position: npt.ArrayLike) -> float:
    p = np.asarray(position, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise WindError(f"position: expected 3 finite north-east-up components in m, "
                        f"got {np.asarray(position).tolist()}")
    return float(p[2])


def _downwind(from_deg: float) -> Array:
    """Horizontal unit vector (north, east, up) pointing downwind of a wind from ``from_deg``."""
    a = math.radians(from_deg)
    return np.array([-math.cos(a), -math.sin(a), 0.0])
