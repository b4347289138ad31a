"""The 9-DOF two-body formulation ``ninedof``: canopy and payload joined at the confluence point.

After Slegers & Costello (JGCD 26(6), 2003): two rigid bodies, the canopy ``c`` and the payload
``p``, share the confluence point C (a ball joint with a rotational spring-damper on the relative
attitude). The joint force is not eliminated by hand: at every evaluation the twelve unknowns

.. math::
    y = [\\dot v_C^c,\\ \\dot\\omega_c,\\ \\dot\\omega_p,\\ F_C^p]

(joint acceleration in canopy axes, both angular accelerations, joint force on the payload in
payload axes) solve the 12x12 linear system formed by the two bodies' Kirchhoff equations about
C (:mod:`mpc_parafoil.model.dynamics.joint`) and the kinematic link
``v_C^p = R v_C^c``, ``R = C_p C_c'``:

.. math::
    \\begin{bmatrix}
        M_c^{v} & M_c^{\\omega} & 0 & [R'; 0] \\\\
        M_p^{v} R & 0 & M_p^{\\omega} & [-I; 0]
    \\end{bmatrix} y =
    \\begin{bmatrix} h_c \\\\ h_p - M_p^{v}\\,(R(\\omega_c\\times v_C^c) - \\omega_p\\times v_C^p)
    \\end{bmatrix}

with ``M_c = M_RB,c + M_A`` (canopy rigid body plus the ``rigid6`` apparent mass, both about C),
``M_p = M_RB,p`` and ``h_c``, ``h_p`` the Kirchhoff right-hand sides with the canopy
aerodynamics, each body's weight, the payload drag and the joint torques. The joint force has no
moment about C, the reference point of both bodies.

State (18, the first twelve named as in ``rigid6``):

===== ======================= ====== ==========================================================
index name                    unit   meaning
===== ======================= ====== ==========================================================
0-2   pN, pE, pU              m      confluence point C, inertial north-east-up
3-5   phi, theta, psi         rad    canopy 3-2-1 Euler angles (NED)
6-8   u, v, w                 m/s    inertial velocity of C in canopy body axes
9-11  p, q, r                 rad/s  canopy body rates
12-14 phi_p, theta_p, psi_p   rad    payload 3-2-1 Euler angles (NED)
15-17 p_p, q_p, r_p           rad/s  payload body rates
===== ======================= ====== ==========================================================

At zero relative attitude both body frames are the system body axes of the vehicle file, so the
stiff-joint limit is the ``rigid6`` vehicle.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import ModelError
from mpc_parafoil.frames import (
    dcm_body_from_ned,
    euler_rate_matrix,
    gravity_body,
    ned_from_neu,
    neu_from_ned,
)
from mpc_parafoil.model.base import STATE_LOWER, ModelOptions, ParafoilModel, make_functions
from mpc_parafoil.model.dynamics.joint import (
    body_rhs,
    canopy_aero,
    canopy_apparent_mass,
    joint_torques,
    relative_euler,
    two_body,
)
from mpc_parafoil.model.vehicle import Vehicle

Array = npt.NDArray[np.float64]
Body = Literal["canopy", "payload"]

__all__ = [
    "NINEDOF_STATE_NAMES",
    "NINEDOF_STATE_UNITS",
    "auxiliary_function",
    "build_ninedof",
    "from_rigid6",
    "rigid6_view",
    "to_rigid6",
]

NINEDOF_STATE_NAMES: tuple[str, ...] = (
    "pN", "pE", "pU", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
    "phi_p", "theta_p", "psi_p", "p_p", "q_p", "r_p",
)
NINEDOF_STATE_UNITS: tuple[str, ...] = (
    "m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s",
    "rad", "rad", "rad", "rad/s", "rad/s", "rad/s",
)
_LOWER = np.concatenate([STATE_LOWER, STATE_LOWER[3:6], STATE_LOWER[9:12]])
_AUX_NAMES = ("joint_force", "energy", "relative_angles", "canopy_cg", "payload_cg",
              "canopy_cg_velocity", "payload_cg_velocity")


def _expressions(vehicle: Vehicle, options: ModelOptions) -> dict[str, ca.SX]:
    """All symbolic quantities of the formulation (module docstring)."""
    tb = two_body(vehicle)
    x, u, wind = ca.SX.sym("x", 18), ca.SX.sym("u", 2), ca.SX.sym("wind", 3)
    eul_c, v_c, om_c = x[3:6], x[6:9], x[9:12]
    eul_p, om_p = x[12:15], x[15:18]
    env, pay = vehicle.environment, vehicle.payload
    g, rho = env.gravity, env.air_density
    C_c = dcm_body_from_ned(eul_c[0], eul_c[1], eul_c[2])
    C_p = dcm_body_from_ned(eul_p[0], eul_p[1], eul_p[2])
    R = C_p @ C_c.T
    w_ned = ned_from_neu(wind)
    w_c, w_p = C_c @ w_ned, C_p @ w_ned
    r_j = tb.joint
    rho_c, rho_p = tb.canopy_cg - r_j, tb.payload_cg - r_j  # mass centres from C

    # canopy: aerodynamics at its aerodynamic centre, weight at its mass centre
    r_ac = np.asarray(vehicle.canopy.position) - r_j
    F_aero, M_aero, air = canopy_aero(
        vehicle, v_c - w_c + ca.cross(om_c, ca.DM(r_ac)), om_c, u[0], u[1]
    )
    W_c = tb.canopy_mass * gravity_body(eul_c[0], eul_c[1], g)
    F_c = F_aero + W_c
    M_c = M_aero + ca.cross(ca.DM(r_ac), F_aero) + ca.cross(ca.DM(rho_c), W_c)

    # payload: weight and drag
    v_p = R @ v_c
    W_p = tb.payload_mass * gravity_body(eul_p[0], eul_p[1], g)
    F_p, M_p = W_p, ca.cross(ca.DM(rho_p), W_p)
    cd_s = pay.drag_area * pay.drag_coefficient
    if cd_s > 0.0:
        r_d = ca.DM(np.asarray(pay.position) - r_j)
        v_d = v_p - w_p + ca.cross(om_p, r_d)
        drag = -0.5 * rho * cd_s * ca.sqrt(ca.dot(v_d, v_d) + 1e-300) * v_d
        F_p, M_p = F_p + drag, M_p + ca.cross(r_d, drag)

    tau_c, tau_p, e_spring = joint_torques(R, om_c, om_p, tb.stiffness, tb.damping)
    Mrb_c, Mrb_p = tb.rigid_mass_matrix("canopy"), tb.rigid_mass_matrix("payload")
    M_a = canopy_apparent_mass(vehicle, r_j)
    h_c = body_rhs(Mrb_c, v_c, om_c, F_c, M_c + tau_c, m_a=M_a, w_b=w_c,
                   munk_moment=options.munk_moment, munk_point=-r_j)
    h_p = body_rhs(Mrb_p, v_p, om_p, F_p, M_p + tau_p)

    Mc, Mp = ca.DM(Mrb_c + M_a), ca.DM(Mrb_p)
    Z3, I3 = ca.DM.zeros(3, 3), ca.DM.eye(3)
    link = R @ ca.cross(om_c, v_c) - ca.cross(om_p, v_p)  # d/dt v_C^p = R a + link
    A = ca.vertcat(
        ca.horzcat(Mc[:, :3], Mc[:, 3:], ca.DM.zeros(6, 3), ca.vertcat(R.T, Z3)),
        ca.horzcat(Mp[:, :3] @ R, ca.DM.zeros(6, 3), Mp[:, 3:], ca.vertcat(-I3, Z3)),
    )
    y = ca.solve(A, ca.vertcat(h_c, h_p - Mp[:, :3] @ link))
    xdot = ca.vertcat(
        neu_from_ned(C_c.T @ v_c), euler_rate_matrix(eul_c[0], eul_c[1]) @ om_c, y[0:3], y[3:6],
        euler_rate_matrix(eul_p[0], eul_p[1]) @ om_p, y[6:9],
    )

    # diagnostics: energy (still-air kinetic + potential + spring), mass-centre motion
    j_ned = ned_from_neu(x[0:3])
    cg_c = j_ned + C_c.T @ ca.DM(rho_c)
    cg_p = j_ned + C_p.T @ ca.DM(rho_p)
    nu_c, nu_p = ca.vertcat(v_c, om_c), ca.vertcat(v_p, om_p)
    kinetic = 0.5 * (ca.dot(nu_c, Mc @ nu_c) + ca.dot(nu_p, Mp @ nu_p))
    potential = -g * (tb.canopy_mass * cg_c[2] + tb.payload_mass * cg_p[2])
    return {
        "x": x, "u": u, "wind": wind, "xdot": xdot, "airspeed": air[0], "alpha": air[1],
        "beta": air[2], "joint_force": y[9:12], "energy": kinetic + potential + e_spring,
        "relative_angles": relative_euler(R), "canopy_cg": neu_from_ned(cg_c),
        "payload_cg": neu_from_ned(cg_p),
        "canopy_cg_velocity": neu_from_ned(C_c.T @ (v_c + ca.cross(om_c, ca.DM(rho_c)))),
        "payload_cg_velocity": neu_from_ned(C_p.T @ (v_p + ca.cross(om_p, ca.DM(rho_p)))),
    }


def build_ninedof(vehicle: Vehicle, options: ModelOptions) -> ParafoilModel:
    """The ``ninedof`` :class:`~mpc_parafoil.model.ParafoilModel` of a vehicle.

    Ports as every formulation: ``dynamics(x[18], u[2], wind[3]) -> xdot[18]`` and
    ``air_data(x[18], wind[3]) -> (airspeed, alpha, beta)`` of the canopy (m/s, rad from the
    chord, rad). Wind north-east-up, m/s.

    Parameters
    ----------
    vehicle : Vehicle
        With or without a ``[joint]`` section (see
        :func:`~mpc_parafoil.model.dynamics.joint.two_body`).
    options : ModelOptions
        ``munk_moment`` as in ``rigid6``.
    """
    e = _expressions(vehicle, options)
    dyn, air = make_functions("ninedof", e["x"], e["u"], e["wind"], e["xdot"],
                              (e["airspeed"], e["alpha"], e["beta"]))
    return ParafoilModel(
        formulation="ninedof", vehicle=vehicle, options=options, dynamics=dyn, air_data=air,
        state_names=NINEDOF_STATE_NAMES, state_units=NINEDOF_STATE_UNITS,
        state_lower=_LOWER.copy(), state_upper=-_LOWER,
        rigid6_map=to_rigid6, rigid6_inverse=from_rigid6,
    )


def auxiliary_function(model: ParafoilModel) -> ca.Function:
    """Diagnostics of a ``ninedof`` model as one Function ``(x, u, wind) -> ...``.

    Outputs: ``joint_force`` (force of the canopy on the payload at C, payload axes, N),
    ``energy`` (still-air kinetic energy of both bodies and the apparent mass, plus potential and
    spring energy, J), ``relative_angles`` (payload roll, pitch, yaw relative to the canopy, rad),
    ``canopy_cg``, ``payload_cg`` (mass centres, NEU, m) and ``canopy_cg_velocity``,
    ``payload_cg_velocity`` (their inertial velocities, NEU, m/s).

    Parameters
    ----------
    model : ParafoilModel
        A ``ninedof`` model.
    """
    _check(model)
    e = _expressions(model.vehicle, model.options)
    return ca.Function("ninedof_aux", [e["x"], e["u"], e["wind"]], [e[k] for k in _AUX_NAMES],
                       ["x", "u", "wind"], list(_AUX_NAMES))


def _check(model: ParafoilModel) -> None:
    if model.formulation != "ninedof":
        raise ModelError(f"model: expected formulation 'ninedof', got {model.formulation!r}")


def _dcm(euler: Array) -> Array:
    """:func:`~mpc_parafoil.frames.dcm_body_from_ned` in numpy (NED to body components)."""
    (cf, ct, cp), (sf, st, sp) = np.cos(euler), np.sin(euler)
    return np.array([
        [ct * cp, ct * sp, -st],
        [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
        [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct],
    ])


def _cross(a: Array, b: Array) -> Array:
    """``np.cross`` of two 3-vectors, without its overhead (called every plant step)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _vector(x: npt.ArrayLike, n: int, name: str) -> Array:
    arr = np.asarray(x, dtype=float).ravel()
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise ModelError(f"{name}: expected {n} finite values, got {arr.size}")
    return arr


