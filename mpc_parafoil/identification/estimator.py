"""Output-error estimation of vehicle parameters by multiple shooting and Gauss-Newton.

Unknowns: the parameters ``theta``, per log a constant horizontal wind ``[wN, wE]``
(``wind="constant"``) and a constant gyro bias (when the log has body rates), and the start
state of every shooting segment. Cost: the weighted squared output errors of every logged
sample (heading errors wrapped), ``sum_c sum_k ((y_model - y_meas) / sigma_c)^2``; constraints:
each segment ends where the next one starts.

Each Gauss-Newton step linearizes the segments (exact sensitivities,
:mod:`~mpc_parafoil.identification.shooting`) and eliminates the continuity constraints by
condensing: the start-state step of segment ``s + 1`` is ``A_s dz_s + B_s dp + d_s`` (``d_s`` the
defect), so the step is the solution of a small least-squares problem in ``theta``, the log
variables and the first start state of each log: the multiple-shooting step exactly, in a few
dozen unknowns. Levenberg-Marquardt damping and a backtracking line search on
``cost + rho |defects|`` globalize it; parameters are kept inside the schema's bounds.

The noise levels ``sigma_c`` are re-estimated from the residuals after every iteration (the
relaxation form of the output-error maximum-likelihood estimator), and the parameter covariance
is ``(G^T G)^{-1}`` of the condensed problem at the solution, ``G`` the weighted Jacobian: the
Cramer-Rao bound for white measurement noise. Residuals that are not white (turbulence, model
error) make it optimistic; :func:`identify` therefore also reports the covariance inflated by
each channel's residual autocorrelation (``correlation_corrected``), see
``docs/identification.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import IdentificationError
from mpc_parafoil.identification.logfile import FlightLogData
from mpc_parafoil.identification.parametric import CHANNELS, NZ, ParametricModel
from mpc_parafoil.identification.problem import (
    DEFAULT_SIGMA,
    Segment,
    initial_states,
    make_segments,
    wind_guess,
)
from mpc_parafoil.identification.shooting import SegmentRunner

__all__ = ["Evaluation", "GaussNewtonState", "evaluate", "gauss_newton_step"]

Array = npt.NDArray[np.float64]
_PSI = CHANNELS.index("psi")
_RATES = [CHANNELS.index(c) for c in ("p", "q", "r")]
#: typical scales of the states, for the defect penalty of the line search
_Z_SCALE = np.array([1.0, 1.0, 1.0, 0.01, 0.01, 0.01, 0.1, 0.1, 0.1, 0.01, 0.01, 0.01,
                     0.01, 0.01])


@dataclass
class GaussNewtonState:
    """Everything the iteration changes: parameters, log variables, segment start states."""

    theta: Array
    wind: Array  # (n_segments, 3) NEU m/s, the wind of each segment
    bias: Array  # (n_logs, 3) rad/s
    z0: Array  # (n_segments, 14)
    sigma: Array  # (13,) channel noise levels


@dataclass
class Evaluation:
    """Residuals, defects and (optionally) the condensed Gauss-Newton system at one point."""

    residual: list[Array]  # per segment: (L, 13), NaN where no sample
    defects: list[Array | None]  # per segment: defect to the next segment of the same log
    cost: float
    defect_norm: float
    z: list[Array]  # per segment, the simulated states (L, 14)
    y: list[Array]
    G: Array | None = None  # (rows, n_reduced) condensed, weighted Jacobian
    e: Array | None = None  # (rows,) weighted residual of the linearization
    phi: list[Array] | None = None
    c: list[Array] | None = None


class Problem:
    """Segments, log data and the index layout of the condensed unknowns.

    Reduced unknowns ``p = [theta | per log: wind (2, with wind="constant"), bias (3, when the
    log has rates), first start state (12) | per segment: wind (3, with wind="segment")]``.
    """

    def __init__(self, logs: Sequence[FlightLogData], model: ParametricModel,
                 runner: SegmentRunner, segment_s: float,
                 wind: Literal["constant", "segment", "none"]) -> None:
        self.logs = list(logs)
        self.model = model
        self.runner = runner
        self.wind_mode = wind
        self.segments: list[Segment] = make_segments(self.logs, segment_s)
        n = model.n_params
        self.index: list[dict[str, slice]] = []
        k = n
        for log in self.logs:
            d: dict[str, slice] = {}
            if wind == "constant":
                d["wind"], k = slice(k, k + 2), k + 2
            if any(log.has(c) for c in ("p", "q", "r")):
                d["bias"], k = slice(k, k + 3), k + 3
            # the brake deflections of a log's first row are its commands (the actuator has
            # settled before the log starts), so only the 12 rigid-body states are free there
            d["z0"], k = slice(k, k + 12), k + 12
            self.index.append(d)
        self.seg_wind: list[slice | None] = []
        for seg in self.segments:
            if wind == "segment":
                self.seg_wind.append(slice(k, k + 3))
                k += 3
            else:
                self.seg_wind.append(self.index[seg.log].get("wind"))
        self.n_reduced = k
        self.first = {seg.log: s for s, seg in reversed(list(enumerate(self.segments)))}

    def initial_state(self, theta0: Array) -> GaussNewtonState:
        """The starting point: base parameters, wind guesses, zero bias, states from the logs."""
        guess = [wind_guess(log) if self.wind_mode != "none" else np.zeros(3)
                 for log in self.logs]
        winds = np.array([guess[seg.log] for seg in self.segments])
        z0 = np.zeros((len(self.segments), NZ))
        for i, log in enumerate(self.logs):
            idx = [s for s, seg in enumerate(self.segments) if seg.log == i]
            rows = [self.segments[s].start for s in idx]
            z0[idx] = initial_states(log, rows, guess[i], self.model.vehicle)
        return GaussNewtonState(theta=theta0.copy(), wind=winds, bias=np.zeros((len(self.logs),
                                3)), z0=z0, sigma=DEFAULT_SIGMA.copy())


def _residual(seg: Segment, log: FlightLogData, y: Array, bias: Array) -> Array:
    rows = slice(seg.start + 1, seg.stop + 1)
    model = y.copy()
    model[:, _RATES] += bias
    r = model - log.y[rows]
    r[:, _PSI] = np.mod(r[:, _PSI] + np.pi, 2.0 * np.pi) - np.pi
    return r


def evaluate(problem: Problem, st: GaussNewtonState, jacobian: bool) -> Evaluation:
    """Simulate every segment at ``st``; with ``jacobian``, also build the condensed system."""
    runner, m = problem.runner, problem.model
    n = m.n_params
    res, defects, zs, ys = [], [], [], []
    blocks_G, blocks_e = [], []
    phi: list[Array] = []
    cvec: list[Array] = []
    w = 1.0 / st.sigma
    nseg = len(problem.segments)
    for s, seg in enumerate(problem.segments):
        log = problem.logs[seg.log]
        cmd = log.commands[seg.start:seg.stop]
        dt = np.diff(log.t[seg.start:seg.stop + 1])
        out = runner.run(st.z0[s], cmd, dt, st.theta, st.wind[s], jacobian)
        r = _residual(seg, log, out.y, st.bias[seg.log])
        res.append(r)
        zs.append(out.z)
        ys.append(out.y)
        nxt = s + 1 < nseg and problem.segments[s + 1].log == seg.log
        defects.append(out.z[-1] - st.z0[s + 1] if nxt else None)
        if not jacobian:
            continue
        idx = problem.index[seg.log]
        if s == problem.first[seg.log]:
            P = np.zeros((NZ, problem.n_reduced))
            P[:12, idx["z0"]] = np.eye(12)
            c = np.zeros(NZ)
        else:
            P, c = phi[-1], cvec[-1]
        assert out.dy is not None and out.s_end is not None
        # dz0 = P dp + c; outputs: dy = Dz dz0 + Dth dth + Dw dw (+ bias)
        ok = np.isfinite(r)
        Dz = out.dy[:, :, :NZ]
        G = (Dz.reshape(-1, NZ) @ P).reshape(Dz.shape[0], Dz.shape[1], -1)
        G[:, :, :n] += out.dy[:, :, NZ:NZ + n]
        ws = problem.seg_wind[s]
        nw = 0 if ws is None else ws.stop - ws.start
        if ws is not None:
            G[:, :, ws] += out.dy[:, :, NZ + n:NZ + n + nw]
        if "bias" in idx:
            for j, ch in enumerate(_RATES):
                G[:, ch, idx["bias"].start + j] += 1.0
        e = r + Dz @ c
        G = G * w[None, :, None]
        e = e * w[None, :]
        blocks_G.append(G[ok])
        blocks_e.append(e[ok])
        if nxt:
            S = out.s_end
            Pn = S[:, :NZ] @ P
            Pn[:, :n] += S[:, NZ:NZ + n]
            if ws is not None:
                Pn[:, ws] += S[:, NZ + n:NZ + n + nw]
            phi.append(Pn)
            d_s = defects[-1]
            assert d_s is not None
            cvec.append(S[:, :NZ] @ c + d_s)
        else:
            phi.append(P)
            cvec.append(c)
    cost = 0.5 * float(sum(np.nansum((r * w) ** 2) for r in res))
    dn = float(sum(np.sum(np.abs(d) / _Z_SCALE) for d in defects if d is not None))
    ev = Evaluation(residual=res, defects=defects, cost=cost, defect_norm=dn, z=zs, y=ys)
    if jacobian:
        ev.G = np.vstack(blocks_G)
        ev.e = np.concatenate(blocks_e)
        ev.phi, ev.c = phi, cvec
    return ev


def apply_step(problem: Problem, st: GaussNewtonState, ev: Evaluation, dp: Array,
               alpha: float) -> GaussNewtonState:
    """The state after a step ``alpha * (dp, defect closing)``, parameters kept in bounds."""
    assert ev.phi is not None and ev.c is not None
    n = problem.model.n_params
    theta = st.theta + alpha * dp[:n]
    for i, p in enumerate(problem.model.params):
        lo = p.lower if np.isfinite(p.lower) else -np.inf
        hi = p.upper if np.isfinite(p.upper) else np.inf
        if p.name == "mass.mass":
            lo = 1e-3 * problem.model.theta0[i]
        theta[i] = min(max(theta[i], lo), hi)
    wind, bias = st.wind.copy(), st.bias.copy()
    for s, ws in enumerate(problem.seg_wind):
        if ws is not None:
            wind[s, :ws.stop - ws.start] += alpha * dp[ws]
    for i, idx in enumerate(problem.index):
        if "bias" in idx:
            bias[i] += alpha * dp[idx["bias"]]
    z0 = st.z0.copy()
    for s in range(len(problem.segments)):
        seg = problem.segments[s]
        if s == problem.first[seg.log]:
            z0[s, :12] += alpha * dp[problem.index[seg.log]["z0"]]
        else:
            z0[s] += alpha * (ev.phi[s - 1] @ dp + ev.c[s - 1])
    return GaussNewtonState(theta=theta, wind=wind, bias=bias, z0=z0, sigma=st.sigma)


def gauss_newton_step(G: Array, e: Array, mu: float) -> Array:
    """The Levenberg-Marquardt step ``-(G^T G + mu diag(G^T G))^{-1} G^T e`` (scaled)."""
    H = G.T @ G
    g = G.T @ e
    d = np.sqrt(np.maximum(np.diag(H), 0.0))
    d[d == 0.0] = 1.0
    Hs = H / np.outer(d, d) + mu * np.eye(len(d))
    try:
        step = -np.linalg.solve(Hs, g / d)
    except np.linalg.LinAlgError:
        step = -np.linalg.lstsq(Hs, g / d, rcond=None)[0]
    return step / d


def noise_levels(ev: Evaluation, floor: Array) -> Array:
    """Per-channel RMS of the residuals (the relaxation update of ``sigma``)."""
    r = np.vstack(ev.residual)
    ok = np.isfinite(r)
    out = np.sqrt(np.where(ok, r, 0.0).__pow__(2).sum(axis=0) / np.maximum(ok.sum(axis=0), 1))
    out[ok.sum(axis=0) == 0] = np.nan
    out = np.where(np.isfinite(out), out, DEFAULT_SIGMA)
    return np.maximum(out, floor)


def check_logs(logs: Sequence[FlightLogData]) -> None:
    """Refuse logs that cannot be identified from (no GPS, no attitude)."""
    if not logs:
        raise IdentificationError("logs: expected at least one log, got none")
    for log in logs:
        for need in ("pN", "phi"):
            if not log.has(need):
                raise IdentificationError(f"{log.name}: expected samples in column {need!r}, "
                                          "got none")
