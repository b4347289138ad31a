"""The vehicle parameters that identification may estimate, with their bounds from the schema.

Estimable: every numeric field of the vehicle's ``[aero]`` section (named bare, ``CD0``, or as
``aero.CD0``), the total mass ``mass.mass`` and the brake lag ``actuator.time_constant``. The
bounds are those the vehicle schema (:mod:`mpc_parafoil.model.vehicle`) enforces: ``CY_beta <= 0``,
``mass > 0`` and ``time_constant >= 0``; every other coefficient is unbounded.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import IdentificationError
from mpc_parafoil.model.vehicle import AeroCoefficients, Vehicle

__all__ = ["Parameter", "apply_parameters", "parameter_names", "resolve_parameters"]

_ANGLE_FIELDS = ("_alpha", "_beta", "_p", "_q", "_r")
_SCHEMA_BOUNDS: dict[str, tuple[float, float]] = {
    "aero.CY_beta": (-math.inf, 0.0),
    "mass.mass": (0.0, math.inf),
    "actuator.time_constant": (0.0, math.inf),
}


@dataclass(frozen=True)
class Parameter:
    """One estimable vehicle parameter.

    Attributes
    ----------
    name : str
        Canonical name: the bare field for ``[aero]`` (``CD0``), ``section.field`` otherwise.
    section, field : str
        Where it lives in the vehicle file.
    lower, upper : float
        Bounds from the vehicle schema (infinite where the schema has none).
    unit : str
        Unit of the value (``1``, ``1/rad``, ``1/rad^2``, ``kg``, ``s``; ``deg`` in place of
        ``rad`` for the seed's per-degree convention).
    """

    name: str
    section: str
    field: str
    lower: float
    upper: float
    unit: str

    def value(self, vehicle: Vehicle) -> float:
        """The parameter's value in ``vehicle``."""
        return float(getattr(getattr(vehicle, self.section), self.field))

    def inside(self, value: float) -> bool:
        """True if ``value`` satisfies the schema's bounds."""
        if self.lower == 0.0 and self.section == "mass":
            return value > 0.0
        return self.lower <= value <= self.upper


def _aero_unit(field: str, convention: str) -> str:
    angle = "deg" if convention == "seed_per_degree" else "rad"
    if field.endswith("2") and ("alpha" in field):
        return f"1/{angle}^2"
    if any(field.endswith(s) for s in _ANGLE_FIELDS):
        return f"1/{angle}"
    return "1"


def parameter_names() -> list[str]:
    """The canonical names of every estimable parameter, in vehicle-file order."""
    aero = [f.name for f in dataclasses.fields(AeroCoefficients) if f.name != "convention"]
    return [*aero, "mass.mass", "actuator.time_constant"]


def _canonical(name: str) -> str:
    text = name.strip()
    if text.startswith("aero."):
        text = text[5:]
    return {"mass": "mass.mass", "time_constant": "actuator.time_constant"}.get(text, text)


def resolve_parameters(names: Sequence[str], vehicle: Vehicle) -> tuple[Parameter, ...]:
    """The :class:`Parameter` of each name, in the order given.

    Parameters
    ----------
    names : sequence of str
        Parameter names (``CD0``, ``aero.CD0``, ``mass.mass``, ``actuator.time_constant``).
    vehicle : Vehicle
        Gives the coefficient convention (for units).

    Raises
    ------
    IdentificationError
        For an empty list, an unknown name (the message lists the valid ones) or a repeat.
    """
    valid = parameter_names()
    if isinstance(names, str) or len(names) == 0:
        raise IdentificationError(f"parameters: expected a non-empty list of names from "
                                  f"{', '.join(valid)}; got {names!r}")
    out: list[Parameter] = []
    for raw in names:
        name = _canonical(str(raw))
        if name not in valid:
            raise IdentificationError(f"parameter {raw!r}: expected one of {', '.join(valid)}")
        if any(p.name == name for p in out):
            raise IdentificationError(f"parameter {raw!r}: expected each name once, got it twice")
        if "." in name:
            section, field = name.split(".")
            unit = "kg" if section == "mass" else "s"
        else:
            section, field = "aero", name
            unit = _aero_unit(field, vehicle.aero.convention)
        lower, upper = _SCHEMA_BOUNDS.get(f"{section}.{field}", (-math.inf, math.inf))
        out.append(Parameter(name, section, field, lower, upper, unit))
    return tuple(out)


def apply_parameters(vehicle: Vehicle, params: Sequence[Parameter],
                     values: Sequence[float] | npt.ArrayLike | Mapping[str, float]) -> Vehicle:
    """A copy of ``vehicle`` with the parameters set to ``values`` (validated by the schema).

    Parameters
    ----------
    vehicle : Vehicle
        The base vehicle.
    params : sequence of Parameter
        Which fields.
    values : sequence of float or mapping name -> float
        Their new values, in the order of ``params`` (or by name).

    Raises
    ------
    IdentificationError
        If a value is not finite or outside the schema's bounds.
    """
    if isinstance(values, Mapping):
        vals = [float(values[p.name]) for p in params]
    else:
        vals = [float(v) for v in np.asarray(values, dtype=float).ravel()]
    if len(vals) != len(params):
        raise IdentificationError(f"values: expected {len(params)}, got {len(vals)}")
    changes: dict[str, dict[str, float]] = {}
    for p, v in zip(params, vals, strict=True):
        if not math.isfinite(v) or not p.inside(v):
            raise IdentificationError(f"{p.name}: expected a finite value within "
                                      f"[{p.lower}, {p.upper}] {p.unit}, got {v!r}")
        changes.setdefault(p.section, {})[p.field] = v
    sections = {sec: dataclasses.replace(getattr(vehicle, sec), **fields)
                for sec, fields in changes.items()}
    return vehicle.replace(**sections)
