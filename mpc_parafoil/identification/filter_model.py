r"""The state-space model of the filter-error estimator: the vehicle plus a turbulence state.

The filter's state (23) is ``xa = [z (14) | gust g (4) | mean wind m (2) | gyro bias b (3)]``:
``z`` the identification model's 12 rigid-body states and 2 brake deflections
(:class:`~mpc_parafoil.identification.parametric.ParametricModel`), ``g`` the turbulence states,
``m`` the constant horizontal mean wind north-east (m/s), ``b`` the gyro bias (rad/s). Over a
step ``dt`` the vehicle flies :attr:`ParametricModel.step` in the wind ``[m_N + g_1, m_E + g_2,
g_3 + g_4]`` (north-east-up, held over the step). The turbulence follows the MIL-F-8785C Dryden
filters with the intensities ``sigma_u, sigma_w`` and scale lengths ``L_u, L_w`` of
:func:`~mpc_parafoil.world.turbulence.dryden_parameters` at the logged altitude (clipped to the
low-altitude model's 10-1000 ft) and ``V`` the filter airspeed (m/s), ``T = L / V``:

* horizontal, north and east alike: the first-order filter, as a Gauss-Markov process
  (exact in discrete time, the variance kept on ``sigma_u(h)^2``),

  .. math:: g_{k+1} = a_k g_k + n_k, \quad a_k = e^{-\Delta t / T_u},
            \quad E n_k^2 = \sigma_{u,k+1}^2 - a_k^2 \sigma_{u,k}^2;

* vertical: the second-order filter ``sigma_w sqrt(L_w / (pi V)) (1 + sqrt(3) T s) / (1 + T
  s)^2`` in the states ``xi = (g_3, g_4)`` whose sum is the gust, each of them scaled so that
  ``Var g_3 = sigma_w^2 / 4`` and ``Var g_4 = 3 sigma_w^2 / 4`` in stationarity (uncorrelated),

  .. math:: \dot\xi = \frac1T \begin{pmatrix} 0 & 1/\sqrt3 \\ -\sqrt3 & -2
            \end{pmatrix} \xi + \begin{pmatrix} 0 \\ \sqrt3 / T \end{pmatrix} w,
            \quad E\, w(t) w(s) = \sigma_w^2 T \delta(t - s),

  stepped by Euler (``dt / T`` is below 1e-3 at the log rates).

The horizontal filters are isotropic (the Dryden cross-wind filter is of second order; the
along-wind one, of first, is used on both axes). The mean wind and the bias are random
constants. :class:`RowFunctions` gives the CasADi Functions of one step, of its Jacobian to the
state and of the outputs (with their Jacobian), compiled once per model.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.identification.parametric import NZ, ParametricModel, theta_symbol
from mpc_parafoil.jit import CompileError, native
from mpc_parafoil.world.turbulence import LOW_ALTITUDE_LIMIT, MIN_ALTITUDE, dryden_parameters

__all__ = ["BIAS", "GUST", "MEAN", "NA", "GustModel", "RowFunctions", "gust_model"]

Array = npt.NDArray[np.float64]
NA = NZ + 9
GUST = slice(NZ, NZ + 4)
MEAN = slice(NZ + 4, NZ + 6)
BIAS = slice(NZ + 6, NZ + 9)
_SQ3 = float(np.sqrt(3.0))


@dataclass(frozen=True)
class GustModel:
    """Per log row ``k``, the step ``k -> k + 1`` of the turbulence: ``a[k]`` (6,) the
    horizontal decays (north, east) and the vertical transition matrix row by row, ``q[k]``
    (4,) the process-noise variances of the four gust states (m^2/s^2); ``P0`` (4, 4) the
    stationary covariance at the first row."""

    a: Array
    q: Array
    P0: Array


def gust_model(t: Array, altitude: Array, w20: float, airspeed: float) -> GustModel:
    """The turbulence model of a log (see the module).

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
    su, sw = sigma[:, 0], sigma[:, 2]
    tu, tw = length[:-1, 0] / airspeed, length[:-1, 2] / airspeed
    dt = np.diff(t)
    ah = np.exp(-dt / tu)
    qh = np.maximum(su[1:] ** 2 - ah**2 * su[:-1] ** 2, su[1:] ** 2 * (1.0 - ah**2) * 1e-3)
    r = dt / tw
    a = np.column_stack([ah, ah, np.ones_like(r), r / _SQ3, -_SQ3 * r, 1.0 - 2.0 * r])
    q = np.column_stack([qh, qh, np.zeros_like(r), 3.0 * sw[:-1] ** 2 * r])
    P0 = np.diag([su[0] ** 2, su[0] ** 2, 0.25 * sw[0] ** 2, 0.75 * sw[0] ** 2])
    return GustModel(a=np.ascontiguousarray(a), q=np.ascontiguousarray(q), P0=P0)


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
        th, a = theta_symbol(n), ca.SX.sym("a", 6)
        z, g, m, b = xa[:NZ], xa[GUST], xa[MEAN], xa[BIAS]
        wind = ca.vertcat(m + g[:2], g[2] + g[3])
        xi = ca.vertcat(a[2] * g[2] + a[3] * g[3], a[4] * g[2] + a[5] * g[3])
        g1 = ca.vertcat(a[0] * g[0], a[1] * g[1], xi)
        x1 = ca.vertcat(model.step(z, cmd, th, wind, dt), g1, m, b)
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
        self._in = [np.zeros(NA), np.zeros(2), np.zeros(1), np.zeros(max(n, 1)), np.zeros(6)]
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
