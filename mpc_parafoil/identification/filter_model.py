"""The state-space model of the filter-error estimator: the vehicle plus a turbulence state.

The filter's state (22) is ``xa = [z (14) | gust g (3) | mean wind m (2) | gyro bias b (3)]``:
``z`` the identification model's 12 rigid-body states and 2 brake deflections
(:class:`~mpc_parafoil.identification.parametric.ParametricModel`), ``g`` the turbulence
north-east-up (m/s), ``m`` the constant horizontal mean wind north-east (m/s), ``b`` the gyro
bias (rad/s). Over a step ``dt`` the vehicle flies :attr:`ParametricModel.step` in the wind
``[m_N + g_N, m_E + g_E, g_U]`` (held over the step); the gust follows a first-order
Gauss-Markov process, the one-pole form of the MIL-F-8785C Dryden filters,

.. math:: g_{k+1} = a_k g_k + \\sigma_k \\sqrt{1 - a_k^2}\\, n_k, \\qquad
          a_k = e^{-V \\Delta t / L_k}, \\quad n_k \\sim N(0, I),

with the intensities ``sigma = (sigma_u, sigma_u, sigma_w)`` and scale lengths
``L = (L_u, L_u, L_w)`` of :func:`~mpc_parafoil.turbulence.dryden_parameters` at the logged
altitude (clipped to the low-altitude model's 10-1000 ft) and ``V`` the filter airspeed (m/s).
The mean wind and the bias are random constants. :func:`row_functions` gives the CasADi
Functions of one step (state, its Jacobians to the state and to the parameters) and of the
outputs (with their Jacobian), compiled once per model.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.identification.parametric import NZ, ParametricModel, theta_symbol
from mpc_parafoil.jit import CompileError, native
from mpc_parafoil.turbulence import LOW_ALTITUDE_LIMIT, MIN_ALTITUDE, dryden_parameters

__all__ = ["BIAS", "GUST", "MEAN", "NA", "GustModel", "RowFunctions", "gust_model"]

Array = npt.NDArray[np.float64]
NA = NZ + 8
GUST = slice(NZ, NZ + 3)
MEAN = slice(NZ + 3, NZ + 5)
BIAS = slice(NZ + 5, NZ + 8)


@dataclass(frozen=True)
class GustModel:
    """Per log row ``k`` the decay ``a[k]`` (3,) and the process-noise variance ``q[k]`` (3,)
    (m^2/s^2) of the step ``k -> k + 1``, and the stationary 1-sigma at the first row (m/s)."""

    a: Array
    q: Array
    sigma0: Array


def gust_model(t: Array, altitude: Array, w20: float, airspeed: float) -> GustModel:
    """The Gauss-Markov gust of a log (see the module).

    Parameters
    ----------
    t : (n,) array
        Row times, s.
    altitude : (n,) array
        Altitude above the ground at each row, m (clipped to 3.048-304.8 m).
    w20 : float
        MIL-F-8785C wind speed at 20 ft, m/s (light: 15 kt).
    airspeed : float
        Filter airspeed ``V``, m/s.
    """
    h = np.clip(altitude, MIN_ALTITUDE, LOW_ALTITUDE_LIMIT)
    sigma, length = dryden_parameters(h, w20)
    sig = sigma[:, [0, 1, 2]]
    ell = length[:, [0, 0, 2]]  # horizontal: L_u = L_v on both axes
    dt = np.diff(t)
    a = np.exp(-airspeed * dt[:, None] / ell[:-1])
    q = sig[1:] ** 2 - a**2 * sig[:-1] ** 2  # keeps the variance on sigma(h(t_k))^2
    q = np.maximum(q, sig[1:] ** 2 * (1.0 - a**2) * 1e-3)
    return GustModel(a=np.ascontiguousarray(a), q=np.ascontiguousarray(q),
                     sigma0=np.ascontiguousarray(sig[0]))


class RowFunctions:
    """The step, step-Jacobian and measure Functions of the filter model, compiled when possible.

    ``step(xa, cmd, dt, theta, a) -> xa_next``, ``jac(xa, cmd, dt, theta, a) -> A = d xa_next /
    d xa`` and ``measure(xa) -> (y[13], H = dy / d xa)``; :meth:`step_np`, :meth:`jac_np` and
    :meth:`measure_np` call them on (C-contiguous float64) numpy arrays.
    """

    def __init__(self, model: ParametricModel, compile: bool = True) -> None:
        self.model = model
        n = model.n_params
        xa, cmd, dt = ca.SX.sym("xa", NA), ca.SX.sym("cmd", 2), ca.SX.sym("dt")
        th, a = theta_symbol(n), ca.SX.sym("a", 3)
        z, g, m, b = xa[:NZ], xa[GUST], xa[MEAN], xa[BIAS]
        wind = ca.vertcat(m + g[:2], g[2])
        x1 = ca.vertcat(model.step(z, cmd, th, wind, dt), a * g, m, b)
        names = ["xa", "cmd", "dt", "theta", "a"]
        step = ca.Function("fe_step", [xa, cmd, dt, th, a], [x1], names, ["xa1"],
                           {"cse": True})
        jac = ca.Function("fe_jac", [xa, cmd, dt, th, a], [ca.densify(ca.jacobian(x1, xa))],
                          names, ["A"], {"cse": True})
        y = model.output(z, wind, b)
        meas = ca.Function("fe_measure", [xa], [y, ca.densify(ca.jacobian(y, xa))], ["xa"],
                           ["y", "H"], {"cse": True})
        self.ny = int(y.numel())
        self.compiled_ok = False
        self._native = None
        if compile and n:
            try:
                self._native = tuple(native(f, ("-O0",)) for f in (step, jac, meas))
                self.compiled_ok = True
            except CompileError:
                self._native = None
        self._f = (step, jac, meas)
        # fixed buffers and their addresses: the native calls skip every per-call check
        self._in = [np.zeros(NA), np.zeros(2), np.zeros(1), np.zeros(max(n, 1)), np.zeros(3)]
        self._bx, self._bA = np.zeros(NA), np.zeros((NA, NA))
        self._by, self._bH = np.zeros(self.ny), np.zeros((NA, self.ny))
        self._ain = [int(v.ctypes.data) for v in self._in]
        self._ax = [int(self._bx.ctypes.data)]
        self._aA = [int(self._bA.ctypes.data)]
        self._am = [int(self._by.ctypes.data), int(self._bH.ctypes.data)]

    def _load(self, xa: Array, cmd: Array, dt: float, theta: Array, a: Array) -> None:
        self._in[0][:] = xa
        self._in[1][:] = cmd
        self._in[2][0] = dt
        self._in[3][:theta.size] = theta
        self._in[4][:] = a

    def step_np(self, xa: Array, cmd: Array, dt: float, theta: Array, a: Array) -> Array:
        """One step: the next state (22,)."""
        if self._native is not None:
            self._load(xa, cmd, dt, theta, a)
            self._native[0].call_addresses(self._ain, self._ax)
            return self._bx.copy()
        return np.asarray(self._f[0](xa, cmd, dt, theta, a)).ravel()

    def jac_np(self, xa: Array, cmd: Array, dt: float, theta: Array, a: Array) -> Array:
        """``A`` (22, 22) of one step."""
        if self._native is not None:
            self._load(xa, cmd, dt, theta, a)
            self._native[1].call_addresses(self._ain, self._aA)
            return self._bA.T.copy()
        return np.asarray(self._f[1](xa, cmd, dt, theta, a))

    def measure_np(self, xa: Array) -> tuple[Array, Array]:
        """The outputs (13,) and ``H`` (13, 22) at ``xa``."""
        if self._native is not None:
            self._in[0][:] = xa
            self._native[2].call_addresses(self._ain[:1], self._am)
            return self._by.copy(), self._bH.T.copy()
        out = self._f[2](xa)
        return np.asarray(out[0]).ravel(), np.asarray(out[1])
