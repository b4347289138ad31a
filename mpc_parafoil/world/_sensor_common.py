"""Validation helpers shared by :mod:`mpc_parafoil.world.measurements` and
:mod:`mpc_parafoil.world.sensors`.

Private. Every failure is a :class:`~mpc_parafoil.errors.SensorError` of the form
``"<owner>.<field>: expected <what and unit>, got <value>"``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite
from mpc_parafoil.errors import SensorError
from mpc_parafoil.model.base import STATE_NAMES

Array = npt.NDArray[np.float64]
NX = len(STATE_NAMES)  # state length


def _fail(owner: str, name: str, expected: str, got: Any) -> SensorError:
    return SensorError(f"{owner}.{name}: expected {expected}, got {got!r}")


def _is_real(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _scalar(owner: str, name: str, value: Any, unit: str, rule: str = "finite") -> float:
    """A finite real; ``rule`` "positive" (> 0), "nonneg" (>= 0) or "finite"."""
    expected = {"positive": f"a finite value > 0 {unit}", "nonneg": f"a finite value >= 0 {unit}",
                "finite": f"a finite value in {unit}"}[rule]
    if not is_finite(value):  # a real number representable as a finite float
        raise _fail(owner, name, expected, value)
    v = float(value)
    if (rule == "positive" and v <= 0.0) or (rule == "nonneg" and v < 0.0):
        raise _fail(owner, name, expected, value)
    return v


def _vec3(owner: str, name: str, value: Any, unit: str) -> tuple[float, ...]:
    """Three finite values >= 0 (a scalar applies to all three axes)."""
    expected = f"a value or 3 values, finite and >= 0 {unit}"
    items = [value] * 3 if _is_real(value) else value
    try:
        out = tuple(float(v) for v in items if _is_real(v))
        n = len(items)
    except (TypeError, OverflowError):
        raise _fail(owner, name, expected, value) from None
    if n != 3 or len(out) != 3 or not all(math.isfinite(v) and v >= 0.0 for v in out):
        raise _fail(owner, name, expected, value)
    return out


def _dropouts(owner: str, value: Any) -> tuple[tuple[float, float], ...]:
    """Sorted, non-overlapping windows ``(t_start, t_end)``, ``t_start < t_end``; touching is ok."""
    try:
        if isinstance(value, (Mapping, str, bytes)):  # iterable, but not a sequence of pairs
            raise TypeError(type(value).__name__)
        pairs = tuple((float(a), float(b)) for a, b in value)
    except (TypeError, ValueError, OverflowError):
        raise _fail(owner, "dropouts", "a sequence of (t_start, t_end) pairs in s", value) from None
    prev_end = -math.inf
    for i, (a, b) in enumerate(pairs):
        if not (math.isfinite(a) and math.isfinite(b)):
            raise _fail(owner, f"dropouts[{i}]", "finite times in s", pairs[i])
        if a >= b:
            raise _fail(owner, f"dropouts[{i}]", "t_start < t_end in s", pairs[i])
        if a < prev_end:
            what = "sorted by t_start" if a < pairs[i - 1][0] else "not overlapping the previous"
            raise _fail(owner, f"dropouts[{i}]", f"a window {what} (ending at {prev_end:g} s)",
                        pairs[i])
        prev_end = b
    return pairs


def _validate(obj: Any, rules: dict[str, tuple[str, str]]) -> None:
    """Check and normalise the fields of a frozen settings object: ``field -> (rule, unit)``."""
    owner = type(obj).__name__
    for name, (rule, unit) in rules.items():
        value = getattr(obj, name)
        if rule == "vec3":
            value = _vec3(owner, name, value, unit)
        elif rule == "dropouts":
            value = _dropouts(owner, value)
        else:
            value = _scalar(owner, name, value, unit, rule)
        object.__setattr__(obj, name, value)


def _state(x: Any, owner: str) -> Array:
    try:
        xa = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise SensorError(f"{owner}: expected a state of {NX} numbers, got {x!r}") from exc
    if xa.ndim == 2 and 1 in xa.shape:
        xa = xa.reshape(-1)
    if xa.shape != (NX,):
        raise SensorError(f"{owner}: expected a state of shape ({NX},), got {xa.shape}")
    if not np.all(np.isfinite(xa)):
        raise SensorError(f"{owner}: expected a finite state, got {xa.tolist()}")
    return xa
