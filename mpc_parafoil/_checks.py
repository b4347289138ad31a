"""Private: type checks of user input shared by the settings and guidance constructors.

Each helper answers a yes/no question (or returns ``None``) and never raises, so that the caller
raises its own exception (``SolverError``, ``GuidanceError``, ...) with an "expected ..., got ..."
message naming the field. They exist because the obvious one-liners leak raw errors on wrong
input: ``value > 0.0`` raises ``TypeError`` on a string, ``math.isfinite`` raises
``OverflowError`` on an integer beyond the float range (TOML integers are unbounded), and
``np.asarray(value, dtype=float)`` raises ``ValueError`` on a ragged list.
"""

from __future__ import annotations

import math
import numbers
import reprlib
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["float_array", "is_finite", "is_integer", "is_real", "short_repr"]

_REPR = reprlib.Repr()
_REPR.maxstring = 60
_REPR.maxother = 60
_REPR.maxlist = 8
_REPR.maxtuple = 8
_REPR.maxdict = 6


def is_real(value: Any) -> bool:
    """True for a real number (``int``, ``float``, a numpy scalar), not for a ``bool``."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def is_finite(value: Any) -> bool:
    """True for a real number (not a ``bool``) that is a finite ``float``.

    An integer too large for a float is not finite here: it cannot be computed with.
    """
    if not is_real(value):
        return False
    try:
        return math.isfinite(float(value))
    except (OverflowError, ValueError, TypeError):
        return False


def is_integer(value: Any) -> bool:
    """True for an integer (``int`` or a numpy integer), not for a ``bool`` or ``3.0``."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def float_array(value: Any) -> npt.NDArray[np.float64] | None:
    """``value`` as a float array if it is an array of real numbers, else ``None``.

    Strings, ``None``, booleans, complex numbers, mappings, ragged nesting and integers beyond the
    float range give ``None``; the shape and finiteness are the caller's to check.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        return None
    if raw.dtype.kind not in "iuf":
        return None
    try:
        return np.asarray(raw, dtype=float)
    except (TypeError, ValueError, OverflowError):  # pragma: no cover - numeric kinds convert
        return None


def short_repr(value: Any) -> str:
    """``repr(value)`` cut to a readable length for an error message."""
    return _REPR.repr(value)
