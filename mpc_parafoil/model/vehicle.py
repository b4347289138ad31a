"""Vehicle definitions: frozen, validated parameter sets loaded from TOML files.

A vehicle file (``models/<name>.toml``) holds every physical parameter of one parafoil-payload
system in SI units, in the body axes of the system (x forward, y starboard, z down) with the
origin at the system mass centre. Each number carries a comment naming its source; the loader
does not read comments, it checks names, types, finiteness and physical sense.

Built-in vehicles are found by name (``load_vehicle("warg-2006")``); any other TOML file by path.
"""

from __future__ import annotations

import dataclasses
import os
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal, get_args, get_type_hints

import numpy as np

from mpc_parafoil.errors import VehicleError, VehicleWarning
from mpc_parafoil.model.mass_properties import (
    MIN_CANOPY_AREAL_MASS,
    CanopyFabric,
    LineFan,
    MassComponents,
    PayloadBox,
    canopy_inertia_floor,
)
from mpc_parafoil.model.vehicle_sections import (
    ActuatorSpec,
    AeroCoefficients,
    ApparentMassSpec,
    Canopy,
    Environment,
    Joint,
    MassProperties,
    Matrix3,
    Payload,
    Vector3,
    check_finite,
    field_error,
)

__all__ = [
    "ActuatorSpec",
    "AeroCoefficients",
    "ApparentMassSpec",
    "Canopy",
    "Environment",
    "Joint",
    "MassComponents",
    "MassProperties",
    "Payload",
    "Vehicle",
    "available_vehicles",
    "inertia_warnings",
    "load_vehicle",
    "vehicle_from_dict",
    "vehicle_path",
]

DEFAULT_VEHICLE = "warg-2006"


@dataclass(frozen=True)
class Vehicle:
    """A complete parafoil-payload vehicle definition (SI units, body axes at the mass centre).

    Attributes
    ----------
    name, description : str
        Identifier (the file stem for built-ins) and one line of text.
    environment, mass, canopy, payload, apparent_mass, aero, actuator : dataclass
        The sections of the vehicle file, each a validated frozen dataclass.
    joint : Joint or None
        The optional ``[joint]`` section (two-body formulations); ``None`` when the file has none,
        and ``ninedof`` then derives one (``mpc_parafoil.model.dynamics.joint.default_joint``).
    source : str
        Where it was loaded from (not part of equality).
    """

    name: str
    description: str
    environment: Environment
    mass: MassProperties
    canopy: Canopy
    payload: Payload
    apparent_mass: ApparentMassSpec
    aero: AeroCoefficients
    actuator: ActuatorSpec
    joint: Joint | None = None
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if not self.name:
            raise field_error("name", "a non-empty vehicle name", self.name)

    def replace(self, **changes: Any) -> Vehicle:
        """Return a copy with top-level fields replaced (validated again)."""
        return dataclasses.replace(self, **changes)


_SECTIONS: dict[str, type] = {
    "environment": Environment,
    "mass": MassProperties,
    "canopy": Canopy,
    "payload": Payload,
    "apparent_mass": ApparentMassSpec,
    "aero": AeroCoefficients,
    "actuator": ActuatorSpec,
}
_OPTIONAL_SECTIONS: dict[str, type] = {"joint": Joint}


def _coerce(where: str, hint: Any, value: Any) -> Any:
    """Check one TOML value against a dataclass field type and convert it."""
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise field_error(where, "a number", value)
        try:
            out = float(value)
        except OverflowError:  # an integer beyond float range (TOML integers are unbounded here)
            raise field_error(where, "a finite number",
                              "an integer too large for a float") from None
        check_finite(where, out)
        return out
    if hint is bool:
        if not isinstance(value, bool):
            raise field_error(where, "true or false", value)
        return value
    if hint is str:
        if not isinstance(value, str):
            raise field_error(where, "a string", value)
        return value
    if hint == Vector3:
        if not isinstance(value, list) or len(value) != 3:
            raise field_error(where, "a list of 3 numbers", value)
        return tuple(_coerce(f"{where}[{i}]", float, v) for i, v in enumerate(value))
    if hint == Matrix3:
        if not isinstance(value, list) or len(value) != 3:
            raise field_error(where, "a 3x3 matrix (list of 3 rows of 3 numbers)", value)
        return tuple(_coerce(f"{where}[{i}]", Vector3, row) for i, row in enumerate(value))
    if getattr(hint, "__origin__", None) is Literal:
        if value not in get_args(hint):
            raise field_error(where, f"one of {list(get_args(hint))}", value)
        return value
    raise TypeError(f"unsupported field type {hint!r} at {where}")  # pragma: no cover


