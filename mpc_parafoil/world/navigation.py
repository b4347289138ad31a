"""Navigation: an extended Kalman filter on the vehicle model, with wind and gyro-bias states.

The filter state is ``s = [x (12), wind_N, wind_E, b_p, b_q, b_r]`` (17): the model's own state,
the horizontal wind (north-east, m/s) and the gyro biases (rad/s). The process model is one RK4
step of the same CasADi ``dynamics`` the plant uses, driven by the applied brakes and the wind
states; its Jacobian is CasADi's exact one. The wind is observable because the model knows how
fast the canopy flies through the air while GPS sees the ground velocity.

Measurements (see :mod:`mpc_parafoil.world.sensors`): GPS position and velocity (north-east-up),
AHRS attitude and body rates (rates include the bias), barometric altitude. Each measurement
carries the time it refers to (``t_valid``). A delayed one (GPS, 0.5 s by default) is fused at
its own time: the filter keeps a buffer of its past posteriors, inputs and applied measurements,
rewinds to ``t_valid``, applies it, and replays the later steps (buffer and replay). Innovations
beyond a chi-square gate are rejected and counted. Without GPS the filter dead-reckons on the
model and the AHRS and its position covariance grows.

:class:`PerfectNavigation` has the same interface and returns the true state, so that studies
can separate control error from estimation error.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Protocol

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite, short_repr
from mpc_parafoil.errors import SensorError
from mpc_parafoil.jit import CompileError, compiled
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.integrators import rk4_step
from mpc_parafoil.world.measurements import MEASUREMENT_KINDS, measurement_model, wrap_angle

__all__ = [
    "FILTER_STATES",
    "Estimate",
    "ExtendedKalmanFilter",
    "NavConfig",
    "Navigation",
    "PerfectNavigation",
]

Array = npt.NDArray[np.float64]

FILTER_STATES: tuple[str, ...] = (
    "pN", "pE", "pU", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
    "wind_N", "wind_E", "bias_p", "bias_q", "bias_r",
)
NS = len(FILTER_STATES)
_ANGLE_ROWS = {"ahrs_attitude": (0, 1, 2)}


@dataclass(frozen=True)
class NavConfig:
    """Tuning of the extended Kalman filter (all 1-sigma, SI units).

    Attributes
    ----------
    dt : float
        Filter step, s (the rate at which ``step`` is called).
    accel_noise : float
        Process noise on the body accelerations (turbulence, model error), m/s^2/sqrt(Hz).
    angular_accel_noise : float
        Process noise on the body angular accelerations, rad/s^2/sqrt(Hz).
    kinematic_noise : float
        Small process noise on positions (m/sqrt(s)) and angles (rad/sqrt(s)) for conditioning.
    wind_random_walk : float
        Horizontal wind random walk, m/s/sqrt(s).
    bias_random_walk : float
        Gyro bias random walk, rad/s/sqrt(s).
    sigma0_position, sigma0_attitude, sigma0_velocity : float
        See below.
    sigma0_rates, sigma0_wind, sigma0_bias : float
        Initial standard deviations, m, rad, m/s, rad/s, m/s, rad/s. The defaults assume the
        release state is known from the aircraft and the first AHRS sample; much larger initial
        attitude, velocity or rate errors excite the fast roll-yaw mode nonlinearly and leave the
        filter overconfident for the first tens of seconds.
    max_substep : float
        Longest RK4 sub-step of the prediction, s (10 ms is accurate for warg-2006, whose fastest
        mode has a 63 ms time constant, and stable for the seed's inertia and its 9 ms yaw mode).
    buffer_s : float
        Length of the replay buffer, s (must exceed the GPS latency).
    gate_probability : float
        Innovations with a chi-square value beyond this quantile are rejected.
    """

    dt: float = 0.05
    accel_noise: float = 1.0
    angular_accel_noise: float = 0.5
    kinematic_noise: float = 1e-3
    wind_random_walk: float = 0.05
    bias_random_walk: float = 1e-4
    sigma0_position: float = 3.0
    sigma0_attitude: float = math.radians(1.0)
    sigma0_velocity: float = 0.3
    sigma0_rates: float = math.radians(0.5)
    sigma0_wind: float = 3.0
    sigma0_bias: float = math.radians(0.2)
    max_substep: float = 0.01
    buffer_s: float = 1.5
    gate_probability: float = 0.9999

    def __post_init__(self) -> None:
        for name in ("dt", "accel_noise", "angular_accel_noise", "kinematic_noise",
                     "wind_random_walk", "bias_random_walk", "sigma0_position",
                     "sigma0_attitude", "sigma0_velocity", "sigma0_rates", "sigma0_wind",
                     "sigma0_bias", "max_substep", "buffer_s"):
            value = getattr(self, name)
            if not (is_finite(value) and value > 0.0):
                raise SensorError(f"NavConfig.{name}: expected a positive finite number, "
                                  f"got {short_repr(value)}")
        if not (is_finite(self.gate_probability) and 0.5 < self.gate_probability < 1.0):
            raise SensorError(f"NavConfig.gate_probability: expected a value in (0.5, 1), "
                              f"got {short_repr(self.gate_probability)}")

    def initial_covariance(self) -> Array:
        """Diagonal initial covariance of the 17 filter states."""
        s = np.concatenate([
            np.full(3, self.sigma0_position), np.full(3, self.sigma0_attitude),
            np.full(3, self.sigma0_velocity), np.full(3, self.sigma0_rates),
            np.full(2, self.sigma0_wind), np.full(3, self.sigma0_bias),
        ])
        return np.diag(s**2)

    def process_noise(self) -> Array:
        """Discrete process noise covariance of one step (white accelerations over ``dt``)."""
        q = np.concatenate([
            np.full(6, self.kinematic_noise**2), np.full(3, self.accel_noise**2),
            np.full(3, self.angular_accel_noise**2), np.full(2, self.wind_random_walk**2),
            np.full(3, self.bias_random_walk**2),
        ])
        return np.diag(q * self.dt)


@dataclass(frozen=True)
class Estimate:
    """The navigation output at one time.

    Attributes
    ----------
    t : float
        Time, s.
    x : (12,) array
        Estimated model state.
    wind : (3,) array
        Estimated wind, north-east-up, m/s (vertical component zero).
    gyro_bias : (3,) array
        Estimated gyro bias, rad/s.
    covariance : (17, 17) array
        Covariance of ``[x, wind_N, wind_E, gyro_bias]``.
    gps_rejected, gps_fused : int
        Counters since the start.
    """

    t: float
    x: Array
    wind: Array
    gyro_bias: Array
    covariance: Array
    gps_rejected: int = 0
    gps_fused: int = 0

    @property
    def std(self) -> Array:
        """1-sigma of the 17 filter states."""
        return np.sqrt(np.clip(np.diag(self.covariance), 0.0, None))

    def nees(self, x_true: npt.ArrayLike, wind_true: npt.ArrayLike,
             bias_true: npt.ArrayLike) -> float:
        """Normalised estimation error squared of the 17 states against the truth."""
        truth = np.concatenate([np.asarray(x_true, float), np.asarray(wind_true, float)[:2],
                                np.asarray(bias_true, float)])
        est = np.concatenate([self.x, self.wind[:2], self.gyro_bias])
        err = truth - est
        err[3:6] = wrap_angle(err[3:6])
        return float(err @ np.linalg.solve(self.covariance, err))


class Navigation(Protocol):
    """What a closed loop needs from a navigation system."""

    def step(self, t: float, u: npt.ArrayLike, measurements: list[Any],
             truth: tuple[Array, Array] | None = None) -> Estimate:
        """Advance to ``t`` with the input applied since the last call and new measurements."""
        ...


class PerfectNavigation:
    """Returns the true state and wind: control error without estimation error."""

    def step(self, t: float, u: npt.ArrayLike, measurements: list[Any],
             truth: tuple[Array, Array] | None = None) -> Estimate:
        """Return the truth ``(x, wind)``, which must be given.

        Parameters
        ----------
        t : float
            Time, s.
        u : (2,) array
            Ignored.
        measurements : list
            Ignored.
        truth : tuple of arrays
            True state (12,) and wind (3,) NEU.
        """
        if truth is None:
            raise SensorError("PerfectNavigation.step: expected truth=(x, wind), got None")
        x, wind = (np.asarray(v, dtype=float) for v in truth)
        return Estimate(t=float(t), x=x.copy(), wind=wind.copy(), gyro_bias=np.zeros(3),
                        covariance=np.diag(np.full(NS, 1e-12)))


EKF_FLAGS: tuple[str, ...] = ("-O1",)
"""Compiler flags of the EKF's prediction: ``-O1`` compiles the generated Jacobian 1.6-2.7 x
faster than ``-O2`` and calls it within 10 % as fast (``bench/ekf_compile.py``)."""


def _filter_functions(
    model: ParafoilModel, config: NavConfig
) -> tuple[ca.Function, dict[str, ca.Function]]:
    """Prediction step with its Jacobian (compiled when a C compiler is there) and the
    measurement functions ``h(s) -> (y, H)``, the latter from the sensors' own models.

    The prediction is one RK4 sub-step with its Jacobian (an SX Function) called ``substeps``
    times, the Jacobians chained (``F = J_n ... J_1``): the same derivative as differentiating
    the whole step at once, equal to rounding, with a C source of 0.4 MB instead of 2.6 MB.
    Built at ``-O1``: about 5 s of gcc on the development machine instead of the monolithic
    step's 20 minutes at ``-O2`` (loaded machine), and a faster call (``bench/ekf_compile.py``).
    """
    s = ca.SX.sym("s", NS)
    u = ca.SX.sym("u", model.nu)
    wind = ca.vertcat(s[12], s[13], 0)
    substeps = max(1, math.ceil(config.dt / config.max_substep - 1e-9))
    x_sub = rk4_step(model)(s[:12], u, wind, config.dt / substeps)
    s_sub = ca.vertcat(x_sub, s[12:])
    sub = ca.Function("ekf_substep", [s, u], [s_sub, ca.jacobian(s_sub, s)],
                      ["s", "u"], ["s_next", "F"])
    s_mx, u_mx = ca.MX.sym("s", NS), ca.MX.sym("u", model.nu)
    s_next, jac = s_mx, ca.MX.eye(NS)
    for _ in range(substeps):
        s_next, j_sub = sub(s_next, u_mx)
        jac = ca.mtimes(j_sub, jac)
    predict = ca.Function("ekf_predict", [s_mx, u_mx], [s_next, jac], ["s", "u"],
                          ["s_next", "F"])
    try:
        predict = compiled(predict, EKF_FLAGS, what="the EKF")
    except CompileError:
        pass  # CasADi's virtual machine: same numbers, slower
    h_funcs = {}
    for kind in MEASUREMENT_KINDS:
        expr = measurement_model(kind, s[:12])
        if kind == "ahrs_rates":
            expr = expr + s[14:17]  # the gyro bias is a filter state
        h_funcs[kind] = ca.Function(f"h_{kind}", [s], [expr, ca.jacobian(expr, s)],
                                    ["s"], ["y", "H"])
    return predict, h_funcs


# built Functions per (model, step): building and compiling them takes ~0.3 s
_FUNCTION_CACHE: dict[tuple[int, float, float], tuple[Any, ca.Function,
                                                      dict[str, ca.Function]]] = {}


@dataclass
class _Record:
    t: float
    s: Array
    P: Array
    u: Array
    measurements: list[Any] = field(default_factory=list)


class ExtendedKalmanFilter:
    """EKF on the vehicle model with delayed-measurement replay (see the module docstring).

    Parameters
    ----------
    model : ParafoilModel
        The model used for prediction (normally the one the controllers are designed on).
    x0 : (12,) array
        Initial state estimate (e.g. the release state reported by the aircraft).
    config : NavConfig, optional
        Filter tuning.
    wind0 : (2,) array
        Initial horizontal wind estimate, north-east, m/s.
    t0 : float
        Time of ``x0``, s.
    """

    def __init__(
        self,
        model: ParafoilModel,
        x0: npt.ArrayLike,
        config: NavConfig | None = None,
        wind0: npt.ArrayLike = (0.0, 0.0),
        t0: float = 0.0,
    ) -> None:
        self.model = model
        self.config = config or NavConfig()
        x0_ = np.asarray(x0, dtype=float).ravel()
        w0 = np.asarray(wind0, dtype=float).ravel()
        if x0_.size != model.nx or not np.all(np.isfinite(x0_)):
            raise SensorError(f"x0: expected {model.nx} finite values, got {x0_.tolist()}")
        if w0.size != 2 or not np.all(np.isfinite(w0)):
            raise SensorError(f"wind0: expected 2 finite values (north, east), got {w0.tolist()}")
        self._build()
        s0 = np.concatenate([x0_, w0, np.zeros(3)])
        self._Q = self.config.process_noise()
        import scipy.stats  # deferred: 0.5 s of import, needed only by a running filter

        self._gate = {n: float(scipy.stats.chi2.ppf(self.config.gate_probability, df=n))
                      for n in range(1, 4)}
        self._history: deque[_Record] = deque(
            maxlen=max(2, math.ceil(self.config.buffer_s / self.config.dt) + 2)
        )
        self._history.append(_Record(float(t0), s0, self.config.initial_covariance(),
                                     np.zeros(model.nu)))
        self.gps_rejected = 0
        self.gps_fused = 0
        self.stale_dropped = 0

    # ------------------------------------------------------------------ symbolic parts
    def _build(self) -> None:
        key = (id(self.model.dynamics), self.config.dt, self.config.max_substep)
        cached = _FUNCTION_CACHE.get(key)
        if cached is None or cached[0] is not self.model.dynamics:
            cached = (self.model.dynamics, *_filter_functions(self.model, self.config))
            if len(_FUNCTION_CACHE) >= 8:
                _FUNCTION_CACHE.pop(next(iter(_FUNCTION_CACHE)))
            _FUNCTION_CACHE[key] = cached
        _, self._predict, self._h = cached

    # ------------------------------------------------------------------ filter mechanics
    def _propagate(self, rec: _Record, u: Array, t_new: float) -> _Record:
        s_next, F = (np.asarray(v, dtype=float) for v in self._predict(rec.s, u))
        P = F @ rec.P @ F.T + self._Q
        return _Record(t_new, s_next.ravel(), 0.5 * (P + P.T), u.copy())

    def _update(self, rec: _Record, meas: Any, new: bool = False) -> bool:
        """Fuse one measurement into ``rec``; ``new`` counts it (replays do not)."""
        fn = self._h.get(meas.kind)
        if fn is None:
            raise SensorError(f"measurement kind: expected one of {sorted(self._h)}, "
                              f"got {meas.kind!r}")
        y, H = (np.asarray(v, dtype=float) for v in fn(rec.s))
        z = np.asarray(meas.value, dtype=float).ravel()
        sig = np.broadcast_to(np.asarray(meas.sigma, dtype=float).ravel(), z.shape)
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(sig))):
            raise SensorError(f"{meas.kind}: expected finite value and sigma, got {z.tolist()}")
        innov = z - y.ravel()
        if meas.kind in _ANGLE_ROWS:
            innov = wrap_angle(innov)
        R = np.diag(np.maximum(sig, 1e-9) ** 2)
        S = H @ rec.P @ H.T + R
        d2 = float(innov @ np.linalg.solve(S, innov))
        if d2 > self._gate[z.size]:
            if new and meas.kind.startswith("gps"):
                self.gps_rejected += 1
            return False
        K = rec.P @ H.T @ np.linalg.inv(S)
        rec.s = rec.s + K @ innov
        IKH = np.eye(NS) - K @ H
        rec.P = IKH @ rec.P @ IKH.T + K @ R @ K.T  # Joseph form
        if new and meas.kind.startswith("gps"):
            self.gps_fused += 1
        return True

    def _insert_delayed(self, group: list[Any]) -> None:
        """Fuse measurements valid at one past time: rewind, update, replay."""
        hist = self._history
        times = np.array([r.t for r in hist])
        t_valid = group[0].t_valid
        j = int(np.argmin(np.abs(times - t_valid)))
        if abs(times[j] - t_valid) > 0.5 * self.config.dt + 1e-9:
            self.stale_dropped += len(group)  # older than the buffer
            return
        records = list(hist)
        if j == 0:
            base = records[0]
            for meas in group:
                base.measurements.append(meas)
                self._update(base, meas, new=True)
            start = 1
        else:
            # the posterior at step j is rebuilt from step j - 1 with all its measurements
            prev = records[j - 1]
            rec = self._propagate(prev, records[j].u, records[j].t)
            rec.measurements = [*records[j].measurements, *group]
            for m in rec.measurements:
                self._update(rec, m, new=any(m is g for g in group))
            records[j] = rec
            start = j + 1
        for k in range(start, len(records)):
            rec = self._propagate(records[k - 1], records[k].u, records[k].t)
            rec.measurements = records[k].measurements
            for m in rec.measurements:
                self._update(rec, m)
            records[k] = rec
        hist.clear()
        hist.extend(records)

    # ------------------------------------------------------------------ public
    @property
    def t(self) -> float:
        """Time of the current estimate, s."""
        return self._history[-1].t

    def step(self, t: float, u: npt.ArrayLike, measurements: list[Any],
             truth: tuple[Array, Array] | None = None) -> Estimate:
        """Predict to ``t`` with the input ``u`` held since the last step, then fuse measurements.

        Parameters
        ----------
        t : float
            New time, s; must be the previous time plus ``config.dt``.
        u : (2,) array
            Brake inputs applied over the last step.
        measurements : list of Measurement
            Measurements delivered since the last step; delayed ones are fused at their
            ``t_valid`` by replay.
        truth : optional
            Ignored (the interface of :class:`PerfectNavigation`).
        """
        u_ = np.asarray(u, dtype=float).ravel()
        if u_.size != self.model.nu or not np.all(np.isfinite(u_)):
            raise SensorError(f"u: expected {self.model.nu} finite values, got {u_.tolist()}")
        last = self._history[-1]
        if not abs((t - last.t) - self.config.dt) <= 1e-6:
            raise SensorError(f"t: expected {last.t + self.config.dt:.6f} s (one filter step "
                              f"of {self.config.dt} s after the last), got {t}")
        rec = self._propagate(last, u_, float(t))
        self._history.append(rec)
        delayed = []
        for m in measurements:
            if m.t_valid >= t - 0.5 * self.config.dt:
                rec.measurements.append(m)
                self._update(rec, m, new=True)
            else:
                delayed.append(m)
        by_time: dict[float, list[Any]] = {}
        for m in delayed:
            by_time.setdefault(round(m.t_valid / self.config.dt), []).append(m)
        for key in sorted(by_time):
            self._insert_delayed(by_time[key])
        return self.estimate()

    def estimate(self) -> Estimate:
        """The current estimate."""
        rec = self._history[-1]
        return Estimate(
            t=rec.t, x=rec.s[:12].copy(), wind=np.array([rec.s[12], rec.s[13], 0.0]),
            gyro_bias=rec.s[14:17].copy(), covariance=rec.P.copy(),
            gps_rejected=self.gps_rejected, gps_fused=self.gps_fused,
        )
