"""The iterations of the nonlinear MPC: SQP and real-time iteration steps on the condensed (DAQP)
or sparse (OSQP) QP, the L1-penalty line search of the SQP, IPOPT, acceptance and fallbacks.

:class:`NMPCIterations` is the half of :class:`~mpc_parafoil.control.nmpc.NonlinearMPC` that
solves; the other half (``control/nmpc.py``) builds the problem and its compiled Functions, on
whose attributes these methods work.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from mpc_parafoil.control.base import SolveStatus, StepResult, qp_status, shift_plan
from mpc_parafoil.model import INPUT_NAMES, STATE_NAMES

if TYPE_CHECKING:
    import osqp

    from mpc_parafoil.control.nmpc_exact import ExactHessian
    from mpc_parafoil.control.nmpc_qp import CondensedQP
    from mpc_parafoil.control.nmpc_settings import NMPCSettings

__all__ = ["ARMIJO", "LS_HALVINGS", "MU0", "NMPCIterations"]

Array = npt.NDArray[np.float64]
NX, NU = len(STATE_NAMES), len(INPUT_NAMES)
MU0 = 1.0  # SQP line search: initial L1 penalty of the infeasibility
ARMIJO = 1e-4  # SQP line search: sufficient-decrease fraction of the directional derivative
LS_HALVINGS = 30  # SQP line search: most halvings of the step


class NMPCIterations:
    """SQP / RTI / IPOPT steps of the NMPC (see :mod:`mpc_parafoil.control.nmpc`)."""

    settings: NMPCSettings
    fallbacks: int
    _w: Array | None
    _boost_left: int = 0  # steps after a cold start that still iterate up to cold_budget
    _y: Array | None
    _plan: Array | None
    _cqp: CondensedQP | None
    _exact: ExactHessian | None = None
    _qp: osqp.OSQP
    _A_csc: sp.csc_matrix
    _A_sp: ca.Sparsity
    _P_sp: ca.Sparsity
    _P_csc: sp.csc_matrix | None = None
    _iu: int
    _cl: Array
    _cu: Array
    _ipopt: Any
    _lbg: Array
    _ubg: Array
    _ng: int

    def _linearize(self, w: Array, p: Array) -> list[Array]:
        raise NotImplementedError

    def _defect(self, w: Array, p: Array) -> Array:
        raise NotImplementedError

    def _merit_terms(self, w: Array, p: Array) -> tuple[float, float]:
        raise NotImplementedError

    def _infeasibility(self, g: Array, c: Array) -> float:
        raise NotImplementedError

    def _solve_sqp(self, w: Array, p: Array, t0: float, cold: bool = False) -> StepResult:
        s = self.settings
        # RTI: one iteration per call, except on the cold_steps calls from a cold start (no
        # previous solution) on, which iterate like SQP up to cold_budget while it catches up
        if cold:
            self._boost_left = s.cold_steps
        boost = self._boost_left > 0
        if boost:
            self._boost_left -= 1
        n_it = s.cold_budget if boost else (1 if s.solver == "rti" else s.max_iter)
        status, qp_iters, info = SolveStatus.MAX_ITER, 0, {}
        it = 0
        prim = dual = cost = float("nan")
        step = float("inf")
        exact = self._exact
        for it in range(1, n_it + 1):
            outs = self._linearize(w, p) if exact is None else exact.linearize(w, p)
            f = outs[0]
            cost = float(f[0])
            if not all(np.all(np.isfinite(v)) for v in outs):
                # never hand non-finite data to OSQP (its factorization would be left broken)
                return self._fallback(SolveStatus.FAILED, t0, it,
                                      {"reason": "non-finite linearization"})
            st, d, y, dual, n_qp, qp_info = self._qp_step(outs)
            qp_iters += n_qp
            if d is None or y is None:
                return self._fallback(st, t0, it, {**qp_info, "qp_iterations": qp_iters})
            if s.solver == "sqp":
                if it == 1:
                    mu = MU0
                alpha, mu = self._line_search(w, d, p, outs, mu)
            else:
                alpha = 1.0
            w = w + alpha * d
            step = float(np.max(np.abs(d)))
            prim = float(np.max(np.abs(self._defect(w, p))))
            if not math.isfinite(prim):
                return self._fallback(SolveStatus.FAILED, t0, it, {"reason": "non-finite step"})
            self._y = y
            if step <= s.step_tol or (prim <= s.kkt_tol and dual <= s.kkt_tol):
                status = SolveStatus.SOLVED
                break
            if s.time_limit > 0 and time.perf_counter() - t0 > s.time_limit:
                status = SolveStatus.TIME_LIMIT
                break
        if s.solver == "rti" and status is not SolveStatus.SOLVED:
            status = SolveStatus.SOLVED_INACCURATE
        info.update({"qp_iterations": qp_iters, "step_inf_norm": step, "solver": s.solver,
                     "qp_solver": s.qp_solver, "cold_start": cold})
        return self._accept(w, status, t0, it, cost, prim, dual, info)

    def _qp_step(self, outs: list[Array]) -> tuple[SolveStatus, Array | None, Array | None,
                                                    float, int, dict[str, Any]]:
        """Solve the QP subproblem of the linearization ``outs``: ``(status, d, y, dual,
        iterations, info)``, with ``dual`` the NLP's stationarity residual at the linearization
        point with the QP's multipliers; ``d`` and ``y`` are ``None`` when the QP solver failed
        (``status`` says why)."""
        if self._cqp is not None:
            r = self._cqp.solve(outs)
            return (r.status, r.d, r.y, r.dual_residual, r.iterations,
                    {"daqp_exitflag": r.exitflag})
        _f, grad, g, c, Px, Ax = outs
        self._qp.update(Px=Px, Ax=Ax, q=grad, l=np.concatenate([-g, self._cl - c]),
                        u=np.concatenate([-g, self._cu - c]))
        res = self._qp.solve(raise_error=False)
        its = int(res.info.iter)
        d = np.asarray(res.x, dtype=float) if res.x is not None else None
        st = qp_status("osqp", res.info.status)
        usable = st in (SolveStatus.SOLVED, SolveStatus.SOLVED_INACCURATE)
        if not usable or d is None or not np.all(np.isfinite(d)):
            st = st if not usable else SolveStatus.FAILED
            return st, None, None, float("nan"), its, {"osqp_status": res.info.status}
        y = np.asarray(res.y, dtype=float)
        self._A_csc.data[:] = Ax
        dual = float(np.max(np.abs(grad + self._A_csc.T @ y)))
        return SolveStatus.SOLVED, d, y, dual, its, {}

    def _line_search(self, w: Array, d: Array, p: Array, outs: list[Array], mu: float
                     ) -> tuple[float, float]:
        """Backtracking on the L1 exact penalty ``phi = f + mu h`` (``h``: L1 of the defects
        and of the violations of ``c``): the step ``alpha d`` is halved until ``phi`` falls by
        at least ``ARMIJO alpha`` times its directional derivative ``D = grad' d - mu h``
        (the QP step satisfies the linearized constraints), up to :data:`LS_HALVINGS` times
        (the shortest is then taken; the iteration budget bounds the rest). The penalty
        ``mu`` only grows: to at least ``1.1 (grad' d + d' P d / 2) / (h / 2)``, which makes
        ``d`` a descent direction of ``phi`` (Nocedal and Wright, eq. 18.36, ``rho = 1/2``).
        Returns ``(alpha, mu)``.

        A filter line search (cost against infeasibility, a margin of 1e-5) let the
        Gauss-Newton iterates cycle between two points on the bench's problems (full step,
        half step back, at the 50-iteration limit, 0.3-0.6 of defects); the penalty's
        sufficient decrease breaks such cycles."""
        f, grad, g, c, Px = outs[:5]
        h0 = self._infeasibility(g, c)
        gd = float(grad @ d)
        if h0 > 0.0:  # d' P d counts where positive (an exact Hessian: sigma = 1 or 0, 18.36)
            dPd = max(self._hessian_quadratic(Px, d), 0.0)
            mu = max(mu, 1.1 * (gd + 0.5 * dPd) / (0.5 * h0))
        phi0, slope = float(f[0]) + mu * h0, gd - mu * h0
        alpha = 1.0
        for _ in range(LS_HALVINGS):
            ft, ht = self._merit_terms(w + alpha * d, p)
            if math.isfinite(ft) and ft + mu * ht <= phi0 + ARMIJO * alpha * slope:
                break
            alpha *= 0.5
        return alpha, mu

    def _hessian_quadratic(self, Px: Array, d: Array) -> float:
        """``d' P d`` of the QP Hessian ``P`` from the nonzeros ``Px`` of its upper triangle."""
        if self._P_csc is None:
            sp_ = self._P_sp if self._exact is None else self._exact.P_sparsity
            self._P_csc = sp.csc_matrix((np.zeros(sp_.nnz()), np.array(sp_.row()),
                                         np.array(sp_.colind())), shape=sp_.shape)
        U = self._P_csc
        U.data[:] = Px
        return float(2.0 * d @ (U @ d) - np.sum(U.diagonal() * d * d))

    def _build_ipopt(self, w: ca.MX, p: ca.MX, f: ca.MX, g: ca.MX, c: ca.MX) -> None:
        s = self.settings
        opts: dict[str, Any] = {"print_time": False, "ipopt.print_level": 0,
                                "ipopt.max_iter": s.max_iter, "ipopt.tol": s.kkt_tol * 1e-2,
                                "ipopt.acceptable_iter": 0, "ipopt.sb": "yes", "expand": True}
        if s.time_limit > 0:
            opts["ipopt.max_wall_time"] = s.time_limit
        self._ipopt = ca.nlpsol("nmpc_ipopt", "ipopt",
                                {"x": w, "p": p, "f": f, "g": ca.vertcat(g, c)}, opts)
        self._lbg = np.concatenate([np.zeros(self._ng), self._cl])
        self._ubg = np.concatenate([np.zeros(self._ng), self._cu])

    def _solve_ipopt(self, w: Array, p: Array, t0: float) -> StepResult:
        try:
            sol = self._ipopt(x0=w, p=p, lbg=self._lbg, ubg=self._ubg)
        except RuntimeError as exc:
            return self._fallback(SolveStatus.FAILED, t0, 0, {"ipopt_error": str(exc)})
        stats = self._ipopt.stats()
        it = int(stats.get("iter_count", 0))
        wn = np.asarray(sol["x"], dtype=float).ravel()
        lam = np.asarray(sol["lam_g"], dtype=float).ravel()
        ret = stats.get("return_status", "")
        ok = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        if not np.all(np.isfinite(wn)) or ret not in ok:
            st = {"Maximum_Iterations_Exceeded": SolveStatus.MAX_ITER,
                  "Maximum_WallTime_Exceeded": SolveStatus.TIME_LIMIT,
                  "Infeasible_Problem_Detected": SolveStatus.INFEASIBLE}.get(
                      ret, SolveStatus.FAILED)
            return self._fallback(st, t0, it, {"ipopt_status": ret})
        f, grad, g, _c, _px, Ax = self._linearize(wn, p)  # the sparse data (IPOPT)
        A = sp.csc_matrix((Ax, self._A_sp.row(), self._A_sp.colind()), shape=self._A_sp.shape)
        dual = float(np.max(np.abs(grad + A.T @ lam)))
        prim = float(np.max(np.abs(g)))
        status = SolveStatus.SOLVED if ret == "Solve_Succeeded" else SolveStatus.SOLVED_INACCURATE
        return self._accept(wn, status, t0, it, float(f[0]), prim, dual, {"ipopt_status": ret})

    def _accept(self, w: Array, status: SolveStatus, t0: float, it: int, cost: float,
                prim: float, dual: float, info: dict[str, Any]) -> StepResult:
        N, iu = self.settings.horizon, self._iu
        self._w = w
        plan = w[iu:iu + NU * N].reshape(N, NU).copy()
        self._plan = plan
        return StepResult(u=plan[0].copy(), status=status, solve_time=time.perf_counter() - t0,
                          iterations=it, cost=cost, primal_residual=prim, dual_residual=dual,
                          plan=plan, predicted=w[:iu].reshape(N + 1, NX).copy(), info=info)

    def _fallback(self, status: SolveStatus, t0: float, it: int, info: dict[str, Any]
                  ) -> StepResult:
        self.fallbacks += 1
        self._w = self._y = None
        self._plan, u, kind = shift_plan(self._plan, [self.settings.design_brake, 0.0])
        return StepResult(u=u, status=status, fallback=kind, solve_time=time.perf_counter() - t0,
                          iterations=it, plan=u[None, :].copy(), info=info)