def rigid6_view(vehicle: Vehicle, body: Body = "payload") -> Callable[[npt.ArrayLike], Array]:
    """:func:`to_rigid6` of one vehicle as a function of the state alone (mass split done once).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle the states belong to.
    body : {"payload", "canopy"}
        Whose attitude and rates the rigid state carries.

    Returns
    -------
    callable
        ``view(x9) -> (12,) array``.
    """
    if body not in ("payload", "canopy"):
        raise ModelError(f"body: expected 'payload' or 'canopy', got {body!r}")
    tb = two_body(vehicle)
    rho_c, rho_p = tb.canopy_cg - tb.joint, tb.payload_cg - tb.joint
    m = tb.canopy_mass + tb.payload_mass
    f_c, f_p = tb.canopy_mass / m, tb.payload_mass / m
    up = np.array([1.0, 1.0, -1.0])

    def view(x9: npt.ArrayLike) -> Array:
        x = _vector(x9, 18, "x9")
        C_c, C_p = _dcm(x[3:6]), _dcm(x[12:15])
        r_g = f_c * C_c.T @ rho_c + f_p * C_p.T @ rho_p
        v_g = C_c.T @ x[6:9] + (f_c * C_c.T @ _cross(x[9:12], rho_c)
                                + f_p * C_p.T @ _cross(x[15:18], rho_p))
        eul, C, om = (x[3:6], C_c, x[9:12]) if body == "canopy" else (x[12:15], C_p, x[15:18])
        return np.concatenate([x[0:3] + r_g * up, eul, C @ v_g, om])

    return view


