"""The base of every wind field: :class:`WindField`, their sum :class:`CompositeWind`, and the
unit constants ``FT`` and ``KNOT``.

Below both :mod:`mpc_parafoil.world.wind` (the deterministic fields) and
:mod:`mpc_parafoil.world.turbulence` (Dryden), which subclass it; :mod:`mpc_parafoil.world.wind`
hands these names on.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import WindError
from mpc_parafoil.world._wind_common import _set

__all__ = ["FT", "KNOT", "CompositeWind", "WindField"]

Array = npt.NDArray[np.float64]

FT = 0.3048
"""One foot, m."""
KNOT = 1852.0 / 3600.0
"""One knot, m/s."""


# ------------------------------------------------------------------------------------- base
class WindField(ABC):
    """A wind field: ``at(t, position)`` is the air velocity, north-east-up, m/s.

    Subclasses are frozen dataclasses. ``a + b`` of two fields (or of a field and any object
    with an ``at`` method) is a :class:`CompositeWind`; ``sum(fields)`` works too.
    """

    @abstractmethod
    def at(self, t: float, position: npt.ArrayLike) -> Array:
        """Air velocity at time ``t`` (s) and position ``(pN, pE, pU)`` (m).

        Parameters
        ----------
        t : float
            Time since release, s.
        position : (3,) array
            North, east, up position, m (up = altitude above the ground).

        Returns
        -------
        (3,) array
            North, east, up velocity of the air, m/s.
        """

    def __add__(self, other: object) -> CompositeWind:
        if not callable(getattr(other, "at", None)):
            return NotImplemented
        return CompositeWind((self, other))  # type: ignore[arg-type]

    def __radd__(self, other: object) -> WindField:
        if isinstance(other, int) and not isinstance(other, bool) and other == 0:
            return self  # sum(fields) starts from 0
        if not callable(getattr(other, "at", None)):
            return NotImplemented
        return CompositeWind((other, self))  # type: ignore[arg-type]


@dataclass(frozen=True)
class CompositeWind(WindField):
    """The sum of several wind fields.

    Attributes
    ----------
    parts : tuple of WindField
        The summed fields (any objects with ``at(t, position)``); nested composites are
        flattened.
    """

    parts: tuple[WindField, ...]

    def __post_init__(self) -> None:
        parts = tuple(self.parts) if isinstance(self.parts, list | tuple) else None
        if not parts:
            raise WindError(f"CompositeWind.parts: expected a non-empty tuple of wind fields, "
                            f"got {self.parts!r}")
        flat: list[WindField] = []
        for i, part in enumerate(parts):
            if isinstance(part, CompositeWind):
                flat.extend(part.parts)
            elif callable(getattr(part, "at", None)):
                flat.append(part)
            else:
                raise WindError(f"CompositeWind.parts[{i}]: expected a wind field with "
                                f"at(t, position), got {type(part).__name__}")
        _set(self, "parts", tuple(flat))

    def at(self, t: float, position: npt.ArrayLike) -> Array:
        total = np.zeros(3)
        for part in self.parts:
            total += np.asarray(part.at(t, position), dtype=float)
        return total


# ------------------------------------------------------------------------- mean wind, shear
