"""Vehicle definitions: frozen, validated parameter sets loaded from TOML files.

A vehicle file (``models/<name>.toml``) holds every physical parameter of one parafoil-payload
system in SI units, in the body axes of the system (x forward, y starboard, z down) with the
origin at the system mass centre. Each number carries a comment naming its source; the loader
does not read comments, it checks names, types, finiteness and physical sense.

Built-in vehicles are found by name (``load_vehicle("warg-2006")``); any other TOML file by path.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal, get_args, get_type_hints

import numpy as np

from mpc_parafoil.errors import VehicleError

__all__ = [
    "ActuatorSpec",
    "AeroCoefficients",
    "ApparentMassSpec",
    "Canopy",
    "Environment",
    "Joint",
    "MassProperties",
    "Payload",
    "Vehicle",
    "available_vehicles",
    "load_vehicle",
    "vehicle_from_dict",
    "vehicle_path",
]

DEFAULT_VEHICLE = "warg-2006"

AeroConvention = Literal["per_radian", "seed_per_degree"]
BTermModel = Literal["arc_height", "seed_alpha"]

Vector3 = tuple[float, float, float]
Matrix3 = tuple[Vector3, Vector3, Vector3]

RIGGING_LIMIT_DEG = 30.0


def _fail(where: str, expected: str, got: object) -> VehicleError:
    return VehicleError(f"{where}: expected {expected}, got {got!r}")


def _finite(where: str, value: float) -> None:
    if not math.isfinite(value):
        raise _fail(where, "a finite number", value)


def _all_finite(obj: Any, section: str) -> None:
    """Check every number of a section dataclass (also when built directly, not from a file)."""

    def walk(where: str, value: Any) -> None:
        if isinstance(value, tuple):
            for i, item in enumerate(value):
                walk(f"{where}[{i}]", item)
        elif isinstance(value, int | float) and not isinstance(value, bool):
            _finite(where, float(value))

    for f in dataclasses.fields(obj):
        walk(f"{section}.{f.name}", getattr(obj, f.name))


def _positive(where: str, value: float, unit: str) -> None:
    if not value > 0.0:
        raise _fail(where, f"a positive value in {unit}", value)


def _non_negative(where: str, value: float, unit: str) -> None:
    if not value >= 0.0:
        raise _fail(where, f"a non-negative value in {unit}", value)


@dataclass(frozen=True)
class Environment:
    """Gravity and air.

    Attributes
    ----------
    gravity : float
        Gravitational acceleration, m/s^2, acting along inertial down.
    air_density : float
        Air density, kg/m^3, taken constant over the drop.
    """

    gravity: float
    air_density: float

    def __post_init__(self) -> None:
        _all_finite(self, "environment")
        _positive("environment.gravity", self.gravity, "m/s^2")
        _positive("environment.air_density", self.air_density, "kg/m^3")


@dataclass(frozen=True)
class MassProperties:
    """Mass and inertia of the whole system.

    Attributes
    ----------
    mass : float
        Total mass, kg.
    inertia : Matrix3
        Inertia matrix about the system mass centre in body axes, kg m^2, written as the matrix
        entries (off-diagonal entries are the matrix elements, i.e. ``-Jxz`` in the
        ``Jxz = int x z dm`` convention).
    """

    mass: float
    inertia: Matrix3

    def __post_init__(self) -> None:
        _all_finite(self, "mass")
        _positive("mass.mass", self.mass, "kg")
        J = np.asarray(self.inertia, dtype=float)
        if not np.allclose(J, J.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(J).max()))):
            raise _fail("mass.inertia", "a symmetric 3x3 matrix", self.inertia)
        eig = np.linalg.eigvalsh(J)
        if eig.min() <= 0.0:
            raise _fail(
                "mass.inertia",
                "a positive definite matrix (all eigenvalues > 0 kg m^2)",
                f"eigenvalues {np.round(eig, 6).tolist()}",
            )

    @property
    def inertia_matrix(self) -> np.ndarray:
        """Inertia about the mass centre as a (3, 3) array, kg m^2."""
        return np.asarray(self.inertia, dtype=float)


@dataclass(frozen=True)
class Canopy:
    """Canopy geometry.

    Attributes
    ----------
    span, chord, thickness, arc_height : float
        Span b, mean chord c, thickness t and arc (anhedral) height a, m.
    area : float
        Reference (planform) area S, m^2.
    rigging_deg : float
        Rigging angle, deg: the chord is pitched nose down by this angle from the body x axis,
        so the canopy angle of attack is the body angle of attack minus the rigging angle.
    position : Vector3
        Aerodynamic centre of the canopy relative to the mass centre, body axes, m.
    """

    span: float
    chord: float
    area: float
    thickness: float
    arc_height: float
    rigging_deg: float
    position: Vector3

    def __post_init__(self) -> None:
        _all_finite(self, "canopy")
        for name, unit in (("span", "m"), ("chord", "m"), ("area", "m^2"), ("thickness", "m")):
            _positive(f"canopy.{name}", getattr(self, name), unit)
        _non_negative("canopy.arc_height", self.arc_height, "m")
        if abs(self.rigging_deg) > RIGGING_LIMIT_DEG:
            raise _fail(
                "canopy.rigging_deg",
                f"a rigging angle within +-{RIGGING_LIMIT_DEG:g} deg",
                self.rigging_deg,
            )
        if self.position[2] >= 0.0:
            raise _fail(
                "canopy.position",
                "the canopy above the mass centre (z < 0 m, body z down)",
                list(self.position),
            )

    @property
    def rigging(self) -> float:
        """Rigging angle, rad."""
        return math.radians(self.rigging_deg)


@dataclass(frozen=True)
class Payload:
    """Payload drag body.

    Attributes
    ----------
    position : Vector3
        Payload centre of pressure relative to the mass centre, body axes, m.
    drag_area : float
        Payload reference area, m^2 (0 for no payload drag).
    drag_coefficient : float
        Payload drag coefficient, based on ``drag_area``.
    """

    position: Vector3
    drag_area: float
    drag_coefficient: float

    def __post_init__(self) -> None:
        _all_finite(self, "payload")
        _non_negative("payload.drag_area", self.drag_area, "m^2")
        _non_negative("payload.drag_coefficient", self.drag_coefficient, "(dimensionless)")


@dataclass(frozen=True)
class ApparentMassSpec:
    """Lissaman-Brown apparent-mass model of the canopy.

    The six terms are ``A = k_a pi t^2 b / 4``, ``B = k_b pi (t^2 + 2 a^2) c / 4``,
    ``C = k_c pi c^2 b / 4``, ``IA = k_ia pi c^2 b^3 / 48``, ``IB = k_ib 4 c^4 b / (48 pi)``,
    ``IC = k_ic pi t^2 b^3 / 48``, each multiplied by the air density when ``include_density``.

    Attributes
    ----------
    include_density : bool
        Multiply the (volume) terms by air density. The seed forgets to (defect 3).
    b_term : {"arc_height", "seed_alpha"}
        What ``a`` is in the side-slip term B: the canopy arc height (m, Lissaman-Brown), or the
        seed's code, which puts the canopy angle of attack (rad) there.
    k_a, k_b, k_c, k_ia, k_ib, k_ic : float
        Dimensionless Lissaman-Brown factors.
    """

    include_density: bool
    b_term: BTermModel
    k_a: float
    k_b: float
    k_c: float
    k_ia: float
    k_ib: float
    k_ic: float

    def __post_init__(self) -> None:
        _all_finite(self, "apparent_mass")
        if self.b_term not in get_args(BTermModel):
            raise _fail("apparent_mass.b_term", f"one of {get_args(BTermModel)}", self.b_term)
        for name in ("k_a", "k_b", "k_c", "k_ia", "k_ib", "k_ic"):
            _non_negative(f"apparent_mass.{name}", getattr(self, name), "(dimensionless)")


@dataclass(frozen=True)
class AeroCoefficients:
    """Aerodynamic coefficient build-up of the canopy.

    .. math::
        C_L = C_{L0} + C_{L\\alpha}\\alpha + C_{L\\delta_s}\\delta_s, \\quad
        C_D = C_{D0} + C_{D\\alpha}\\alpha + C_{D\\alpha^2}\\alpha^2 + C_{D\\delta_s}\\delta_s
              + C_{D\\delta_s^2}\\delta_s^2, \\quad C_Y = C_{Y\\beta}\\beta,

        C_l = C_{l\\beta}\\beta + C_{lp}\\hat p + C_{l\\delta_a}\\delta_a, \\quad
        C_m = C_{m0} + C_{m\\alpha}\\alpha + C_{mq}\\hat q + C_{m\\delta_s}\\delta_s
              + C_{m\\delta_s^2}\\delta_s^2, \\quad
        C_n = C_{n\\beta}\\beta + C_{nr}\\hat r + C_{n\\delta_a}\\delta_a,

    with :math:`\\hat p = p b / 2V`, :math:`\\hat q = q c / 2V`, :math:`\\hat r = r b / 2V`.
    ``convention = "per_radian"`` reads angles and rates in radians; ``"seed_per_degree"`` reads
    the angle of attack, sideslip and body rates in degrees, as the seed's code does (its
    ``rad2deg`` on the yaw rate included). Brake inputs are dimensionless in both.
    """

    convention: AeroConvention
    CL0: float
    CL_alpha: float
    CL_ds: float
    CD0: float
    CD_alpha: float
    CD_alpha2: float
    CD_ds: float
    CD_ds2: float
    CY_beta: float
    Cl_beta: float
    Cl_p: float
    Cl_da: float
    Cm0: float
    Cm_alpha: float
    Cm_q: float
    Cm_ds: float
    Cm_ds2: float
    Cn_beta: float
    Cn_r: float
    Cn_da: float

    def __post_init__(self) -> None:
        _all_finite(self, "aero")
        if self.convention not in get_args(AeroConvention):
            raise _fail("aero.convention", f"one of {get_args(AeroConvention)}", self.convention)
        if self.CY_beta > 0.0:
            raise _fail("aero.CY_beta", "a side force opposing sideslip (CY_beta <= 0)",
                        self.CY_beta)


@dataclass(frozen=True)
class ActuatorSpec:
    """Brake actuators (the servos pulling the brake lines), in the input space.

    Attributes
    ----------
    time_constant : float
        First-order lag of the deflection behind its (rate-limited) command, s; 0 for none.
    rate_limit_ds : float
        Largest rate of the symmetric brake, 1/s (full deflection per second).
    rate_limit_da : float
        Largest rate of the asymmetric brake, 1/s.
    """

    time_constant: float
    rate_limit_ds: float
    rate_limit_da: float

    def __post_init__(self) -> None:
        _all_finite(self, "actuator")
        _non_negative("actuator.time_constant", self.time_constant, "s")
        _positive("actuator.rate_limit_ds", self.rate_limit_ds, "1/s")
        _positive("actuator.rate_limit_da", self.rate_limit_da, "1/s")


@dataclass(frozen=True)
class Joint:
    """The confluence point joining canopy and payload, for two-body formulations (``ninedof``).

    Positions are in the body axes of the rigid system (x forward, y starboard, z down) relative
    to the system mass centre, with canopy and payload aligned. The payload's mass, mass centre
    and inertia are what the ``[mass]`` totals leave after the canopy's share, so the two bodies
    together have exactly the mass, mass centre and inertia of ``[mass]``.

    Attributes
    ----------
    position : Vector3
        Confluence point C, where the risers meet the payload, m.
    canopy_mass : float
        Mass of the canopy body (fabric and suspension lines), kg. The surrounding air the
        canopy accelerates is the apparent mass of ``[apparent_mass]``, not part of this.
    canopy_mass_position : Vector3
        Mass centre of the canopy body, m.
    canopy_inertia : Matrix3
        Inertia of the canopy body about its own mass centre, body axes, kg m^2 (matrix
        entries, as ``mass.inertia``).
    stiffness : Vector3
        Rotational spring on the relative roll, pitch and yaw of the payload against the canopy,
        N m/rad (0 for a free axis).
    damping : Vector3
        Rotational damper on the relative roll, pitch and yaw rates, N m s/rad.
    """

    position: Vector3
    canopy_mass: float
    canopy_mass_position: Vector3
    canopy_inertia: Matrix3
    stiffness: Vector3
    damping: Vector3

    def __post_init__(self) -> None:
        _all_finite(self, "joint")
        J = np.asarray(self.canopy_inertia, dtype=float)
        scale = max(1.0, float(np.abs(J).max()))
        _non_negative("joint.canopy_mass", self.canopy_mass, "kg")
        if not np.allclose(J, J.T, rtol=0.0, atol=1e-12 * scale):
            raise _fail("joint.canopy_inertia", "a symmetric 3x3 matrix", self.canopy_inertia)
        eig = np.linalg.eigvalsh(J)
        if eig.min() < -1e-12 * scale:
            raise _fail("joint.canopy_inertia",
                        "a positive semi-definite matrix (all eigenvalues >= 0 kg m^2)",
                        f"eigenvalues {np.round(eig, 6).tolist()}")
        for name, unit in (("stiffness", "N m/rad"), ("damping", "N m s/rad")):
            for i, value in enumerate(getattr(self, name)):
                _non_negative(f"joint.{name}[{i}]", value, unit)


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
        and ``ninedof`` then derives one (``mpc_parafoil.dynamics.joint.default_joint``).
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
            raise _fail("name", "a non-empty vehicle name", self.name)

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
            raise _fail(where, "a number", value)
        try:
            out = float(value)
        except OverflowError:  # an integer beyond float range (TOML integers are unbounded here)
            raise _fail(where, "a finite number", "an integer too large for a float") from None
        _finite(where, out)
        return out
    if hint is bool:
        if not isinstance(value, bool):
            raise _fail(where, "true or false", value)
        return value
    if hint is str:
        if not isinstance(value, str):
            raise _fail(where, "a string", value)
        return value
    if hint == Vector3:
        if not isinstance(value, list) or len(value) != 3:
            raise _fail(where, "a list of 3 numbers", value)
        return tuple(_coerce(f"{where}[{i}]", float, v) for i, v in enumerate(value))
    if hint == Matrix3:
        if not isinstance(value, list) or len(value) != 3:
            raise _fail(where, "a 3x3 matrix (list of 3 rows of 3 numbers)", value)
        return tuple(_coerce(f"{where}[{i}]", Vector3, row) for i, row in enumerate(value))
    if getattr(hint, "__origin__", None) is Literal:
        if value not in get_args(hint):
            raise _fail(where, f"one of {list(get_args(hint))}", value)
        return value
    raise TypeError(f"unsupported field type {hint!r} at {where}")  # pragma: no cover


def _section(name: str, cls: type, table: Any) -> Any:
    if not isinstance(table, Mapping):
        raise _fail(f"[{name}]", "a table", table)
    hints = get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(table) - set(names))
    if unknown:
        raise _fail(f"{name}.{unknown[0]}", f"a known field of [{name}] ({', '.join(names)})",
                    "an unknown field")
    missing = [n for n in names if n not in table]
    if missing:
        raise _fail(f"{name}.{missing[0]}", "this field to be present", "nothing")
    values = {n: _coerce(f"{name}.{n}", hints[n], table[n]) for n in names}
    return cls(**values)


def vehicle_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Vehicle:
    """Build and validate a :class:`Vehicle` from a parsed TOML document.

    Raises
    ------
    VehicleError
        Naming the offending field, what was expected and what was found.
    """
    if not isinstance(data, Mapping):
        raise _fail("<document>", "a table of vehicle sections", type(data).__name__)
    top = {"name", "description", *_SECTIONS, *_OPTIONAL_SECTIONS}
    unknown = sorted(set(data) - top)
    if unknown:
        raise _fail(unknown[0], f"a known top-level key ({', '.join(sorted(top))})",
                    "an unknown field")
    for key in ("name", "description"):
        if key not in data:
            raise _fail(key, "this field to be present", "nothing")
        if not isinstance(data[key], str):
            raise _fail(key, "a string", data[key])
    parts: dict[str, Any] = {}
    for key, cls in _SECTIONS.items():
        if key not in data:
            raise _fail(f"[{key}]", "this section to be present", "nothing")
        parts[key] = _section(key, cls, data[key])
    for key, cls in _OPTIONAL_SECTIONS.items():
        if key in data:
            parts[key] = _section(key, cls, data[key])
    return Vehicle(name=data["name"], description=data["description"], source=source, **parts)


def _builtin_dir() -> Path:
    """Folder of the built-in vehicle files, installed or in a checkout."""
    installed = resources.files("mpc_parafoil").joinpath("_models")
    if installed.is_dir():
        return Path(str(installed))
    return Path(__file__).resolve().parent.parent / "models"


def available_vehicles() -> list[str]:
    """Names of the built-in vehicles."""
    return sorted(p.stem for p in _builtin_dir().glob("*.toml"))


def vehicle_path(name_or_path: str | Path) -> Path:
    """Resolve a built-in vehicle name or a path to a TOML file."""
    if not isinstance(name_or_path, str | os.PathLike):
        raise _fail("vehicle", "a built-in vehicle name or a path (a string)", name_or_path)
    text = str(name_or_path)
    candidate = Path(name_or_path)
    try:
        if text and candidate.suffix != ".toml" and "/" not in text and os.sep not in text:
            builtin = _builtin_dir() / f"{text}.toml"
            if builtin.is_file():
                return builtin  # a built-in name wins over a same-named folder in the cwd
        if text and (candidate.suffix == ".toml" or candidate.exists()):
            if not candidate.is_file():
                raise _fail("vehicle", "an existing vehicle file", str(candidate))
            return candidate
    except OSError as exc:  # e.g. a name too long for the file system
        raise _fail("vehicle", "a built-in vehicle name or a usable .toml path",
                    f"{text[:80]}{'...' if len(text) > 80 else ''} ({exc.strerror})") from None
    raise _fail(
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
        return vehicle_from_dict(data, source=str(path))
    except VehicleError as exc:
        raise VehicleError(f"{path.name}: {exc}") from None
