"""Filter-error estimation: parameters by the innovations' likelihood of an extended Kalman filter.

In turbulence the output-error cost treats the gust response as measurement noise: its
residuals are coloured and its information matrix over-confident. The filter-error method
(Maine & Iliff 1981; Jategaonkar, *Flight Vehicle System Identification*, ch. 5) models the
turbulence as process noise instead: an extended Kalman filter on the project's own model with
the Dryden gust of :mod:`~mpc_parafoil.identification.filter_model` as part of its state
predicts every sample; its innovations ``e_k = y_k - h(x_k^-)`` are white with covariance
``S_k = H_k P_k^- H_k^T + R`` when the model is right, and the parameters minimise their
negative log-likelihood

.. math:: J(\\theta) = \\tfrac12 \\sum_k e_k^T S_k^{-1} e_k + \\log \\det S_k .

Each Gauss-Newton step takes the Jacobians of the whitened innovations ``S_k^{-1/2} e_k`` and
of ``S_k`` to the parameters by forward differences of whole filter passes (so through the gains
and covariances as well; the model's Jacobians ``A_k = d x_{k+1} / d x_k`` and ``H_k`` inside the
filter are CasADi's, exact), the gradient of ``J`` from the same passes, and the Fisher
information ``sum_k de_k^T S_k^-1 de_k + 1/2 tr(S_k^-1 dS_k S_k^-1 dS_k)`` as its Hessian;
Levenberg-Marquardt damping and a backtracking line search on ``J`` globalize it. The
measurement noise ``R`` (diagonal) is re-estimated between steps from the filtered residuals
(``R_c = mean((y - h(x^+))_c^2 + (H P^+ H^T)_cc)``: the relaxation form of the method). The
parameter covariance is the inverse of that information matrix at the solution.

The innovations of each log's first ``burn_in`` seconds (10 s, at most a fifth of the log) are
left out of ``J``: the filter starts with the wind unknown (its prior is wide), and its
linearized start-up transient moved ``CD0`` by up to 20 % (docs/identification.md).

Missing samples are simply not used: a row updates the filter with the channels it has (heading
innovations wrapped to [-pi, pi)). The mean wind and the gyro bias are states of the filter
(random constants), estimated with the gust; the start state comes from the log's first row
(:func:`~mpc_parafoil.identification.problem.initial_states`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from mpc_parafoil.identification.filter_model import (
    GUST,
    MEAN,
    NA,
    GustModel,
    RowFunctions,
    gust_model,
)
from mpc_parafoil.identification.logfile import FlightLogData
from mpc_parafoil.identification.parametric import CHANNELS, NZ, ParametricModel
from mpc_parafoil.identification.problem import DEFAULT_SIGMA, initial_states, wind_guess

__all__ = ["FilterPass", "FilterProblem", "FilterSolution", "filter_pass", "innovation_jacobian",
           "solve", "whiteness"]

Array = npt.NDArray[np.float64]
Mask = npt.NDArray[np.bool_]
_PSI = CHANNELS.index("psi")
_DEG = math.pi / 180.0
#: 1-sigma of the start state: position (m), attitude (rad), body velocity (m/s), rates (rad/s)
_P0_SIGMA = np.array([2.0, 2.0, 3.0, 2 * _DEG, 2 * _DEG, 5 * _DEG, 0.5, 0.5, 0.5,
                      1 * _DEG, 1 * _DEG, 1 * _DEG, 1e-4, 1e-4])
_MEAN_SIGMA0 = 10.0  # m/s, the mean wind's prior about the ground-velocity-circle guess (wide)
_BIAS_SIGMA0 = 0.2 * _DEG  # rad/s, the AHRS default's initial gyro bias
#: process noise on the rigid-body states per second (a floor that keeps P positive definite)
_Q_FLOOR = 1e-8
_FLAT = 1e-2  # log-likelihood units


@dataclass
class FilterProblem:
    """The logs, the model and its row Functions, and each log's gust model and start state."""

    logs: list[FlightLogData]
    model: ParametricModel
    rows: RowFunctions
    gusts: list[GustModel]
    x0: list[Array]
    P0: list[Array]
    n_gust: int = 0  # 2: the gust intensities' log-scales (horizontal, vertical) are estimated
    #: s from each log's start (at most a fifth of the log) whose innovations the likelihood
    #: leaves out: the filter's start-up transient, while the wind is still unknown
    burn_in: float = 10.0

    @classmethod
    def build(cls, logs: Sequence[FlightLogData], model: ParametricModel, w20: float,
              airspeed: float | None, compile: bool,
              estimate_turbulence: bool = False) -> FilterProblem:
        """Start states from each log's first row; gusts at the logged altitude; ``airspeed``
        ``None`` takes the first row's ground speed."""
        rows = RowFunctions(model, compile)
        gusts, x0s, P0s = [], [], []
        for log in logs:
            w = wind_guess(log)
            z0 = initial_states(log, [0], w, model.vehicle)[0]
            pu = log.channel("pU")
            ok = np.isfinite(pu)
            h = np.interp(log.t, log.t[ok], pu[ok]) if ok.any() else np.full(log.n, 250.0)
            v = float(np.linalg.norm(z0[6:9])) if airspeed is None else airspeed
            gm = gust_model(log.t, h, w20, max(v, 1.0))
            x0 = np.zeros(NA)
            x0[:NZ] = z0
            x0[MEAN] = w[:2]
            P0 = np.diag(np.concatenate([_P0_SIGMA, np.zeros(4), [_MEAN_SIGMA0] * 2,
                                         [_BIAS_SIGMA0] * 3]) ** 2)
            P0[GUST, GUST] = gm.P0
            gusts.append(gm)
            x0s.append(x0)
            P0s.append(P0)
        return cls(list(logs), model, rows, gusts, x0s, P0s, 2 if estimate_turbulence else 0)

    def split(self, phi: Array) -> tuple[Array, Array]:
        """The parameters and the gust variance factors ``(k_h^2, k_h^2, k_v^2, k_v^2)`` of the
        unknowns ``phi = [theta | log k_h, log k_v]``."""
        n = self.model.n_params
        k = np.exp(2.0 * phi[n:n + 2]) if self.n_gust else np.ones(2)
        return phi[:n], np.array([k[0], k[0], k[1], k[1]])


