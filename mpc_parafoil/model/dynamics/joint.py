"""Pieces of the two-body (canopy + payload) formulation: mass split, joint and body equations.

Both bodies are written about the confluence point C (the joint), in their own body axes:
``nu = [v_C; omega]`` with ``v_C`` the inertial velocity of C. For a body of generalized mass
``M_RB`` about C and apparent mass ``M_A`` about C, with fluid momentum taken with the
air-relative velocity ``v_r = v_C - w_b``, Kirchhoff's equations in body components are

.. math::
    (M_{RB} + M_A)\\,\\dot\\nu = \\begin{bmatrix}
        F - \\omega\\times(P_{RB} + P_A) - K_{11}(\\omega\\times w_b) \\\\
        M_C - \\omega\\times(L_{RB} + L_A) - v_C\\times P_{RB} - v_r\\times P_A
            - K_{21}(\\omega\\times w_b)
    \\end{bmatrix},

``[P_RB; L_RB] = M_RB nu``, ``[P_A; L_A] = M_A [v_r; omega]``; ``F`` and ``M_C`` are the external
force and its moment about C. About the mass centre with ``M_RB = diag(m I, J)`` this is exactly
the ``rigid6`` right-hand side. As there, the steady (Munk) part ``-v_r x K11 v_r`` is left out
unless asked for.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import VehicleError
from mpc_parafoil.frames import euler_rate_matrix
from mpc_parafoil.model.aero import coefficients, wind_axes
from mpc_parafoil.model.apparent_mass import transfer_to_point
from mpc_parafoil.model.dynamics.rigid6 import fluid_mass_matrix
from mpc_parafoil.model.vehicle import Joint, Vehicle

__all__ = [
    "SLEGERS_YAW_DAMPING",
    "SLEGERS_YAW_STIFFNESS",
    "TwoBody",
    "body_rhs",
    "canopy_aero",
    "default_joint",
    "joint_torques",
    "relative_euler",
    "two_body",
]

Sym = Any
Array = npt.NDArray[np.float64]

#: Relative-yaw spring and damper of Slegers & Costello (JGCD 26(6), 2003), N m/rad, N m s/rad.
SLEGERS_YAW_STIFFNESS = 0.47
SLEGERS_YAW_DAMPING = 0.034
#: Roll/pitch damper of the default joint: its time constant against its own spring, s.
DEFAULT_TILT_TIME = 0.1


@dataclass(frozen=True)
class TwoBody:
    """Mass split of a vehicle into canopy and payload, about the system mass centre G.

    Vectors are in the body axes of the rigid system (both bodies aligned), m; inertias are
    about each body's own mass centre, kg m^2.

    Attributes
    ----------
    canopy_mass, payload_mass : float
        kg; they add up to ``mass.mass``.
    joint, canopy_cg, payload_cg : (3,) array
        Confluence point C and the two mass centres relative to G, m.
    canopy_inertia, payload_inertia : (3, 3) array
        kg m^2; with the parallel-axis terms they add up to ``mass.inertia``.
    stiffness, damping : (3,) array
        Relative roll, pitch, yaw spring (N m/rad) and damper (N m s/rad).
    """

    canopy_mass: float
    payload_mass: float
    joint: Array
    canopy_cg: Array
    payload_cg: Array
    canopy_inertia: Array
    payload_inertia: Array
    stiffness: Array
    damping: Array

    def rigid_mass_matrix(self, body: str) -> Array:
        """6x6 rigid-body mass matrix of ``"canopy"`` or ``"payload"`` about the joint C."""
        if body == "canopy":
            m, r, J = self.canopy_mass, self.canopy_cg, self.canopy_inertia
        else:
            m, r, J = self.payload_mass, self.payload_cg, self.payload_inertia
        about_cg = np.block([[m * np.eye(3), np.zeros((3, 3))], [np.zeros((3, 3)), J]])
        return transfer_to_point(about_cg, r - self.joint)


def _parallel_axis(mass: float, r: Array) -> Array:
    """Inertia of a point mass at ``r`` about the origin, kg m^2."""
    return mass * (float(r @ r) * np.eye(3) - np.outer(r, r))


def default_joint(vehicle: Vehicle) -> Joint:
    """The joint used when a vehicle file has no ``[joint]`` section.

    Derived from the file alone: the canopy mass centre is put at the canopy's aerodynamic
    centre and the payload mass centre at ``payload.position``; the canopy mass is the share that
    puts the system mass centre where ``[mass]`` says (``m_c = m z_p / (z_p - z_c)``, zero when the
    payload is at or above the mass centre). The canopy inertia is that of a flat plate of span
    ``b`` and chord ``c`` (``m_c/12 diag(b^2, c^2, b^2 + c^2)``). The joint is at the payload
    point. Roll and pitch are held by a stiff spring, ``k = m g |z_c|`` (the pendulum stiffness of
    the rigid system) with a damper of time constant 0.1 s, so the default joint keeps the rigid
    body's tilt; yaw has the spring-damper of Slegers & Costello (0.47 N m/rad, 0.034 N m s/rad).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (its ``joint`` field is ignored).
    """
    m = vehicle.mass.mass
    cp, pay = vehicle.canopy, vehicle.payload
    z_c, z_p = cp.position[2], pay.position[2]
    m_c = m * z_p / (z_p - z_c) if z_p > 0.0 else 0.0
    b, c = cp.span, cp.chord
    jxx, jyy, jzz = (m_c / 12.0 * s for s in (b**2, c**2, b**2 + c**2))
    k_tilt = m * vehicle.environment.gravity * abs(z_c)
    return Joint(
        position=pay.position,
        canopy_mass=m_c,
        canopy_mass_position=cp.position,
        canopy_inertia=((jxx, 0.0, 0.0), (0.0, jyy, 0.0), (0.0, 0.0, jzz)),
        stiffness=(k_tilt, k_tilt, SLEGERS_YAW_STIFFNESS),
        damping=(DEFAULT_TILT_TIME * k_tilt, DEFAULT_TILT_TIME * k_tilt, SLEGERS_YAW_DAMPING),
    )


def two_body(vehicle: Vehicle) -> TwoBody:
    """Split a vehicle's mass properties into canopy and payload.

    The payload gets ``m_p = m - m_c``, its mass centre at ``-m_c r_c / m_p`` (so that G stays the
    system mass centre) and ``J_p = J - J_c - m_c S(r_c) - m_p S(r_p)``, with
    ``S(r) = |r|^2 I - r r'`` the parallel-axis term.

    Parameters
    ----------
    vehicle : Vehicle
        With a ``[joint]`` section, or none (then :func:`default_joint`).

    Raises
    ------
    VehicleError
        If the canopy takes all the mass, or leaves the payload an inertia that is not positive
        definite.
    """
    jt = vehicle.joint if vehicle.joint is not None else default_joint(vehicle)
    m = vehicle.mass.mass
    m_c = jt.canopy_mass
    if not m_c < m:
        raise VehicleError(f"joint.canopy_mass: expected less than mass.mass = {m} kg, got {m_c}")
    m_p = m - m_c
    r_c = np.array(jt.canopy_mass_position, dtype=float)
    r_p = -m_c * r_c / m_p
    J_c = np.array(jt.canopy_inertia, dtype=float)
    J_p = vehicle.mass.inertia_matrix - J_c - _parallel_axis(m_c, r_c) - _parallel_axis(m_p, r_p)
    eig = np.linalg.eigvalsh(0.5 * (J_p + J_p.T))
    if not (np.all(np.isfinite(eig)) and eig.min() > 0.0):
        raise VehicleError(
            "joint: expected the payload inertia that mass.inertia leaves after the canopy's "
            "share to be positive definite (eigenvalues > 0 kg m^2), got eigenvalues "
            f"{np.round(eig, 6).tolist()}"
        )
    return TwoBody(
        canopy_mass=m_c, payload_mass=m_p, joint=np.array(jt.position, dtype=float),
        canopy_cg=r_c, payload_cg=r_p, canopy_inertia=J_c, payload_inertia=J_p,
        stiffness=np.array(jt.stiffness, dtype=float), damping=np.array(jt.damping, dtype=float),
    )


def canopy_apparent_mass(vehicle: Vehicle, joint: Array) -> Array:
    """The ``rigid6`` apparent-mass matrix moved from the mass centre G to the joint C."""
    return transfer_to_point(fluid_mass_matrix(vehicle), -np.asarray(joint, dtype=float))


def relative_euler(R: Sym) -> Sym:
    """3-2-1 Euler angles ``[roll, pitch, yaw]`` of the rotation ``R = C_p C_c'`` (rad).

    ``R`` takes canopy-axes components to payload-axes components, so these are the payload's
    attitude seen from the canopy, built like ``dcm_body_from_ned``.
    """
    return ca.vertcat(ca.atan2(R[1, 2], R[2, 2]), -ca.asin(R[0, 2]), ca.atan2(R[0, 1], R[0, 0]))


def joint_torques(
    R: Sym, om_c: Sym, om_p: Sym, stiffness: Array, damping: Array
) -> tuple[Sym, Sym, Sym]:
    """Spring-damper torques of the joint and its spring energy.

    With relative angles ``a`` (:func:`relative_euler`) and ``a_dot = H(a) (om_p - R om_c)``,
    the torque on the payload is ``tau_p = -H(a)' (K a + D a_dot)`` (payload axes) and the one on
    the canopy ``tau_c = -R' tau_p`` (canopy axes). They derive from the potential
    ``0.5 a' K a``, so the spring stores energy and the damper only dissipates it.

    Parameters
    ----------
    R : expression (3, 3)
        ``C_p C_c'``.
    om_c, om_p : expression (3,)
        Canopy and payload body rates in their own axes, rad/s.
    stiffness, damping : (3,) array
        N m/rad and N m s/rad on relative roll, pitch, yaw.

    Returns
    -------
    tau_c, tau_p, energy : expression
        N m (canopy axes), N m (payload axes), J.
    """
    a = relative_euler(R)
    H = euler_rate_matrix(a[0], a[1])
    a_dot = H @ (om_p - R @ om_c)
    K, D = ca.diag(ca.DM(stiffness)), ca.diag(ca.DM(damping))
    tau_p = -H.T @ (K @ a + D @ a_dot)
    return -R.T @ tau_p, tau_p, 0.5 * ca.dot(a, K @ a)


def body_rhs(
    m_rb: Array,
    v: Sym,
    om: Sym,
    force: Sym,
    moment: Sym,
    m_a: Array | None = None,
    w_b: Sym = None,
    munk_moment: bool = False,
    munk_point: Array | None = None,
) -> Sym:
    """Right-hand side of Kirchhoff's equations of one body about a reference point.

    Parameters
    ----------
    m_rb : (6, 6) array
        Rigid-body generalized mass about the reference point, body axes.
    v, om : expression (3,)
        Inertial velocity of the reference point and body rates, body axes, m/s and rad/s.
    force, moment : expression (3,)
        External force (N) and its moment about the reference point (N m), body axes.
    m_a : (6, 6) array, optional
        Apparent mass about the reference point (none for the payload).
    w_b : expression (3,), optional
        Wind in body axes, m/s (with ``m_a``).
    munk_moment : bool
        Keep the steady apparent-mass moment ``-v_r x K11 v_r``.
    munk_point : (3,) array, optional
        Where the steady moment that is left out is evaluated, relative to the reference point,
        body axes, m: it is ``-v_m x K11 v_m`` with ``v_m = v_r + om x munk_point`` (a couple, so
        the same about every point). Default: the reference point itself.

    Returns
    -------
    expression (6,)
        ``rhs`` with ``(m_rb + m_a) nu_dot = rhs`` (module docstring).
    """
    h = ca.DM(m_rb) @ ca.vertcat(v, om)
    f = force - ca.cross(om, h[:3])
    m = moment - ca.cross(om, h[3:]) - ca.cross(v, h[:3])
    if m_a is not None:
        v_r = v - w_b
        K = ca.DM(m_a)
        h_a = K @ ca.vertcat(v_r, om)
        om_w = ca.cross(om, w_b)
        f = f - ca.cross(om, h_a[:3]) - K[:3, :3] @ om_w
        m = m - ca.cross(om, h_a[3:]) - ca.cross(v_r, h_a[:3]) - K[3:, :3] @ om_w
        if not munk_moment:
            v_m = v_r if munk_point is None else v_r + ca.cross(om, ca.DM(munk_point))
            m = m + ca.cross(v_m, K[:3, :3] @ v_m)
    return ca.vertcat(f, m)


def canopy_aero(
    vehicle: Vehicle, v_air: Sym, om: Sym, delta_s: Sym, delta_a: Sym
) -> tuple[Sym, Sym, tuple[Sym, Sym, Sym]]:
    """Canopy aerodynamic force and moment about its aerodynamic centre.

    Parameters
    ----------
    vehicle : Vehicle
        Canopy geometry, coefficients and air density.
    v_air : expression (3,)
        Air-relative velocity of the aerodynamic centre, canopy body axes, m/s.
    om : expression (3,)
        Canopy body rates, rad/s.
    delta_s, delta_a : expression
        Symmetric and asymmetric brake.

    Returns
    -------
    force, moment, (airspeed, alpha, beta)
        N and N m in canopy body axes; m/s, rad (from the chord), rad.
    """
    cp = vehicle.canopy
    airspeed = ca.sqrt(ca.dot(v_air, v_air) + 1e-300)
    alpha_body = ca.atan2(v_air[2], v_air[0])
    beta = ca.asin(v_air[1] / airspeed)
    alpha = alpha_body - cp.rigging
    co = coefficients(vehicle.aero, alpha, beta, om, airspeed, delta_s, delta_a,
                      cp.span, cp.chord)
    x_w, y_w, z_w = wind_axes(alpha_body, beta)
    q_s = 0.5 * vehicle.environment.air_density * cp.area * airspeed**2
    force = q_s * (co.CY * y_w - co.CD * x_w - co.CL * z_w)
    moment = q_s * ca.vertcat(co.Cl * cp.span, co.Cm * cp.chord, co.Cn * cp.span)
    return force, moment, (airspeed, alpha, beta)
