"""Lissaman-Brown apparent mass of a ram-air canopy and its transfer to another point.

The six terms (seed eqs. 4.59-4.64, ``../shared/REFERENCES.md`` section 2) are

.. math::
    A = k_A \\frac{\\pi}{4} t^2 b,\\quad B = k_B \\frac{\\pi}{4} (t^2 + 2a^2) c,\\quad
    C = k_C \\frac{\\pi}{4} c^2 b,\\quad I_A = k_{A*} \\frac{\\pi}{48} c^2 b^3,\\quad
    I_B = k_{B*} \\frac{4}{48\\pi} c^4 b,\\quad I_C = k_{C*} \\frac{\\pi}{48} t^2 b^3,

each multiplied by the air density (kg and kg m^2) unless the vehicle reproduces the seed.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from mpc_parafoil.frames import skew
from mpc_parafoil.model.mass_properties import enclosed_air_matrix
from mpc_parafoil.model.vehicle import Vehicle

__all__ = ["enclosed_air", "lissaman_brown", "transfer_to_point"]

Sym = Any


def lissaman_brown(vehicle: Vehicle, alpha: Sym | None = None) -> tuple[Sym, ...]:
    """Return ``(A, B, C, IA, IB, IC)`` in kg and kg m^2 (or m^3, m^5 without density).

    Parameters
    ----------
    vehicle : Vehicle
        Canopy geometry and apparent-mass factors.
    alpha : expression, optional
        Canopy angle of attack, rad. Only used when ``b_term == "seed_alpha"``, where the seed's
        code puts it in place of the arc height in B.
    """
    cp = vehicle.canopy
    am = vehicle.apparent_mass
    b, c, t = cp.span, cp.chord, cp.thickness
    rho = vehicle.environment.air_density if am.include_density else 1.0
    if am.b_term == "seed_alpha":
        if alpha is None:
            raise ValueError("apparent mass b_term 'seed_alpha' needs the angle of attack")
        a2: Sym = alpha**2
    else:
        a2 = cp.arc_height**2
    A = rho * am.k_a * np.pi / 4.0 * t**2 * b
    B = rho * am.k_b * np.pi / 4.0 * (t**2 + 2.0 * a2) * c
    C = rho * am.k_c * np.pi / 4.0 * c**2 * b
    IA = rho * am.k_ia * np.pi / 48.0 * c**2 * b**3
    IB = rho * am.k_ib * 4.0 / (48.0 * np.pi) * c**4 * b
    IC = rho * am.k_ic * np.pi / 48.0 * t**2 * b**3
    return A, B, C, IA, IB, IC


def enclosed_air(vehicle: Vehicle) -> np.ndarray:
    """6x6 mass of the air inside the canopy about the canopy point (zero when not modelled).

    Its volume is ``apparent_mass.enclosed_volume_factor * t c b``; it moves rigidly with the
    canopy (:func:`mpc_parafoil.model.mass_properties.enclosed_air_matrix`).
    """
    cp = vehicle.canopy
    volume = vehicle.apparent_mass.enclosed_volume_factor * cp.thickness * cp.chord * cp.span
    return enclosed_air_matrix(volume, vehicle.environment.air_density, cp.span, cp.chord,
                               cp.thickness, cp.arc_height)


def transfer_to_point(m_p: np.ndarray, r_p: np.ndarray) -> np.ndarray:
    """Move a 6x6 generalized mass matrix from point P to the reference point O.

    With ``r_p`` the position of P relative to O (body axes), the velocity of P is
    ``v_P = v_O + omega x r_p = [I, -skew(r_p)] [v_O; omega]``; the kinetic energy
    ``0.5 nu_P' M_P nu_P`` then gives ``M_O = T' M_P T`` with ``T = [[I, -skew(r_p)], [0, I]]``.
    """
    S = np.asarray(ca.DM(skew(ca.DM(r_p))))
    T = np.block([[np.eye(3), -S], [np.zeros((3, 3)), np.eye(3)]])
    return T.T @ np.asarray(m_p, dtype=float) @ T