def to_rigid6(x9: npt.ArrayLike, vehicle: Vehicle, body: Body = "payload") -> Array:
    """The ``rigid6`` state equivalent to a ``ninedof`` state.

    Position and velocity are those of the system mass centre (mass-weighted over both bodies);
    attitude and rates those of ``body``, the velocity in its axes. ``payload`` is where the
    navigation sensors of a small parafoil sit. For many states of one vehicle,
    :func:`rigid6_view` does the mass split once.

    Parameters
    ----------
    x9 : (18,) array
        ``ninedof`` state.
    vehicle : Vehicle
        The vehicle the state belongs to (for the mass split).
    body : {"payload", "canopy"}
        Whose attitude and rates the rigid state carries.

    Returns
    -------
    (12,) array
        ``[pN, pE, pU, phi, theta, psi, u, v, w, p, q, r]``.
    """
    x = _vector(x9, 18, "x9")
    return rigid6_view(vehicle, body)(x)


def from_rigid6(x6: npt.ArrayLike, vehicle: Vehicle) -> Array:
    """The ``ninedof`` state of a rigid motion: both bodies aligned, with the same rates.

    Exact inverse of :func:`to_rigid6` (for either body) on such states.

    Parameters
    ----------
    x6 : (12,) array
        ``rigid6`` state (mass-centre position NEU, Euler angles, body velocity, body rates).
    vehicle : Vehicle
        Gives the joint position relative to the mass centre.

    Returns
    -------
    (18,) array
    """
    x = _vector(x6, 12, "x6")
    r_j = two_body(vehicle).joint
    C = _dcm(x[3:6])
    pos = x[0:3] + (C.T @ r_j) * np.array([1.0, 1.0, -1.0])
    v_j = x[6:9] + np.cross(x[9:12], r_j)
    return np.concatenate([pos, x[3:6], v_j, x[9:12], x[3:6], x[9:12]])
