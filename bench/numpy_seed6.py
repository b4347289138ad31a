"""The seed6 right-hand side and a fixed-step RK4 loop in plain numpy: the hand-written baseline.

This is what a user would write without CasADi: the same equations as
:mod:`mpc_parafoil.model.dynamics.seed6` (the seed's Appendix B ``six_dof_parachute.m``), coded
independently from the :class:`~mpc_parafoil.model.vehicle.Vehicle` parameters, with numpy arrays
and small matrix products evaluated step by step in Python. Constant matrices (inertia with the
parallel-axis shift, its inverse with the apparent inertia) are computed once, as a careful user
would. ``tests/test_bench_baseline.py`` checks it against ``build_model(..., "seed6").dynamics``
to 1e-10 relative, so the speed comparison in ``bench/sim.py`` is between equal computations.

It is a benchmark baseline only; the package itself never uses it (one symbolic model feeds
everything, STYLE rule 3).

Equations (body axes, NED inertial frame inside, NEU positions and wind outside):

.. math::
    v_r = v - C_{bi} w_{NED}, \\quad V = |v_r|, \\quad \\theta_a = \\operatorname{atan2}(w_r, u_r),
    \\quad \\alpha = \\theta_a - \\mu, \\quad \\beta = \\arcsin(v_r / V)

    F = \\bar q S \\left(C_L [\\sin\\theta_a, 0, -\\cos\\theta_a] - C_D [\\cos\\theta_a, 0,
        -\\sin\\theta_a]\\right)

    \\dot v = \\frac{F/m - \\omega \\times (v + K v_r / m) + g_b}{1 + K/m}, \\quad
    \\dot\\omega = (J + K_I)^{-1} \\left(M - \\omega\\times K_I\\omega - \\omega\\times J\\omega
        [- v_r \\times K v_r]\\right)
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from mpc_parafoil.model.vehicle import Vehicle

__all__ = ["Seed6Numpy", "rk4"]

Array = npt.NDArray[np.float64]


def _cross(a: Array, b: Array) -> Array:
    """Cross product of two 3-vectors (``np.cross`` is several times slower on 3 elements)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