def _section(name: str, cls: type, table: Any) -> Any:
    if not isinstance(table, Mapping):
        raise field_error(f"[{name}]", "a table", table)
    hints = get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(table) - set(names))
    if unknown:
        raise field_error(f"{name}.{unknown[0]}", f"a known field of [{name}] ({', '.join(names)})",
                    "an unknown field")
    optional = {f.name for f in dataclasses.fields(cls)
                if f.default is not dataclasses.MISSING
                or f.default_factory is not dataclasses.MISSING}
    missing = [n for n in names if n not in table and n not in optional]
    if missing:
        raise field_error(f"{name}.{missing[0]}", "this field to be present", "nothing")
    values = {n: _coerce(f"{name}.{n}", hints[n], table[n]) for n in names if n in table}
    return cls(**values)


_COMPONENTS: dict[str, type] = {"payload": PayloadBox, "canopy": CanopyFabric, "lines": LineFan}


def _mass_section(table: Any) -> MassProperties:
    """``[mass]``: the inertia given directly, or built from ``[mass.components]``."""
    if not isinstance(table, Mapping):
        raise field_error("[mass]", "a table", table)
    if "components" not in table:
        return _section("mass", MassProperties, table)
    parts = table["components"]
    if not isinstance(parts, Mapping):
        raise field_error("[mass.components]", "a table of parts (payload, canopy, lines)", parts)
    unknown = sorted(set(table) - {"mass", "components"})
    if unknown:
        raise field_error(f"mass.{unknown[0]}",
                    "only mass and [mass.components] (the inertia is built from the parts)",
                    "a field given as well")
    names = sorted(set(parts) - set(_COMPONENTS))
    if names:
        raise field_error(f"mass.components.{names[0]}",
                    f"a known part ({', '.join(_COMPONENTS)})", "an unknown part")
    built = {}
    for key, cls in _COMPONENTS.items():
        if key not in parts:
            raise field_error(f"[mass.components.{key}]", "this part to be present", "nothing")
        built[key] = _section(f"mass.components.{key}", cls, parts[key])
    mass = MassProperties.from_components(MassComponents(**built))
    if "mass" in table:
        given = _coerce("mass.mass", float, table["mass"])
        if abs(given - mass.mass) > 1e-6 * max(1.0, mass.mass):
            raise field_error("mass.mass", f"the sum of [mass.components], {mass.mass:.6g} kg",
                              given)
    return mass


def vehicle_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Vehicle:
    """Build and validate a :class:`Vehicle` from a parsed TOML document.

    Raises
    ------
    VehicleError
        Naming the offending field, what was expected and what was found.
    """
    if not isinstance(data, Mapping):
        raise field_error("<document>", "a table of vehicle sections", type(data).__name__)
    top = {"name", "description", *_SECTIONS, *_OPTIONAL_SECTIONS}
    unknown = sorted(set(data) - top)
    if unknown:
        raise field_error(unknown[0], f"a known top-level key ({', '.join(sorted(top))})",
                    "an unknown field")
    for key in ("name", "description"):
        if key not in data:
            raise field_error(key, "this field to be present", "nothing")
        if not isinstance(data[key], str):
            raise field_error(key, "a string", data[key])
    parts: dict[str, Any] = {}
    for key, cls in _SECTIONS.items():
        if key not in data:
            raise field_error(f"[{key}]", "this section to be present", "nothing")
        parts[key] = _mass_section(data[key]) if key == "mass" else _section(key, cls, data[key])
    for key, cls in _OPTIONAL_SECTIONS.items():
        if key in data:
            parts[key] = _section(key, cls, data[key])
    return Vehicle(name=data["name"], description=data["description"], source=source, **parts)


