"""The sections of a vehicle file as frozen, validated dataclasses (SI units, body axes at G).

Each class is one table of ``models/<name>.toml`` (``[environment]``, ``[mass]``, ``[canopy]``,
``[payload]``, ``[apparent_mass]``, ``[aero]``, ``[actuator]``, ``[joint]``); each checks its own
numbers on construction, whether built from a file (:mod:`mpc_parafoil.model.vehicle`) or directly.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from mpc_parafoil.errors import VehicleError
from mpc_parafoil.model.mass_properties import MassComponents

__all__ = [
    "RIGGING_LIMIT_DEG",
    "ActuatorSpec",
    "AeroCoefficients",
    "AeroConvention",
    "ApparentMassSpec",
    "BTermModel",
    "Canopy",
    "Environment",
    "Joint",
    "MassProperties",
    "Matrix3",
    "Payload",
    "Vector3",
    "check_finite",
    "field_error",
]

AeroConvention = Literal["per_radian", "seed_per_degree"]
BTermModel = Literal["arc_height", "seed_alpha"]

Vector3 = tuple[float, float, float]
Matrix3 = tuple[Vector3, Vector3, Vector3]

RIGGING_LIMIT_DEG = 30.0


def field_error(where: str, expected: str, got: object) -> VehicleError:
    """The loader's error for one field: ``where: expected ..., got ...``."""
    return VehicleError(f"{where}: expected {expected}, got {got!r}")


def check_finite(where: str, value: float) -> None:
    """Refuse a non-finite number, naming the field."""
    if not math.isfinite(value):
        raise field_error(where, "a finite number", value)


def _all_finite(obj: Any, section: str) -> None:
    """Check every number of a section dataclass (also when built directly, not from a file)."""

    def walk(where: str, value: Any) -> None:
        if isinstance(value, tuple):
            for i, item in enumerate(value):
                walk(f"{where}[{i}]", item)
        elif isinstance(value, int | float) and not isinstance(value, bool):
            check_finite(where, float(value))

    for f in dataclasses.fields(obj):
        walk(f"{section}.{f.name}", getattr(obj, f.name))


def _positive(where: str, value: float, unit: str) -> None:
    if not value > 0.0:
        raise field_error(where, f"a positive value in {unit}", value)


def _non_negative(where: str, value: float, unit: str) -> None:
    if not value >= 0.0:
        raise field_error(where, f"a non-negative value in {unit}", value)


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
    components : MassComponents or None
        The parts the mass and inertia were built from (``[mass.components]``), or ``None``
        when the file gives the inertia directly. When present, ``mass`` and ``inertia`` must be
        theirs (docs/model.md, "Inertia from components"); the air enclosed by the canopy is not a
        part (``apparent_mass.enclosed_volume_factor``).
    """

    mass: float
    inertia: Matrix3
    components: MassComponents | None = None

    def __post_init__(self) -> None:
        _all_finite(self, "mass")
        _positive("mass.mass", self.mass, "kg")
        J = np.asarray(self.inertia, dtype=float)
        if not np.allclose(J, J.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(J).max()))):
            raise field_error("mass.inertia", "a symmetric 3x3 matrix", self.inertia)
        eig = np.linalg.eigvalsh(J)
        if eig.min() <= 0.0:
            raise field_error(
                "mass.inertia",
                "a positive definite matrix (all eigenvalues > 0 kg m^2)",
                f"eigenvalues {np.round(eig, 6).tolist()}",
            )
        if self.components is not None:
            self.components.check_centre()
            m_c, J_c = self.components.mass, self.components.inertia()
            if abs(m_c - self.mass) > 1e-9 * max(1.0, m_c):
                raise field_error("mass.mass", f"the components' total {m_c:.9g} kg",
                                  self.mass)
            if not np.allclose(J, J_c, rtol=0.0, atol=1e-9 * max(1.0, float(np.abs(J_c).max()))):
                raise field_error("mass.inertia",
                                  f"the components' inertia {np.round(J_c, 6).tolist()}",
                            self.inertia)

    @classmethod
    def from_components(cls, components: MassComponents) -> MassProperties:
        """Mass and inertia about the mass centre built from the parts (centre checked)."""
        components.check_centre()
        J = components.inertia()
        inertia = tuple(tuple(float(v) for v in row) for row in J)
        return cls(mass=components.mass, inertia=inertia, components=components)  # type: ignore[arg-type]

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
            raise field_error(
                "canopy.rigging_deg",
                f"a rigging angle within +-{RIGGING_LIMIT_DEG:g} deg",
                self.rigging_deg,
            )
        if self.position[2] >= 0.0:
            raise field_error(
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
    enclosed_volume_factor : float
        Volume of the air inside the canopy as a fraction of ``t c b`` (about 0.68 for a ram-air
        section; 0, the default, leaves the enclosed air out). That air moves with the canopy and
        is added to the fluid's 6x6 mass at the canopy; its weight is carried by its buoyancy, so it
        is not part of ``mass.mass`` (docs/model.md, "Inertia from components").
    """

    include_density: bool
    b_term: BTermModel
    k_a: float
    k_b: float
    k_c: float
    k_ia: float
    k_ib: float
    k_ic: float
    enclosed_volume_factor: float = 0.0

    def __post_init__(self) -> None:
        _all_finite(self, "apparent_mass")
        if self.b_term not in get_args(BTermModel):
            raise field_error("apparent_mass.b_term", f"one of {get_args(BTermModel)}", self.b_term)
        for name in ("k_a", "k_b", "k_c", "k_ia", "k_ib", "k_ic"):
            _non_negative(f"apparent_mass.{name}", getattr(self, name), "(dimensionless)")
        if not 0.0 <= self.enclosed_volume_factor <= 1.0:
            raise field_error("apparent_mass.enclosed_volume_factor",
                        "a fraction of t c b in [0, 1]", self.enclosed_volume_factor)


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
            raise field_error("aero.convention", f"one of {get_args(AeroConvention)}",
                              self.convention)
        if self.CY_beta > 0.0:
            raise field_error("aero.CY_beta", "a side force opposing sideslip (CY_beta <= 0)",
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
            raise field_error("joint.canopy_inertia", "a symmetric 3x3 matrix", self.canopy_inertia)
        eig = np.linalg.eigvalsh(J)
        if eig.min() < -1e-12 * scale:
            raise field_error("joint.canopy_inertia",
                        "a positive semi-definite matrix (all eigenvalues >= 0 kg m^2)",
                        f"eigenvalues {np.round(eig, 6).tolist()}")
        for name, unit in (("stiffness", "N m/rad"), ("damping", "N m s/rad")):
            for i, value in enumerate(getattr(self, name)):
                _non_negative(f"joint.{name}[{i}]", value, unit)