class Seed6Numpy:
    """The seed's 6-DOF right-hand side for one vehicle, in numpy.

    Parameters
    ----------
    vehicle : Vehicle
        Parameters (e.g. ``load_vehicle("seed-2006-verbatim")``).
    munk_moment : bool
        Keep the Munk moment ``-v_r x (K v_r)``, as ``ModelOptions(munk_moment=True)``.
    """

    def __init__(self, vehicle: Vehicle, munk_moment: bool = False) -> None:
        env, cp, mp, am = vehicle.environment, vehicle.canopy, vehicle.mass, vehicle.apparent_mass
        self.m = mp.mass
        self.g = env.gravity
        self.rho = env.air_density
        self.zcg = -cp.position[2]
        self.S, self.b, self.c = cp.area, cp.span, cp.chord
        self.rigging = math.radians(cp.rigging_deg)
        self.aero = vehicle.aero
        self.k = 180.0 / math.pi if vehicle.aero.convention == "seed_per_degree" else 1.0
        self.munk = munk_moment
        # Lissaman-Brown terms (seed eqs. 4.59-4.64); B may depend on alpha (seed line 75)
        rho_am = env.air_density if am.include_density else 1.0
        b, c, t = cp.span, cp.chord, cp.thickness
        self.seed_alpha_b = am.b_term == "seed_alpha"
        self.A = rho_am * am.k_a * math.pi / 4.0 * t**2 * b
        self.B_t2 = rho_am * am.k_b * math.pi / 4.0 * c  # B = B_t2 * (t^2 + 2 a^2)
        self.t2 = t**2
        self.arc2 = cp.arc_height**2
        self.C = rho_am * am.k_c * math.pi / 4.0 * c**2 * b
        self.K_I = rho_am * np.array([
            am.k_ia * math.pi / 48.0 * c**2 * b**3,
            am.k_ib * 4.0 / (48.0 * math.pi) * c**4 * b,
            am.k_ic * math.pi / 48.0 * t**2 * b**3,
        ])
        # seed App. B line 97: inertia shifted to the canopy by m zcg^2 on Jxx and Jyy
        self.J = mp.inertia_matrix + self.m * np.diag([self.zcg**2, self.zcg**2, 0.0])
        self.JK_inv = np.linalg.inv(self.J + np.diag(self.K_I))

    def __call__(self, x: Array, u: Array, wind: Array) -> Array:
        """``xdot`` (12,) at state ``x`` (12,), input ``u`` (2,) and wind (3,), NEU m/s."""
        phi, theta, psi = x[3], x[4], x[5]
        v = x[6:9]
        om = x[9:12]
        ds, da = u[0], u[1]
        cf, sf = math.cos(phi), math.sin(phi)
        ct, st = math.cos(theta), math.sin(theta)
        cp, sp = math.cos(psi), math.sin(psi)
        C_bi = np.array([
            [ct * cp, ct * sp, -st],
            [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
            [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct],
        ])
        w_ned = np.array([wind[0], wind[1], -wind[2]])
        v_r = v - C_bi @ w_ned
        V = math.sqrt(float(v_r @ v_r) + 1e-300)
        theta_a = math.atan2(v_r[2], v_r[0])
        alpha = theta_a - self.rigging
        beta = math.asin(v_r[1] / V)

        co, k = self.aero, self.k
        a, bb = k * alpha, k * beta
        p_hat = k * om[0] * self.b / (2.0 * V)
        q_hat = k * om[1] * self.c / (2.0 * V)
        r_hat = k * om[2] * self.b / (2.0 * V)
        CL = co.CL0 + co.CL_alpha * a + co.CL_ds * ds
        CD = co.CD0 + co.CD_alpha * a + co.CD_alpha2 * a**2 + co.CD_ds * ds + co.CD_ds2 * ds**2
        Cl = co.Cl_beta * bb + co.Cl_p * p_hat + co.Cl_da * da
        Cm = co.Cm0 + co.Cm_alpha * a + co.Cm_q * q_hat + co.Cm_ds * ds + co.Cm_ds2 * ds**2
        Cn = co.Cn_beta * bb + co.Cn_r * r_hat + co.Cn_da * da

        qS = 0.5 * self.rho * V**2 * self.S
        sa, ca = math.sin(theta_a), math.cos(theta_a)
        F = qS * (CL * np.array([sa, 0.0, -ca]) - CD * np.array([ca, 0.0, -sa]))
        mgz = self.m * self.g * self.zcg
        M = np.array([
            qS * self.b * Cl - mgz * sf * ct,
            qS * self.c * Cm - mgz * st,
            qS * self.b * Cn,
        ])
        a2 = alpha**2 if self.seed_alpha_b else self.arc2
        K = np.array([self.A, self.B_t2 * (self.t2 + 2.0 * a2), self.C])

        g_b = self.g * np.array([-st, sf * ct, cf * ct])
        vdot = (F / self.m - _cross(om, v + K * v_r / self.m) + g_b) / (1.0 + K / self.m)
        moment = M - _cross(om, self.K_I * om) - _cross(om, self.J @ om)
        if self.munk:
            moment = moment - _cross(v_r, K * v_r)
        omdot = self.JK_inv @ moment
        tt = st / ct
        H = np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])
        euler_dot = H @ om
        pos_ned = C_bi.T @ v
        pos_dot = np.array([pos_ned[0], pos_ned[1], -pos_ned[2]])
        return np.concatenate([pos_dot, euler_dot, vdot, omdot])


def rk4(
    rhs: Callable[[Array, Array, Array], Array],
    x0: npt.ArrayLike,
    u: npt.ArrayLike,
    wind: npt.ArrayLike,
    dt: float,
    n_steps: int,
) -> Array:
    """Fixed-step classical RK4, constant input and wind; returns the ``(n_steps + 1, 12)`` states.

    Same stage formula as :func:`mpc_parafoil.model.integrators.rk4_step`
    (``x + h/6 (k1 + 2 k2 + 2 k3 + k4)``).
    """
    x = np.asarray(x0, dtype=float).copy()
    u_ = np.asarray(u, dtype=float)
    w_ = np.asarray(wind, dtype=float)
    out = np.empty((n_steps + 1, x.size))
    out[0] = x
    h = float(dt)
    for k in range(n_steps):
        k1 = rhs(x, u_, w_)
        k2 = rhs(x + 0.5 * h * k1, u_, w_)
        k3 = rhs(x + 0.5 * h * k2, u_, w_)
        k4 = rhs(x + h * k3, u_, w_)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[k + 1] = x
    return out
