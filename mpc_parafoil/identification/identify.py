"""``identify``: parameters, their uncertainty and the fit, from flight logs.

See :mod:`mpc_parafoil.identification.estimator` for the method and ``docs/identification.md``
for how to read the result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite, is_integer
from mpc_parafoil.errors import IdentificationError
from mpc_parafoil.identification.estimator import (
    Evaluation,
    GaussNewtonState,
    Problem,
    apply_step,
    check_logs,
    evaluate,
    gauss_newton_step,
    noise_levels,
)
from mpc_parafoil.identification.filter_error import FilterProblem, solve, whiteness
from mpc_parafoil.identification.filter_model import BIAS, MEAN
from mpc_parafoil.identification.logfile import FlightLogData
from mpc_parafoil.identification.parametric import CHANNELS, ParametricModel
from mpc_parafoil.identification.params import Parameter, resolve_parameters
from mpc_parafoil.identification.shooting import SegmentRunner
from mpc_parafoil.model.vehicle import Vehicle
from mpc_parafoil.world.turbulence import LEVELS

__all__ = ["IdentificationResult", "IdentifySettings", "ParameterEstimate", "identify",
           "resimulate"]

Array = npt.NDArray[np.float64]
#: Relative standard deviation above which a parameter is reported as not excited.
POORLY_DETERMINED = 0.5
#: Correlation magnitude above which a pair is reported as not separable.
HIGH_CORRELATION = 0.95
WIND_MODELS: tuple[str, ...] = ("constant", "segment", "none")
METHODS: tuple[str, ...] = ("output-error", "filter-error")
TURBULENCE_LEVELS: tuple[str, ...] = ("light", "moderate", "severe")


@dataclass(frozen=True)
class IdentifySettings:
    """Settings of :func:`identify`.

    Attributes
    ----------
    segment_s : float
        Length of the shooting segments, s (> 0).
    wind : {"constant", "segment", "none"}
        Estimate a constant horizontal wind per log; a constant 3-D wind per shooting segment
        (for turbulent air: it follows the slow part of the turbulence); or assume still air.
    max_iterations : int
        Gauss-Newton iterations at most (>= 1).
    tolerance : float
        Stop when every step is below this fraction of its standard deviation and the defects
        are closed (> 0).
    formulation : str
        Model formulation (``rigid6``).
    compile : bool
        Compile the segment Functions to native code (when a C compiler is present).
    method : {"output-error", "filter-error"}
        Output error by multiple shooting (:mod:`~.estimator`), or filter error: the
        innovations' likelihood of an extended Kalman filter with the turbulence as process
        noise (:mod:`~.filter_error`; ``segment_s`` and ``wind`` do not apply: the filter
        estimates a constant horizontal mean wind and the gust).
    turbulence : {"light", "moderate", "severe"}
        MIL-F-8785C level of the filter's Dryden gust model (W20 = 15, 30, 45 kt).
    turbulence_airspeed : float or None
        Airspeed ``V`` of the gust model's time constants ``L / V``, m/s (> 0); ``None`` takes
        each log's first-row ground speed.
    estimate_turbulence : bool
        Filter error: also estimate factors on the horizontal and vertical gust intensities
        (by the same likelihood); otherwise they are the ``turbulence`` level's.
    """

    segment_s: float = 5.0
    wind: Literal["constant", "segment", "none"] = "constant"
    max_iterations: int = 30
    tolerance: float = 1e-2
    formulation: str = "rigid6"
    compile: bool = True
    method: Literal["output-error", "filter-error"] = "output-error"
    turbulence: Literal["light", "moderate", "severe"] = "light"
    turbulence_airspeed: float | None = None
    estimate_turbulence: bool = False

    def __post_init__(self) -> None:
        if not (is_finite(self.segment_s) and self.segment_s > 0.0):
            raise IdentificationError(f"segment_s: expected a positive length in s, got "
                                      f"{self.segment_s!r}")
        if self.wind not in WIND_MODELS:
            raise IdentificationError(f"wind: expected one of {', '.join(WIND_MODELS)}, got "
                                      f"{self.wind!r}")
        if not (is_integer(self.max_iterations) and self.max_iterations >= 1):
            raise IdentificationError(f"max_iterations: expected an integer >= 1, got "
                                      f"{self.max_iterations!r}")
        if not (is_finite(self.tolerance) and self.tolerance > 0.0):
            raise IdentificationError(f"tolerance: expected a positive number, got "
                                      f"{self.tolerance!r}")
        if self.method not in METHODS:
            raise IdentificationError(f"method: expected one of {', '.join(METHODS)}, got "
                                      f"{self.method!r}")
        if self.turbulence not in TURBULENCE_LEVELS:
            raise IdentificationError(f"turbulence: expected one of "
                                      f"{', '.join(TURBULENCE_LEVELS)}, got {self.turbulence!r}")
        v = self.turbulence_airspeed
        if v is not None and not (is_finite(v) and v > 0.0):
            raise IdentificationError(f"turbulence_airspeed: expected a positive speed in m/s "
                                      f"or None, got {v!r}")


@dataclass(frozen=True)
class ParameterEstimate:
    """One estimated parameter: value, 1-sigma, the starting value and the schema bounds."""

    name: str
    value: float
    std: float
    initial: float
    unit: str
    std_corrected: float = math.nan


@dataclass(frozen=True)
class IdentificationResult:
    """What :func:`identify` found.

    Attributes
    ----------
    estimates : tuple of ParameterEstimate
        Per parameter: estimate, standard deviation from the information matrix, initial value.
    params : tuple of Parameter
        The parameters, in order.
    covariance, correlation : (np, np) array
        Parameter covariance (information-matrix bound) and correlation matrix.
    condition_number : float
        Of the parameter information matrix scaled to unit diagonal (1 = orthogonal
        directions; large = some combination is barely determined).
    wind : (n_logs, 3) array
        Estimated wind per log, NEU m/s (the constant wind; with ``wind="segment"`` the mean
        over the log's segments).
    wind_segments : (n_segments, 3) array
        The wind of every shooting segment, NEU m/s.
    bias : (n_logs, 3) array
        Estimated gyro bias per log, rad/s.
    sigma : (13,) array
        Residual noise level of each channel (:data:`CHANNELS`), SI units.
    rms : dict
        Per log and channel, RMS of the output error.
    samples : int
        Number of measured values fitted.
    iterations : int
        Gauss-Newton iterations taken.
    status : str
        ``"converged"`` or ``"max_iterations"`` or ``"stalled"``.
    warnings : tuple of str
        Parameters the logs do not excite, pairs that cannot be told apart.
    vehicle : Vehicle
        The base vehicle with the estimates.
    method : str
        ``"output-error"`` or ``"filter-error"`` (then ``wind`` is the filter's final mean wind,
        ``wind_segments`` the same per log, ``rms`` that of the innovations, ``std_corrected``
        equal to ``std``, and ``trace`` holds the one-step predictions and the whiteness).
    """

    estimates: tuple[ParameterEstimate, ...]
    params: tuple[Parameter, ...]
    covariance: Array
    correlation: Array
    condition_number: float
    wind: Array
    wind_segments: Array
    bias: Array
    sigma: Array
    rms: dict[str, dict[str, float]]
    samples: int
    iterations: int
    status: str
    warnings: tuple[str, ...]
    vehicle: Vehicle
    solve_time: float
    log_names: tuple[str, ...]
    trace: dict[str, Any] = field(default_factory=dict)
    method: str = "output-error"

    @property
    def rms_all(self) -> dict[str, float]:
        """RMS output error per channel over every log (SI units)."""
        return dict(self.trace.get("rms_all", {}))

    def estimate(self, name: str) -> ParameterEstimate:
        """The estimate of one parameter by name."""
        for e in self.estimates:
            if e.name == name:
                return e
        raise IdentificationError(f"estimate: expected one of "
                                  f"{[e.name for e in self.estimates]}, got {name!r}")

    def to_json(self) -> dict[str, Any]:
        """The ``--json`` object of the CLI (without the validation part)."""
        return {
            "estimates": {e.name: {"value": e.value, "std": e.std, "initial": e.initial,
                                   "std_corrected": e.std_corrected, "unit": e.unit}
                          for e in self.estimates},
            "wind": self.wind[0].tolist() if len(self.wind) else [0.0, 0.0, 0.0],
            "wind_per_log": {n: w.tolist() for n, w in zip(self.log_names, self.wind,
                                                             strict=True)},
            "gyro_bias_per_log": {n: b.tolist() for n, b in zip(self.log_names, self.bias,
                                                                  strict=True)},
            "correlation": self.correlation.tolist(),
            "condition_number": self.condition_number,
            "fit": {"rms": self.rms_all, "rms_per_log": self.rms, "samples": self.samples,
                    "sigma": dict(zip(CHANNELS, self.sigma.tolist(), strict=True))},
            "iterations": self.iterations,
            "status": self.status,
            "warnings": list(self.warnings),
            "solve_time_s": self.solve_time,
            "method": self.method,
            **({"innovation_whiteness": self.trace["whiteness"],
                "turbulence_scale": self.trace["turbulence_scale"]}
               if "whiteness" in self.trace else {}),
        }


def _rms(problem: Problem, ev: Evaluation) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for i, log in enumerate(problem.logs):
        rs = [r for r, seg in zip(ev.residual, problem.segments, strict=True) if seg.log == i]
        r = np.vstack(rs)
        vals = {}
        for j, c in enumerate(CHANNELS):
            col = r[:, j][np.isfinite(r[:, j])]
            if col.size:
                vals[c] = float(np.sqrt(np.mean(col**2)))
        out[log.name] = vals
    return out


def _rms_all(ev: Evaluation) -> dict[str, float]:
    r = np.vstack(ev.residual)
    return {c: float(np.sqrt(np.mean(r[np.isfinite(r[:, j]), j] ** 2)))
            for j, c in enumerate(CHANNELS) if np.isfinite(r[:, j]).any()}


def _iterate(problem: Problem, st: GaussNewtonState, settings: IdentifySettings,
             history: list[float]) -> tuple[GaussNewtonState, Evaluation, int, str]:
    floor = 1e-6 * np.ones(len(CHANNELS))
    mu = 1e-4
    status = "max_iterations"
    ev = evaluate(problem, st, True)
    history.append(ev.cost)
    it = 0
    for it in range(1, settings.max_iterations + 1):  # noqa: B007
        assert ev.G is not None and ev.e is not None
        rho = 10.0 * math.sqrt(max(ev.e.size, 1))
        merit0 = ev.cost + rho * ev.defect_norm
        dp = gauss_newton_step(ev.G, ev.e, mu)
        accepted = False
        alpha = 1.0
        for _ in range(8):
            trial = apply_step(problem, st, ev, dp, alpha)
            tv = evaluate(problem, trial, False)
            if np.isfinite(tv.cost) and tv.cost + rho * tv.defect_norm < merit0:
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            mu *= 10.0
            if mu > 1e6:
                status = "stalled"
                break
            continue
        mu = max(mu / 3.0, 1e-8)
        # step size against the uncertainty of each reduced unknown
        H = ev.G.T @ ev.G
        try:
            std = np.sqrt(np.abs(np.diag(np.linalg.pinv(H))))
        except np.linalg.LinAlgError:
            std = np.full(len(dp), np.inf)
        small = bool(np.all(np.abs(alpha * dp) <= settings.tolerance * np.maximum(std, 1e-300)))
        flat = merit0 - (tv.cost + rho * tv.defect_norm) <= 1e-6 * merit0
        st = trial
        st.sigma = noise_levels(tv, floor)
        ev = evaluate(problem, st, True)
        history.append(ev.cost)
        if small or flat:
            status = "converged"
            break
    return st, ev, it, status


def _inverse(H: Array) -> Array:
    """Inverse of an information matrix; unknowns without any information get infinite variance."""
    d = np.sqrt(np.maximum(np.diag(H), 0.0))
    live = d > 1e-10 * max(float(d.max()), 1e-300)
    out = np.zeros_like(H)
    sub = np.ix_(live, live)
    out[sub] = np.linalg.pinv(H[sub])
    out[~live, ~live] = np.inf
    return out


def _covariance(problem: Problem, ev: Evaluation) -> tuple[Array, Array]:
    """Parameter covariance and the one inflated by the residuals' autocorrelation."""
    assert ev.G is not None
    n = problem.model.n_params
    H = ev.G.T @ ev.G
    cov = _inverse(H)[:n, :n]
    # per channel, the factor 1 + 2 sum rho_k of the residual autocorrelation (Bartlett window)
    # inflates that channel's share of the information
    r = np.vstack(ev.residual)
    factors = np.ones(len(CHANNELS))
    for j in range(len(CHANNELS)):
        col = r[:, j]
        ok = np.isfinite(col)
        if ok.sum() < 20:
            continue
        x = col[ok] - np.mean(col[ok])
        var = float(np.dot(x, x))
        if var == 0.0:
            continue
        lags = min(200, x.size // 4)
        acf = np.array([np.dot(x[:-k], x[k:]) / var for k in range(1, lags)])
        stop = np.argmax(acf < 0.0) if np.any(acf < 0.0) else len(acf)
        factors[j] = max(1.0, 1.0 + 2.0 * float(np.sum(acf[:stop] * (1 - np.arange(1, stop + 1)
                                                                      / lags))))
    return cov, factors


def identify(logs: Sequence[FlightLogData], vehicle: Vehicle, params: Sequence[str | Parameter],
             settings: IdentifySettings | None = None) -> IdentificationResult:
    """Estimate vehicle parameters from flight logs by output error (see the module).

    Parameters
    ----------
    logs : sequence of FlightLogData
        The fit logs (:func:`~mpc_parafoil.identification.logfile.read_log`).
    vehicle : Vehicle
        Base vehicle: initial guess of the parameters and every parameter not estimated.
    params : sequence of str or Parameter
        What to estimate (names as in
        :func:`~mpc_parafoil.identification.params.resolve_parameters`).
    settings : IdentifySettings, optional
        Segment length, wind model, iterations.

    Returns
    -------
    IdentificationResult

    Raises
    ------
    IdentificationError
        For unknown parameter names or unusable logs.
    """
    s = settings or IdentifySettings()
    t0 = time.perf_counter()
    check_logs(logs)
    if len(params) == 0:  # only the states, wind and bias: e.g. a validation log's wind
        plist: tuple[Parameter, ...] = ()
    elif all(isinstance(p, Parameter) for p in params):
        plist = tuple(params)  # type: ignore[arg-type]
    else:
        plist = resolve_parameters([str(p) for p in params], vehicle)
    model = ParametricModel(vehicle, plist, s.formulation)
    if s.method == "filter-error":
        return _identify_filter(logs, model, s, t0)
    runner = SegmentRunner(model, compile=s.compile)
    problem = Problem(logs, model, runner, s.segment_s, s.wind)
    st = problem.initial_state(model.theta0)
    st.sigma = noise_levels(evaluate(problem, st, False), 1e-6 * np.ones(len(CHANNELS)))
    history: list[float] = []
    st, ev, iterations, status = _iterate(problem, st, s, history)
    result = _result(problem, st, ev, iterations, status, time.perf_counter() - t0)
    result.trace["cost_history"] = history
    return result


def _statistics(model: ParametricModel, theta: Array, cov: Array,
                cov_c: Array) -> tuple[Array, Array, Array, float, list[str]]:
    """Standard deviations (plain, corrected), correlations, the condition number and the
    warnings of an estimate ``theta`` with covariances ``cov`` and ``cov_c``."""
    n = model.n_params
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    std_c = np.sqrt(np.maximum(np.diag(cov_c), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = np.where(np.isfinite(cov), cov, 0.0) / np.outer(std, std)
        np.fill_diagonal(corr, 1.0)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    live = np.isfinite(np.diag(cov))
    if n and live.all():
        eig = np.linalg.eigvalsh(corr)  # the information matrix scaled to unit diagonal
        cond = float(eig.max() / eig.min()) if eig.min() > 0 else math.inf
    else:
        cond = math.inf
    warnings = []
    for i, p in enumerate(model.params):
        scale = max(abs(theta[i]), abs(model.theta0[i]), 1e-3)
        if not std_c[i] <= POORLY_DETERMINED * scale:
            warnings.append(f"{p.name}: not excited by the logs (std {std_c[i]:.3g} {p.unit} "
                            f"against a value of {theta[i]:.3g}); it stays near its initial "
                            f"value {model.theta0[i]:.4g}")
        for j in range(i):
            if abs(corr[i, j]) > HIGH_CORRELATION:
                warnings.append(f"{model.params[j].name} and {p.name}: correlation "
                                f"{corr[i, j]:+.3f}, the logs do not tell them apart")
    return std, std_c, corr, cond, warnings


def _result(problem: Problem, st: GaussNewtonState, ev: Evaluation, iterations: int,
            status: str, elapsed: float) -> IdentificationResult:
    model = problem.model
    n = model.n_params
    cov, factors = _covariance(problem, ev)
    assert ev.G is not None
    # the corrected covariance: each channel's rows weighted down by its factor
    rows_ch = np.concatenate([np.nonzero(np.isfinite(r))[1] for r in ev.residual])
    Gc = ev.G / np.sqrt(factors[rows_ch])[:, None]
    cov_c = _inverse(Gc.T @ Gc)[:n, :n]
    std, std_c, corr, cond, warnings = _statistics(model, st.theta, cov, cov_c)
    estimates = tuple(ParameterEstimate(p.name, float(st.theta[i]), float(std[i]),
                                        float(model.theta0[i]), p.unit, float(std_c[i]))
                      for i, p in enumerate(model.params))
    samples = int(sum(np.isfinite(r).sum() for r in ev.residual))
    return IdentificationResult(
        estimates=estimates, params=model.params, covariance=cov, correlation=corr,
        condition_number=cond, wind=np.array([st.wind[[k for k, seg in
                                                        enumerate(problem.segments)
                                                        if seg.log == i]].mean(axis=0)
                                              for i in range(len(problem.logs))]),
        wind_segments=st.wind, bias=st.bias, sigma=st.sigma,
        rms=_rms(problem, ev), samples=samples, iterations=iterations, status=status,
        warnings=tuple(warnings), vehicle=model.vehicle_at(st.theta), solve_time=elapsed,
        log_names=tuple(log.name for log in problem.logs),
        trace={"compiled": problem.runner.compiled_ok, "segments": len(problem.segments),
               "correlation_factors": dict(zip(CHANNELS, factors.tolist(), strict=True)),
               "states": st, "evaluation": ev, "problem": problem,
               "rms_all": _rms_all(ev)})


def _identify_filter(logs: Sequence[FlightLogData], model: ParametricModel,
                     s: IdentifySettings, t0: float) -> IdentificationResult:
    """:func:`identify` by filter error (:mod:`~.filter_error`)."""
    if model.n_params == 0:
        raise IdentificationError("method filter-error: expected at least one parameter, got "
                                  "none")
    problem = FilterProblem.build(logs, model, LEVELS[s.turbulence], s.turbulence_airspeed,
                                  s.compile, s.estimate_turbulence)
    sol = solve(problem, model.theta0, s.max_iterations, s.tolerance)
    fp = sol.last
    std, std_c, corr, cond, warnings = _statistics(model, sol.theta, sol.covariance,
                                                   sol.covariance)
    estimates = tuple(ParameterEstimate(p.name, float(sol.theta[i]), float(std[i]),
                                        float(model.theta0[i]), p.unit, float(std_c[i]))
                      for i, p in enumerate(model.params))
    wind = np.array([[x[MEAN][0], x[MEAN][1], 0.0] for x in fp.final])
    rms = {}
    for log, e in zip(logs, fp.innovations, strict=True):
        rms[log.name] = {c: float(np.sqrt(np.nanmean(e[:, j] ** 2)))
                         for j, c in enumerate(CHANNELS) if np.isfinite(e[:, j]).any()}
    e_all = np.vstack(fp.innovations)
    rms_all = {c: float(np.sqrt(np.nanmean(e_all[:, j] ** 2)))
               for j, c in enumerate(CHANNELS) if np.isfinite(e_all[:, j]).any()}
    white = whiteness(fp.normalized)
    return IdentificationResult(
        estimates=estimates, params=model.params, covariance=sol.covariance, correlation=corr,
        condition_number=cond, wind=wind, wind_segments=wind.copy(),
        bias=np.array([x[BIAS] for x in fp.final]), sigma=np.sqrt(sol.R), rms=rms,
        samples=fp.samples, iterations=sol.iterations, status=sol.status,
        warnings=tuple(warnings), vehicle=model.vehicle_at(sol.theta),
        solve_time=time.perf_counter() - t0, log_names=tuple(log.name for log in logs),
        trace={"compiled": problem.rows.compiled_ok, "rms_all": rms_all,
               "cost_history": sol.history, "predicted": fp.predicted,
               "whiteness": {c: float(w) for c, w in zip(CHANNELS, white, strict=True)
                             if np.isfinite(w)},
               "normalized_innovations": fp.normalized, "solution": sol,
               "turbulence_scale": sol.gust_scale.tolist()},
        method="filter-error")


def resimulate(vehicle: Vehicle, log: FlightLogData, wind: Array | None = None,
               formulation: str = "rigid6") -> Array:
    """Re-simulate a log open loop from its first row with ``vehicle``: the outputs (n, 13).

    The start state comes from the log (as the estimator's), the wind is ``wind`` (default the
    log's ground-velocity-circle guess) and the commands are the log's.
    """
    from mpc_parafoil.identification.problem import initial_states, wind_guess

    w = wind_guess(log) if wind is None else np.asarray(wind, dtype=float)
    model = ParametricModel(vehicle, (), formulation)
    z = initial_states(log, [0], w, vehicle)[0]
    out = np.empty((log.n, len(CHANNELS)))
    out[0] = np.asarray(model.output(z, w, np.zeros(3))).ravel()
    f = model.step.mapaccum("resim", log.n - 1, [0], [0])
    Z = np.asarray(f(z, log.commands[:-1].T, np.zeros(0), w, np.diff(log.t).reshape(1, -1)))
    g = model.output.map(log.n - 1)
    out[1:] = np.asarray(g(Z, w, np.zeros(3))).T
    return out