@dataclass
class FilterPass:
    """One run of the filter over every log at ``theta``.

    ``nll`` is ``J`` (without the constant ``log 2 pi`` terms); ``e`` and ``Linv`` hold, per
    measured row of every log in order, the innovations of the channels present and the inverse
    Cholesky factor of their ``S`` (``Linv @ e`` is white with unit variance when the model is
    right). ``innovations`` holds per log the raw innovations (n, 13), ``normalized`` the
    innovations over ``sqrt(S_cc)`` (NaN where no sample), ``predicted`` the filter's one-step
    predicted outputs, ``final`` the last filtered state of each log, ``r_sum``/``r_count`` the
    sums of the measurement-noise update.
    """

    nll: float
    samples: int = 0
    e: list[Array] = field(default_factory=list)
    Linv: list[Array] = field(default_factory=list)
    S: list[Array] = field(default_factory=list)
    psi_at: list[int] = field(default_factory=list)
    innovations: list[Array] = field(default_factory=list)
    normalized: list[Array] = field(default_factory=list)
    predicted: list[Array] = field(default_factory=list)
    final: list[Array] = field(default_factory=list)
    r_sum: Array = field(default_factory=lambda: np.zeros(len(CHANNELS)))
    r_count: Array = field(default_factory=lambda: np.zeros(len(CHANNELS)))

    def noise_update(self, floor: Array) -> Array:
        """The relaxation update of the measurement variances ``R_c`` (channels unseen keep
        ``floor``)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            r = self.r_sum / self.r_count
        return np.where(self.r_count > 0, np.maximum(r, floor), floor)

    def whitened(self) -> Array:
        """All whitened innovations ``Linv e``, stacked."""
        return np.concatenate([L @ e for L, e in zip(self.Linv, self.e, strict=True)])


def _update(P: Array, H: Array, R: Array) -> tuple[Array, Array, Array, Array]:
    """Kalman update quantities: gain ``K``, inverse Cholesky factor of ``S``, ``P+``
    (Joseph form) and ``S``."""
    PHt = P @ H.T
    S = H @ PHt + np.diag(R)
    Linv = np.linalg.inv(np.linalg.cholesky(S))
    K = PHt @ (Linv.T @ Linv)
    IKH = np.eye(NA) - K @ H
    Pp = IKH @ P @ IKH.T + (K * R) @ K.T
    return K, Linv, Pp, S


def _measure(fp: FilterPass, x: Array, P: Array, y_row: Array, ok: Mask, R: Array,
             rows: RowFunctions, count: bool) -> tuple[Array, Array, Array] | None:
    """The update at one measured row: the filtered state and covariance, the prediction;
    ``count`` adds the innovations to ``fp``."""
    y, H = rows.measure_np(x)
    Hm, Rm = H[ok], R[ok]
    e = y_row[ok] - y[ok]
    j = int(np.count_nonzero(ok[:_PSI])) if ok[_PSI] else -1
    if j >= 0:
        e[j] = (e[j] + math.pi) % (2.0 * math.pi) - math.pi
    try:
        K, Linv, Pp, S = _update(P, Hm, Rm)
    except np.linalg.LinAlgError:
        return None
    Ke = K @ e
    if not count:
        return x + Ke, Pp, np.concatenate([np.full(e.size, np.nan), y])
    ew = Linv @ e
    fp.nll += 0.5 * float(ew @ ew) - float(np.sum(np.log(np.diag(Linv))))
    fp.samples += int(ok.sum())
    fp.e.append(e)
    fp.Linv.append(Linv)
    fp.S.append(S)
    fp.psi_at.append(j)
    post = e - Hm @ Ke  # the measurement-noise update: filtered residual, output variance
    fp.r_sum[ok] += post**2 + np.einsum("ij,jk,ik->i", Hm, Pp, Hm)
    fp.r_count[ok] += 1.0
    return x + Ke, Pp, np.concatenate([e / np.sqrt(np.diag(S)), y])


def _run_log(fp: FilterPass, pr: FilterProblem, i: int, phi: Array, R: Array) -> None:
    """The filter over log ``i``; adds to ``fp`` (see :class:`FilterPass`).

    Between two measured rows the state and the covariance are stepped row by row, the
    covariance with the Jacobian of the first of those steps (the log rows are far faster than
    the vehicle's modes) and each row's gust variance.
    """
    log, gm, rows = pr.logs[i], pr.gusts[i], pr.rows
    theta, kk = pr.split(phi)
    t_count = log.t[0] + min(pr.burn_in, 0.2 * (log.t[-1] - log.t[0]))
    x, P = pr.x0[i].copy(), pr.P0[i].copy()
    P[GUST, GUST] *= np.sqrt(np.outer(kk, kk))
    dt = np.diff(log.t)
    cmds = np.ascontiguousarray(log.commands, dtype=float)
    theta = np.ascontiguousarray(theta, dtype=float)
    has: Mask = np.isfinite(log.y)
    any_row: Mask = np.asarray(has.any(axis=1))
    q = np.zeros(NA)
    innov = np.full_like(log.y, np.nan)
    norm = np.full_like(log.y, np.nan)
    pred = np.full_like(log.y, np.nan)
    A1 = None
    for k in range(log.n - 1):
        if A1 is None:
            A1 = rows.jac_np(x, cmds[k], float(dt[k]), theta, gm.a[k])
        x = rows.step_np(x, cmds[k], float(dt[k]), theta, gm.a[k])
        q[:12] = _Q_FLOOR * dt[k]
        q[GUST] = gm.q[k] * kk
        P = A1 @ P @ A1.T
        P[np.diag_indices(NA)] += q
        if not any_row[k + 1]:
            continue
        A1 = None
        ok = has[k + 1]
        out = _measure(fp, x, P, log.y[k + 1], ok, R, rows, log.t[k + 1] >= t_count)
        if out is None or not np.isfinite(fp.nll):
            fp.nll = math.inf
            return
        x, P, extra = out
        nm = int(ok.sum())
        norm[k + 1, ok] = extra[:nm]
        pred[k + 1] = extra[nm:]
        if np.isfinite(extra[0]):
            innov[k + 1, ok] = fp.e[-1]
    fp.innovations.append(innov)
    fp.normalized.append(norm)
    fp.predicted.append(pred)
    fp.final.append(x)


def filter_pass(pr: FilterProblem, phi: Array, R: Array) -> FilterPass:
    """Run the filter over every log at ``phi`` (the parameters, then the gust log-scales when
    they are estimated) with measurement variances ``R`` (13,)."""
    fp = FilterPass(nll=0.0)
    for i in range(len(pr.logs)):
        _run_log(fp, pr, i, phi, R)
        if not np.isfinite(fp.nll):
            break
    return fp


def innovation_jacobian(pr: FilterProblem, theta: Array, R: Array, fp: FilterPass,
                        scale: Array) -> tuple[Array, Array, Array, Array]:
    """Forward differences of whole filter passes (gains and covariances included), steps
    ``1e-4 scale``: the gradient ``dJ / d phi`` (``log det S`` included) and the Fisher
    information of the innovations,

    ``F_ij = sum_k de_k/dphi_i^T S_k^-1 de_k/dphi_j + 1/2 tr(S_k^-1 dS_k/dphi_i S_k^-1
    dS_k/dphi_j)``,

    returned as its two parts ``G^T G`` (``G`` the whitened innovations' Jacobian) and the
    trace term, and the gradient ``G^T Linv e`` of the weighted sum of squares with ``S``
    frozen."""
    cols, grad, dS = [], np.zeros(len(theta)), []
    for i in range(len(theta)):
        h = 1e-4 * scale[i]
        th = theta.copy()
        th[i] += h
        tp = filter_pass(pr, th, R)
        if not np.isfinite(tp.nll) or len(tp.e) != len(fp.e):
            h = -h
            th[i] = theta[i] + h
            tp = filter_pass(pr, th, R)
        col = []
        for L, e0, e1, j in zip(fp.Linv, fp.e, tp.e, fp.psi_at, strict=True):
            d = e1 - e0
            if j >= 0:
                d[j] = (d[j] + math.pi) % (2.0 * math.pi) - math.pi
            col.append(L @ d)
        cols.append(np.concatenate(col) / h)
        dS.append(np.concatenate([(L @ (S1 - S0) @ L.T).ravel() for L, S0, S1
                                  in zip(fp.Linv, fp.S, tp.S, strict=True)]) / h)
        grad[i] = (tp.nll - fp.nll) / h
    G, M = np.column_stack(cols), np.column_stack(dS)
    return G.T @ G, 0.5 * (M.T @ M), grad, G.T @ fp.whitened()


@dataclass
class FilterSolution:
    """What :func:`solve` found: parameters, their covariance, noise, the last filter pass."""

    theta: Array
    covariance: Array
    R: Array
    last: FilterPass
    iterations: int
    status: str
    history: list[float]
    path: list[Array]
    gust_scale: Array  # the estimated intensity factors (k_h, k_v); empty when not estimated
    gust_covariance: Array  # of (log k_h, log k_v)


def _clip(model: ParametricModel, theta: Array) -> Array:
    out = theta.copy()
    out[model.n_params:] = np.clip(out[model.n_params:], -2.5, 2.5)  # gust log-scales
    for i, p in enumerate(model.params):
        lo = p.lower if np.isfinite(p.lower) else -np.inf
        if p.name == "mass.mass":
            lo = 1e-3 * model.theta0[i]
        out[i] = min(max(out[i], lo), p.upper if np.isfinite(p.upper) else np.inf)
    return out


def _lm_step(gram: Array, grad: Array, mu: float) -> Array:
    d = np.sqrt(np.maximum(np.diag(gram), 0.0))
    d[d == 0.0] = 1.0
    Hs = gram / np.outer(d, d) + mu * np.eye(len(d))
    return -np.linalg.lstsq(Hs, grad / d, rcond=None)[0] / d


def _frozen_cost(ref: FilterPass, tp: FilterPass) -> float:
    """Half the sum of squares of ``tp``'s innovations weighted by ``ref``'s ``S^-1``."""
    if not np.isfinite(tp.nll) or len(tp.e) != len(ref.e):
        return math.inf
    return 0.5 * sum(float(np.sum((L @ e) ** 2)) for L, e in zip(ref.Linv, tp.e, strict=True))


def solve(pr: FilterProblem, theta0: Array, max_iterations: int, tolerance: float,
          cost: str = "likelihood") -> FilterSolution:
    """Gauss-Newton on the innovations (see the module): ``cost="relaxation"`` steps on the
    weighted sum of squares with the innovation covariances frozen at the current point,
    ``"likelihood"`` on the negative log-likelihood ``J`` itself (``log det S`` included)."""
    like = cost == "likelihood"
    floor = (1e-3 * DEFAULT_SIGMA) ** 2
    theta = np.concatenate([theta0, np.zeros(pr.n_gust)])
    scale = np.concatenate([np.maximum(np.abs(theta0), 1e-2), np.ones(pr.n_gust)])
    R = filter_pass(pr, theta, DEFAULT_SIGMA**2).noise_update(floor)
    fp = filter_pass(pr, theta, R)
    history, path = [fp.nll], [theta.copy()]
    gram, trace, grad, gw = innovation_jacobian(pr, theta, R, fp, scale)
    mu, status, it = 1e-4, "max_iterations", 0
    for it in range(1, max_iterations + 1):  # noqa: B007
        fisher = gram + trace if like else gram  # the Gauss-Newton Hessian of the cost
        grad = grad if like else gw
        f0 = fp.nll if like else 0.5 * float(np.sum(fp.whitened() ** 2))
        step = _lm_step(fisher, grad, mu)
        std = np.sqrt(np.abs(np.diag(np.linalg.pinv(fisher))))
        alpha, trial = 1.0, None
        for _ in range(6):
            cand = _clip(pr.model, theta + alpha * step)
            tp = filter_pass(pr, cand, R)
            if (tp.nll if like else _frozen_cost(fp, tp)) < f0:
                trial = (cand, tp)
                break
            alpha *= 0.5
        # the decrease the quadratic model promises (the Newton decrement): below 0.01 of a
        # log-likelihood unit nothing is left to gain
        promise = -float(grad @ step) - 0.5 * float(step @ fisher @ step)
        if trial is None:
            if promise < _FLAT or np.all(np.abs(step) <= tolerance * np.maximum(std, 1e-300)):
                status = "converged"
                break
            mu *= 10.0
            if mu > 1e6:
                status = "stalled"
                break
            continue
        mu = max(mu / 3.0, 1e-8)
        small = bool(np.all(np.abs(trial[0] - theta) <= tolerance * np.maximum(std, 1e-300)))
        theta, fp = trial
        R_new = fp.noise_update(floor)
        settled = bool(np.all(np.abs(np.log(R_new / R)) < 0.05))
        if not settled:
            R = R_new
            fp = filter_pass(pr, theta, R)
        history.append(fp.nll)
        path.append(theta.copy())
        gram, trace, grad, gw = innovation_jacobian(pr, theta, R, fp, scale)
        if (small or promise < _FLAT) and settled:
            status = "converged"
            break
    n = pr.model.n_params
    cov = _inverse(gram + trace)
    return FilterSolution(theta=theta[:n], covariance=cov[:n, :n], R=R, last=fp,
                          iterations=it, status=status, history=history, path=path,
                          gust_scale=np.exp(theta[n:]), gust_covariance=cov[n:, n:])


def _inverse(H: Array) -> Array:
    d = np.sqrt(np.maximum(np.diag(H), 0.0))
    live = d > 1e-10 * max(float(d.max()) if d.size else 0.0, 1e-300)
    out = np.zeros_like(H)
    out[np.ix_(live, live)] = np.linalg.pinv(H[np.ix_(live, live)])
    out[~live, ~live] = np.inf
    return out


def whiteness(normalized: Sequence[Array], lags: int = 10) -> Array:
    """Per channel, the factor ``1 + 2 sum_k rho_k`` of the normalized innovations'
    autocorrelation over the first ``lags`` samples of that channel (1 for white innovations;
    NaN for a channel with fewer than 20 samples)."""
    out = np.full(len(CHANNELS), np.nan)
    for j in range(len(CHANNELS)):
        cols = [c[np.isfinite(c[:, j]), j] for c in normalized]
        cols = [c - c.mean() for c in cols if c.size >= 20]
        if not cols:
            continue
        var = sum(float(c @ c) for c in cols)
        if var == 0.0:
            continue
        acf = np.array([sum(float(c[:-k] @ c[k:]) for c in cols if c.size > k) / var
                        for k in range(1, lags + 1)])
        out[j] = 1.0 + 2.0 * float(np.sum(acf))
    return out
