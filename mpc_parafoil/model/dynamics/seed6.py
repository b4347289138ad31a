"""The seed's 6-DOF right-hand side (Appendix B, ``six_dof_parachute.m``), term for term.

Kept as a named variant so that users can reproduce the seed's results and see what the
corrected :mod:`~mpc_parafoil.model.dynamics.rigid6` changes. Its defects are reproduced on purpose:

* moments about the canopy aerodynamic centre but the translational equation of the mass centre,
  with the pendulum effect as ``-m g zcg sin(.)`` (seed eq. 4.37);
* forces only in the body x-z plane, no side force (eq. 4.36), and drag written along
  ``[cos, 0, -sin]`` of the body angle of attack, i.e. not opposite to the air velocity;
* apparent mass at the reference point, without the translation-rotation coupling, with the
  vehicle's density switch and B term (the seed: no density, angle of attack inside B);
* the inertia shifted to the canopy by ``m zcg^2`` on Jxx and Jyy (line 97);
* the Munk moment ``v x (K v)`` dropped unless ``ModelOptions(munk_moment=True)``.

Where the seed's code has zero wind, wind enters as the seed's eq. 4.65 (``v_rel = v - C_bi w``)
in the aerodynamic and apparent-mass terms; kinematics use the inertial velocity. The seed wraps
its Euler angles (``mod_range``); that does not change any derivative and is omitted.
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
from mpc_parafoil.model.aero import coefficients
from mpc_parafoil.model.apparent_mass import lissaman_brown
from mpc_parafoil.model.base import ModelOptions, make_functions, symbols
from mpc_parafoil.model.vehicle import Vehicle

__all__ = ["build_seed6"]


def build_seed6(vehicle: Vehicle, options: ModelOptions) -> tuple[ca.Function, ca.Function]:
    """Return ``(dynamics, air_data)`` Functions of the seed formulation."""
    x, u, wind = symbols()
    phi, theta, psi = x[3], x[4], x[5]
    v = x[6:9]
    om = x[9:12]
    ds, da = u[0], u[1]

    env, cp, mp = vehicle.environment, vehicle.canopy, vehicle.mass
    m, g, rho = mp.mass, env.gravity, env.air_density
    zcg = -cp.position[2]

    C_bi = dcm_body_from_ned(phi, theta, psi)
    v_r = v - C_bi @ ned_from_neu(wind)
    V = ca.sqrt(ca.dot(v_r, v_r) + 1e-300)
    theta_a = ca.atan2(v_r[2], v_r[0])  # body angle of attack, seed line 71 before rigging
    alpha = theta_a - cp.rigging
    beta = ca.asin(v_r[1] / V)

    co = coefficients(vehicle.aero, alpha, beta, om, V, ds, da, cp.span, cp.chord)
    qbar = 0.5 * rho * V**2
    # seed eq. 4.36 / App. B lines 129-131 (drag direction as written there)
    F = qbar * cp.area * (
        co.CL * ca.vertcat(ca.sin(theta_a), 0, -ca.cos(theta_a))
        - co.CD * ca.vertcat(ca.cos(theta_a), 0, -ca.sin(theta_a))
    )
    # seed eq. 4.37 / App. B lines 132-134
    M = ca.vertcat(
        qbar * cp.area * cp.span * co.Cl - m * g * zcg * ca.sin(phi) * ca.cos(theta),
        qbar * cp.area * cp.chord * co.Cm - m * g * zcg * ca.sin(theta),
        qbar * cp.area * cp.span * co.Cn,
    )
    A, B, Cc, IA, IB, IC = lissaman_brown(vehicle, alpha)
    K = ca.vertcat(A, B, Cc)  # diagonal of K_abc
    K_I = np.array([IA, IB, IC], dtype=float)
    # seed App. B line 97: parallel-axis shift of the inertia to the canopy
    J = mp.inertia_matrix + m * np.diag([zcg**2, zcg**2, 0.0])
    JK_inv = np.linalg.inv(J + np.diag(K_I))

    g_b = gravity_body(phi, theta, g)
    # seed eq. 4.54 / App. B lines 141-142; (I + K/m) is diagonal
    vdot = (F / m - ca.cross(om, v + K * v_r / m) + g_b) / (1.0 + K / m)  # type: ignore[operator]
    # seed eq. 4.58 / App. B lines 152-154
    moment = M - ca.cross(om, K_I * om) - ca.cross(om, ca.DM(J) @ om)
    if options.munk_moment:
        moment = moment - ca.cross(v_r, K * v_r)
    omdot = ca.DM(JK_inv) @ moment
    euler_dot = euler_rate_matrix(phi, theta) @ om
    pos_dot = neu_from_ned(C_bi.T @ v)

    xdot = ca.vertcat(pos_dot, euler_dot, vdot, omdot)
    return make_functions("seed6", x, u, wind, xdot, (V, alpha, beta))
