"""Mass properties of a parafoil-payload system built from its components.

A vehicle file may give its inertia directly (``[mass] inertia``) or build it from the parts
that carry mass (``[mass.components]``): the payload as a uniform box, the canopy fabric as a
uniform shell along a circular spanwise arc, the suspension lines as a uniform fan from the
confluence point up to the canopy. Positions are body axes (x forward, y starboard, z down)
relative to the system mass centre G, as everywhere in a vehicle file, so the parts' first
moment must vanish; the inertia is summed about the parts' actual mass centre with the
parallel-axis terms.

The air enclosed by a ram-air canopy is *not* one of these parts: its weight is carried by its
own buoyancy, so it must not enter ``mass.mass`` (the weight), but it moves with the canopy and
has inertia. It is part of the fluid that the canopy accelerates, with the Lissaman-Brown
apparent mass of the surrounding air (:func:`enclosed_air_matrix`, docs/model.md, "Inertia from
components").

Formulas (``m`` the part's mass, about its own mass centre):

* box ``l_x, l_y, l_z``: ``m/12 diag(l_y^2 + l_z^2, l_x^2 + l_z^2, l_x^2 + l_y^2)``;
* arc of span ``b`` (tip to tip), arc height ``a`` and chord ``c``: a circle of radius
  ``R = (b^2/4 + a^2) / (2a)`` through the tips, half angle ``T``; mass uniform in the arc angle,
  ``<y^2> = R^2 (1/2 - sin 2T / (4T))``, ``var z = R^2 (1/2 + sin 2T / (4T)) - (R sin T / T)^2``,
  giving ``diag(m (<y^2> + var z), m (c^2/12 + var z), m (c^2/12 + <y^2>))`` (a flat plate,
  ``b^2/12``, in the limit ``a -> 0``);
* line fan of length ``L`` (vertical extent) spreading from a point to a width ``s`` (span) and
  ``c`` (chord) at the top, mass uniform in height: ``<y^2> = s^2/36``, ``<x^2> = c^2/36``,
  ``var z = L^2/12``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from mpc_parafoil.errors import VehicleError

__all__ = [
    "CENTRE_TOLERANCE",
    "MIN_CANOPY_AREAL_MASS",
    "CanopyFabric",
    "LineFan",
    "MassComponents",
    "PayloadBox",
    "arc_inertia",
    "box_inertia",
    "canopy_inertia_floor",
    "enclosed_air_matrix",
    "fan_inertia",
    "parallel_axis",
]

Vector3 = tuple[float, float, float]

CENTRE_TOLERANCE = 1e-3
"""m: how far the components' mass centre may lie from the origin G of the vehicle's positions."""


MIN_CANOPY_AREAL_MASS = 0.08
"""kg per m^2 of canopy area: a floor for fabric and lines together (two skins of the lightest
30 g/m^2 cloth, ribs and lines), used by the plausibility check of the inertia."""


def _check(where: str, value: float, unit: str, *, positive: bool) -> None:
    ok = math.isfinite(value) and (value > 0.0 if positive else value >= 0.0)
    if not ok:
        kind = "a positive" if positive else "a non-negative"
        raise VehicleError(f"{where}: expected {kind} finite value in {unit}, got {value!r}")


def _check_vector(where: str, value: Vector3) -> None:
    if len(value) != 3 or not all(math.isfinite(float(v)) for v in value):
        raise VehicleError(f"{where}: expected 3 finite numbers, got {value!r}")


def box_inertia(mass: float, size: Vector3) -> np.ndarray:
    """Inertia of a uniform box about its centre, kg m^2 (``size`` = edge lengths x, y, z, m)."""
    lx, ly, lz = (float(v) for v in size)
    return mass / 12.0 * np.diag([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])


def _arc_moments(span: float, arc_height: float) -> tuple[float, float]:
    """``(<y^2>, var z)`` of a mass spread uniformly along a spanwise circular arc, m^2."""
    b, a = span, arc_height
    if a <= 1e-9 * b:
        return b**2 / 12.0, 0.0
    R = (b**2 / 4.0 + a**2) / (2.0 * a)
    half = math.asin(min(1.0, b / (2.0 * R)))
    T = half if a <= b / 2.0 else math.pi - half  # deeper than a half circle
    s2 = math.sin(2.0 * T) / (4.0 * T)
    y2 = R**2 * (0.5 - s2)
    z_mean = R * math.sin(T) / T
    var_z = R**2 * (0.5 + s2) - z_mean**2
    return y2, var_z


def arc_inertia(mass: float, span: float, chord: float, arc_height: float) -> np.ndarray:
    """Inertia of a uniform canopy shell on a spanwise arc about its own mass centre, kg m^2."""
    y2, var_z = _arc_moments(span, arc_height)
    x2 = chord**2 / 12.0
    return mass * np.diag([y2 + var_z, x2 + var_z, x2 + y2])


def fan_inertia(mass: float, length: float, spread: float, chord: float) -> np.ndarray:
    """Inertia of a fan of lines (apex below, width ``spread`` x ``chord`` on top), kg m^2."""
    y2, x2, z2 = spread**2 / 36.0, chord**2 / 36.0, length**2 / 12.0
    return mass * np.diag([y2 + z2, x2 + z2, x2 + y2])


def parallel_axis(mass: float, offset: np.ndarray) -> np.ndarray:
    """``m (|d|^2 I - d d')``: what moving a mass's inertia by ``d`` adds (matrix entries)."""
    d = np.asarray(offset, dtype=float)
    return mass * (float(d @ d) * np.eye(3) - np.outer(d, d))


@dataclass(frozen=True)
class PayloadBox:
    """The payload as a uniform box: mass kg, edge lengths ``size`` (x, y, z) m, centre m."""

    mass: float
    size: Vector3
    position: Vector3

    def __post_init__(self) -> None:
        _check("mass.components.payload.mass", self.mass, "kg", positive=True)
        _check_vector("mass.components.payload.size", self.size)
        for i, v in enumerate(self.size):
            _check(f"mass.components.payload.size[{i}]", float(v), "m", positive=False)
        _check_vector("mass.components.payload.position", self.position)

    def inertia(self) -> np.ndarray:
        """About its own centre, kg m^2."""
        return box_inertia(self.mass, self.size)


@dataclass(frozen=True)
class CanopyFabric:
    """Canopy fabric (skins, ribs, tapes) on a spanwise arc: mass kg, span, chord, arc height m.

    ``position`` is the mass centre of the fabric (the arc's centroid), m.
    """

    mass: float
    span: float
    chord: float
    arc_height: float
    position: Vector3

    def __post_init__(self) -> None:
        _check("mass.components.canopy.mass", self.mass, "kg", positive=False)
        for name in ("span", "chord"):
            _check(f"mass.components.canopy.{name}", getattr(self, name), "m", positive=True)
        _check("mass.components.canopy.arc_height", self.arc_height, "m", positive=False)
        _check_vector("mass.components.canopy.position", self.position)

    def inertia(self) -> np.ndarray:
        """About its own mass centre, kg m^2."""
        return arc_inertia(self.mass, self.span, self.chord, self.arc_height)


@dataclass(frozen=True)
class LineFan:
    """Suspension and brake lines as one fan: mass kg, vertical ``length`` m, top ``spread`` and
    ``chord`` m (the canopy's span and chord where the lines attach), mass centre m."""

    mass: float
    length: float
    spread: float
    chord: float
    position: Vector3

    def __post_init__(self) -> None:
        _check("mass.components.lines.mass", self.mass, "kg", positive=False)
        for name in ("length", "spread", "chord"):
            _check(f"mass.components.lines.{name}", getattr(self, name), "m", positive=False)
        _check_vector("mass.components.lines.position", self.position)

    def inertia(self) -> np.ndarray:
        """About its own mass centre, kg m^2."""
        return fan_inertia(self.mass, self.length, self.spread, self.chord)


@dataclass(frozen=True)
class MassComponents:
    """The parts that carry the system's mass (not the enclosed air, see the module docstring)."""

    payload: PayloadBox
    canopy: CanopyFabric
    lines: LineFan

    def scaled(self, factor: float) -> MassComponents:
        """The same parts with every mass times ``factor`` (same mass centre and shapes)."""
        return MassComponents(*(replace(p, mass=p.mass * factor) for p in self.parts()))

    def parts(self) -> tuple[PayloadBox | CanopyFabric | LineFan, ...]:
        """The three parts in a fixed order."""
        return (self.payload, self.canopy, self.lines)

    @property
    def mass(self) -> float:
        """Total mass, kg."""
        return float(sum(p.mass for p in self.parts()))

    @property
    def centre(self) -> np.ndarray:
        """Mass centre of the parts, body axes relative to G, m (zero for a consistent file)."""
        first = sum(p.mass * np.asarray(p.position, dtype=float) for p in self.parts())
        return np.asarray(first, dtype=float) / self.mass

    def inertia(self) -> np.ndarray:
        """Inertia about the parts' own mass centre (parallel-axis terms included), kg m^2."""
        c = self.centre
        J = np.zeros((3, 3))
        for p in self.parts():
            J += p.inertia() + parallel_axis(p.mass, np.asarray(p.position, dtype=float) - c)
        return 0.5 * (J + J.T)

    def canopy_body(self) -> tuple[float, np.ndarray, np.ndarray]:
        """Fabric and lines as one body: ``(mass kg, mass centre m, inertia about it kg m^2)``.

        This is the canopy body of the two-body split (``[joint]``); the payload is the rest.
        """
        parts = (self.canopy, self.lines)
        m = float(sum(p.mass for p in parts))
        if m <= 0.0:
            return 0.0, np.asarray(self.canopy.position, dtype=float), np.zeros((3, 3))
        r = sum(p.mass * np.asarray(p.position, dtype=float) for p in parts) / m
        J = sum(p.inertia() + parallel_axis(p.mass, np.asarray(p.position, dtype=float) - r)
                for p in parts)
        return m, np.asarray(r, dtype=float), np.asarray(J, dtype=float)

    def check_centre(self) -> None:
        """Refuse parts whose mass centre is not the origin G of the file's positions."""
        c = self.centre
        if float(np.linalg.norm(c)) <= CENTRE_TOLERANCE:
            return
        p = self.payload
        fix = np.asarray(p.position, dtype=float) - self.mass * c / p.mass
        raise VehicleError(
            "mass.components: expected the parts' mass centre at the origin (positions are "
            f"measured from the system mass centre) within {CENTRE_TOLERANCE * 1e3:g} mm, got "
            f"{np.round(c, 4).tolist()} m; the payload at {np.round(fix, 4).tolist()} m "
            "would put it there"
        )


def enclosed_air_matrix(
    volume: float, density: float, span: float, chord: float, thickness: float, arc_height: float
) -> np.ndarray:
    """6x6 rigid-body mass of the air inside the canopy about the canopy reference point.

    The air fills the canopy's cells along the same spanwise arc as the fabric, ``thickness``
    deep: ``diag(m I, J)`` with ``m = density * volume`` and ``J`` the arc inertia with the
    thickness added to the vertical spread (``t^2/12``). It is added to the apparent mass of the
    surrounding air, which the Lissaman-Brown terms describe and which does not contain it.
    """
    m = float(density) * float(volume)
    J = arc_inertia(m, span, chord, arc_height) + m * thickness**2 / 12.0 * np.diag([1.0, 1.0, 0.0])
    out = np.zeros((6, 6))
    out[:3, :3] = m * np.eye(3)
    out[3:, 3:] = J
    return out


def canopy_inertia_floor(total_mass: float, canopy_mass: float, canopy_position: Vector3,
                         span: float, chord: float, arc_height: float) -> np.ndarray:
    """Least diagonal inertia about G (kg m^2) that a canopy of ``canopy_mass`` at
    ``canopy_position`` implies: its own arc inertia plus the two-body parallel-axis term
    ``m_c |r_c|^2 m / (m - m_c)`` (the rest of the mass as a point balancing it about G).
    """
    m, m_c = float(total_mass), float(canopy_mass)
    if not 0.0 < m_c < m:
        return np.zeros(3)
    r = np.asarray(canopy_position, dtype=float)
    perp = np.array([r[1]**2 + r[2]**2, r[0]**2 + r[2]**2, r[0]**2 + r[1]**2])
    own = np.diag(arc_inertia(m_c, span, chord, arc_height))
    return own + m_c * perp * m / (m - m_c)