def inertia_warnings(vehicle: Vehicle) -> list[str]:
    """What is implausible in the vehicle's inertia about its mass centre (empty when nothing).

    The canopy's mass is taken as each of: a floor of
    :data:`~mpc_parafoil.model.mass_properties.MIN_CANOPY_AREAL_MASS` times the canopy area at the
    canopy, the fabric of ``[mass.components]`` at its position, the canopy body of ``[joint]``
    at its mass centre; a principal inertia below what the largest of them implies alone
    (:func:`~mpc_parafoil.model.mass_properties.canopy_inertia_floor`) is reported.
    """
    cp, mp = vehicle.canopy, vehicle.mass
    masses = [(MIN_CANOPY_AREAL_MASS * cp.area, cp.position)]
    if mp.components is not None:
        masses.append((mp.components.canopy.mass, mp.components.canopy.position))
    if vehicle.joint is not None:
        masses.append((vehicle.joint.canopy_mass, vehicle.joint.canopy_mass_position))
    floors = [canopy_inertia_floor(mp.mass, m, r, cp.span, cp.chord, cp.arc_height)
              for m, r in masses]
    worst = max(range(len(masses)), key=lambda i: float(floors[i].sum()))
    (m_c, r_c), floor = masses[worst], floors[worst]
    J = np.diag(mp.inertia_matrix)
    low = [f"J{axis} {J[i]:.4g} < {floor[i]:.4g}" for i, axis in enumerate(("xx", "yy", "zz"))
           if J[i] < floor[i]]
    if not low:
        return []
    return [f"vehicle {vehicle.name}: inertia about the mass centre below what a canopy of "
            f"{m_c:.3g} kg at {np.round(np.asarray(r_c), 4).tolist()} m alone implies "
            f"({', '.join(low)} kg m^2); expect modes that are too fast (docs/model.md, "
            "\"Inertia from components\")"]


def _builtin_dir() -> Path:
    """Folder of the built-in vehicle files, installed or in a checkout."""
    installed = resources.files("mpc_parafoil").joinpath("_models")
    if installed.is_dir():
        return Path(str(installed))
    return Path(__file__).resolve().parents[2] / "models"


def available_vehicles() -> list[str]:
    """Names of the built-in vehicles."""
    return sorted(p.stem for p in _builtin_dir().glob("*.toml"))


def vehicle_path(name_or_path: str | Path) -> Path:
    """Resolve a built-in vehicle name or a path to a TOML file."""
    if not isinstance(name_or_path, str | os.PathLike):
        raise field_error("vehicle", "a built-in vehicle name or a path (a string)", name_or_path)
    text = str(name_or_path)
    candidate = Path(name_or_path)
    try:
        if text and candidate.suffix != ".toml" and "/" not in text and os.sep not in text:
            builtin = _builtin_dir() / f"{text}.toml"
            if builtin.is_file():
                return builtin  # a built-in name wins over a same-named folder in the cwd
        if text and (candidate.suffix == ".toml" or candidate.exists()):
            if not candidate.is_file():
                raise field_error("vehicle", "an existing vehicle file", str(candidate))
            return candidate
    except OSError as exc:  # e.g. a name too long for the file system
        raise field_error("vehicle", "a built-in vehicle name or a usable .toml path",
                    f"{text[:80]}{'...' if len(text) > 80 else ''} ({exc.strerror})") from None
    raise field_error(
        "vehicle", f"a built-in vehicle name ({', '.join(available_vehicles())}) or a .toml path",
        str(name_or_path),
    )


def load_vehicle(name_or_path: str | Path = DEFAULT_VEHICLE) -> Vehicle:
    """Load and validate a vehicle by built-in name or TOML path.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in name (see :func:`available_vehicles`) or a path to a ``.toml`` file.

    Returns
    -------
    Vehicle
        The frozen, validated vehicle.

    Raises
    ------
    VehicleError
        If the file does not exist, is not valid TOML, or any field is missing, unknown, of the
        wrong type, not finite or physically impossible.

    Warns
    -----
    VehicleWarning
        When the inertia is below what the canopy's mass implies (:func:`inertia_warnings`).
    """
    path = vehicle_path(name_or_path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise VehicleError(f"{path}: expected a readable UTF-8 text file, got {exc}") from exc
    try:
        data = tomllib.loads(text)
    except ValueError as exc:  # TOMLDecodeError, or int()'s digit limit on a huge integer literal
        raise VehicleError(f"{path}: expected valid TOML, got a parse error: {exc}") from exc
    try:
        vehicle = vehicle_from_dict(data, source=str(path))
    except VehicleError as exc:
        raise VehicleError(f"{path.name}: {exc}") from None
    for message in inertia_warnings(vehicle):
        warnings.warn(message, VehicleWarning, stacklevel=2)
    return vehicle
