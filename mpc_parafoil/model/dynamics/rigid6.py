"""The corrected 6-DOF rigid-body formulation, about the system mass centre.

Equations (body axes, mass centre G, ``nu = [v; omega]``, ``v_r = v - C_bi w`` the air-relative
velocity of G, ``w_b = C_bi w`` the wind in body axes):

.. math::
    (M_{RB} + M_A) \\dot\\nu = \\begin{bmatrix}
        F_{aero} + F_{pay} + m g_b - m\\,\\omega\\times v - \\omega\\times p_A
            - K_{11}(\\omega\\times w_b)\\\\
        M_{aero} - \\omega\\times J\\omega - \\omega\\times l_A - v_r\\times p_A
            - K_{21}(\\omega\\times w_b)
    \\end{bmatrix}

with ``M_RB = diag(m I, J)``, ``M_A`` the Lissaman-Brown 6x6 apparent mass placed at the canopy and
transferred to G, and ``[p_A; l_A] = M_A [v_r; omega]`` the fluid momentum. The steady Munk part
``-v_r x K11 v_r`` of ``-v_r x p_A`` is left out unless ``munk_moment``. The aerodynamic force
acts at the canopy with the canopy's own air velocity ``v_r + omega x r_c``; its moment about G is
``r_c x F_aero``. In a uniform steady wind the air-relative motion is exactly that of still air.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from mpc_parafoil.frames import (
    dcm_body_from_ned,
    euler_rate_matrix,
    gravity_body,
    ned_from_neu,
    neu_from_ned,
)
from mpc_parafoil.model.aero import coefficients, wind_axes
from mpc_parafoil.model.apparent_mass import enclosed_air, lissaman_brown, transfer_to_point
from mpc_parafoil.model.base import ModelOptions, make_functions, symbols
from mpc_parafoil.model.vehicle import Vehicle

__all__ = ["apparent_mass_matrix", "build_rigid6", "fluid_mass_matrix", "mass_matrix"]


def apparent_mass_matrix(vehicle: Vehicle) -> np.ndarray:
    """The 6x6 apparent-mass matrix about the mass centre, kg / kg m / kg m^2."""
    if vehicle.apparent_mass.b_term == "seed_alpha":
        # the seed's B depends on the state; rigid6 uses the geometric (arc height) term
        from dataclasses import replace

        vehicle = vehicle.replace(
            apparent_mass=replace(vehicle.apparent_mass, b_term="arc_height")
        )
    terms = lissaman_brown(vehicle)
    return transfer_to_point(np.diag([float(t) for t in terms]), np.array(vehicle.canopy.position))


def fluid_mass_matrix(vehicle: Vehicle) -> np.ndarray:
    """6x6 mass of the air that moves with the canopy, about the mass centre.

    The Lissaman-Brown apparent mass of the surrounding air plus the air enclosed in the canopy
    (``apparent_mass.enclosed_volume_factor``; zero by default). Both respond to the
    air-relative acceleration and carry no weight; this is ``M_A`` of the equations above.
    """
    at_canopy = enclosed_air(vehicle)
    if not at_canopy.any():
        return apparent_mass_matrix(vehicle)
    return apparent_mass_matrix(vehicle) + transfer_to_point(
        at_canopy, np.array(vehicle.canopy.position))


def mass_matrix(vehicle: Vehicle) -> np.ndarray:
    """Generalized 6x6 mass matrix ``M_RB + M_A`` about the mass centre."""
    m = vehicle.mass.mass
    m_rb = np.block(
        [[m * np.eye(3), np.zeros((3, 3))], [np.zeros((3, 3)), vehicle.mass.inertia_matrix]]
    )
    return m_rb + fluid_mass_matrix(vehicle)


def build_rigid6(vehicle: Vehicle, options: ModelOptions) -> tuple[ca.Function, ca.Function]:
    """Return ``(dynamics, air_data)`` Functions of the corrected rigid-body formulation."""
    x, u, wind = symbols()
    phi, theta, psi = x[3], x[4], x[5]
    v = x[6:9]
    om = x[9:12]
    ds, da = u[0], u[1]

    env, cp, mp, pay = vehicle.environment, vehicle.canopy, vehicle.mass, vehicle.payload
    m, g, rho = mp.mass, env.gravity, env.air_density
    r_c = ca.DM(cp.position)
    r_p = ca.DM(pay.position)
    J = ca.DM(mp.inertia_matrix)

    M_a = fluid_mass_matrix(vehicle)
    M_inv = ca.DM(np.linalg.inv(mass_matrix(vehicle)))
    K11, K12 = ca.DM(M_a[:3, :3]), ca.DM(M_a[:3, 3:])
    K21, K22 = ca.DM(M_a[3:, :3]), ca.DM(M_a[3:, 3:])

    C_bi = dcm_body_from_ned(phi, theta, psi)
    w_b = C_bi @ ned_from_neu(wind)
    v_r = v - w_b

    # canopy air data (aerodynamic centre moves with omega x r_c)
    v_c = v_r + ca.cross(om, r_c)
    V = ca.sqrt(ca.dot(v_c, v_c) + 1e-300)
    alpha_b = ca.atan2(v_c[2], v_c[0])
    beta = ca.asin(v_c[1] / V)
    alpha = alpha_b - cp.rigging
    co = coefficients(vehicle.aero, alpha, beta, om, V, ds, da, cp.span, cp.chord)
    qS = 0.5 * rho * V**2 * cp.area
    x_w, y_w, z_w = wind_axes(alpha_b, beta)
    F_aero = qS * (-co.CD * x_w + co.CY * y_w - co.CL * z_w)
    M_aero = qS * ca.vertcat(cp.span * co.Cl, cp.chord * co.Cm, cp.span * co.Cn)
    M_aero = M_aero + ca.cross(r_c, F_aero)

    F_ext = F_aero + m * gravity_body(phi, theta, g)
    M_ext = M_aero
    if pay.drag_area * pay.drag_coefficient > 0.0:
        v_p = v_r + ca.cross(om, r_p)
        F_p = -0.5 * rho * pay.drag_area * pay.drag_coefficient * ca.sqrt(
            ca.dot(v_p, v_p) + 1e-300
        ) * v_p
        F_ext = F_ext + F_p
        M_ext = M_ext + ca.cross(r_p, F_p)

    p_a = K11 @ v_r + K12 @ om
    l_a = K21 @ v_r + K22 @ om
    om_x_wb = ca.cross(om, w_b)
    rhs_f = F_ext - m * ca.cross(om, v) - ca.cross(om, p_a) - K11 @ om_x_wb
    rhs_m = (
        M_ext
        - ca.cross(om, J @ om)
        - ca.cross(om, l_a)
        - ca.cross(v_r, K12 @ om)
        - K21 @ om_x_wb
    )
    if options.munk_moment:
        rhs_m = rhs_m - ca.cross(v_r, K11 @ v_r)
    nudot = M_inv @ ca.vertcat(rhs_f, rhs_m)

    euler_dot = euler_rate_matrix(phi, theta) @ om
    pos_dot = neu_from_ned(C_bi.T @ v)
    xdot = ca.vertcat(pos_dot, euler_dot, nudot)
    return make_functions("rigid6", x, u, wind, xdot, (V, alpha, beta))
