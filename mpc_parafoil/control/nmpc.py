"""Nonlinear MPC of the full 12-state model: multiple shooting, Gauss-Newton SQP on DAQP or OSQP.

Decision variables ``w = [vec X, vec U, S]``: states ``X`` (12 x N+1, column ``k`` the state at
``t_k = k dt``), inputs ``U`` (2 x N, zero-order hold) and slacks ``S = [s_phi (N), s_V (N)]``.
Parameters: the initial state ``x0``, reference positions ``P_ref`` (NEU, m, 3 x N, at steps
1..N), reference headings ``psi_ref`` (rad, N), path tracks ``chi_ref`` (rad, N), a wind (NEU,
m/s, constant over the horizon), the input applied last ``u_prev`` and the symmetric-brake
reference ``ds_ref`` (the centre of the ``delta_s`` weight: ``design_brake`` by default, the
energy feedforward of the guidance in the closed loop). The problem is

.. math::
    \\min_w \\; \\|r(w, p)\\|^2 + \\rho_1 \\textstyle\\sum S
    \\quad \\text{s.t.} \\quad x_0 = \\hat x_0,\\; x_{k+1} = F(x_k, u_k, \\text{wind}),\\;
    c_l \\le c(w, p) \\le c_u

with ``F`` the RK4 interval (``substeps`` sub-steps) of the model's own ``dynamics`` and ``r``
the weighted residuals: along-track and cross-track error of the position (in the axes of the
path's track ``chi_ref``), altitude error to the path at the vehicle's own along-track position
(the reference altitude moved along the local path slope), and the angle error: by default
(``heading_error="course"``) the course made good over each interval, the direction of
``p_k - p_{k-1}``, against the reference course, ``atan2`` of the displacement in the
reference's axes; with ``"heading"`` the wrapped heading error ``atan2(sin e, cos e)`` (states at
``k = 1..N``, ``terminal_weight`` times at ``k = N``), both inputs (``delta_s`` about
``ds_ref``) and both input changes (``u_{-1} = u_prev``), and ``sqrt(rho_2) S``. The rows
of ``c`` are the rate limits ``|u_k - u_{k-1}| <= rate dt``, the soft bounds
``|phi_k| <= phi_max + s_phi,k`` and ``V_k + s_V,k >= v_min`` (airspeed, ``k = 1..N``), the
input box and ``S >= 0``. The slacks keep the problem feasible whatever the state.

One SQP iteration linearizes the defects and ``c`` with CasADi's exact Jacobians (the interval
Jacobian is accumulated sub-step by sub-step), takes the Gauss-Newton Hessian ``2 J_r' J_r`` and
solves the QP in the step ``d`` with OSQP (set up once with the fixed sparsity pattern; each
iteration only updates ``P, q, A, l, u`` values and warm-starts). OSQP was chosen over
``qpsol("qrqp")`` because the QP is sparse and banded (about 300-700 variables) and OSQP's
matrix-value update avoids rebuilding anything; polishing (on for SQP) gives active-set
accuracy. The whole linearization is one CasADi Function, compiled to C with
:func:`mpc_parafoil.jit.native` when a compiler is available (``settings.compile``).

* ``"rti"``: one iteration per call (real-time iteration) from the previous solution shifted by
  one step (the last state extended by one interval at the last input), except from a cold
  start (the first call, after ``reset`` or a fallback) and the ``cold_steps - 1`` calls after
  it, which iterate up to ``cold_iterations`` times (:attr:`NMPCSettings.cold_budget`); status
  ``SOLVED`` only if the KKT test already holds after the step, else ``SOLVED_INACCURATE`` (a
  usable, not converged, solution).
* ``"sqp"``: steps until ``|d|_inf <= step_tol`` or both residuals ``<= kkt_tol``, each step
  globalized by a backtracking line search on the L1 exact penalty of the infeasibility
  (:mod:`~mpc_parafoil.control.nmpc_solve`); ``MAX_ITER`` when the budget runs out first (a
  usable iterate, not reported optimal). Its QP Hessian is by default the Lagrangian's
  (``hessian="exact"``, :mod:`~mpc_parafoil.control.nmpc_exact`): Gauss-Newton, which leaves
  out the dynamics' curvature, converges linearly there, or not at all with full steps. The
  cold start of ``"rti"`` takes full steps, as the generated C does.
* ``"ipopt"``: ``nlpsol("ipopt")`` with the exact Hessian on the same NLP, as the reference.

Residuals: ``primal_residual`` is ``max |defect|`` of the shooting constraints (initial value
included) at the returned iterate; ``dual_residual`` the stationarity
``|grad f(w_k) + J(w_k)' y|_inf`` at the last linearization point with the new multipliers (for
IPOPT at its solution). A failed or non-finite step (or non-finite numbers in ``x0``, the
references or the wind) applies the shifted previous plan (``Fallback.SHIFTED_PLAN``) and, when
none is left, the straight-glide command ``(design_brake, 0)`` (``Fallback.SAFE_COMMAND``);
every fallback is counted in ``fallbacks``.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
import numpy.typing as npt
import osqp
import scipy.sparse as sp

from mpc_parafoil.analysis.performance import performance
from mpc_parafoil.collocation import CollocationSettings, collocation_interval
from mpc_parafoil.control.base import (
    NMPCProblem,
    PathReference,
    SolveStatus,
    StepResult,
)
from mpc_parafoil.control.nmpc_exact import ExactHessian
from mpc_parafoil.control.nmpc_qp import CondensedQP, condensed_linearization, shift_rows
from mpc_parafoil.control.nmpc_settings import (
    INTEGRATORS,
    NMPCSettings,
    parameter_layout,
    stable_substeps,
)
from mpc_parafoil.control.nmpc_solve import NMPCIterations
from mpc_parafoil.errors import SolverError
from mpc_parafoil.model import INPUT_NAMES, STATE_NAMES, ParafoilModel

if TYPE_CHECKING:
    from mpc_parafoil.world.navigation import Estimate

__all__ = ["NMPCSettings", "NonlinearMPC", "PathStep", "parameter_layout", "stable_substeps"]

Array = npt.NDArray[np.float64]
NX, NU = len(STATE_NAMES), len(INPUT_NAMES)
REG = 1e-9  # Levenberg-Marquardt term on the step, see _build

class PathStep:
    """The :class:`~mpc_parafoil.control.base.Controller` step of every NMPC (Python, the
    generated C): ``solve`` on the estimate's state and wind."""

    def step(self, t: float, estimate: Estimate, reference: PathReference) -> StepResult:
        """One step: :meth:`NonlinearMPC.solve` from the estimate along ``reference``.

        Parameters
        ----------
        t : float
            Time, s (the NLP does not depend on it).
        estimate : Estimate
            Navigation output: the state and the wind over the horizon.
        reference : PathReference
            Positions, angles and tracks at steps 1..N, the last input, the brake reference.
        """
        return self.solve(estimate.x, reference.positions,  # type: ignore[attr-defined]
                          reference.angles, estimate.wind, reference.u_prev,
                          ref_tracks=reference.tracks, ds_ref=reference.ds_ref)


class NonlinearMPC(PathStep, NMPCIterations):
    """Multiple-shooting NMPC of the full model (see the module docstring).

    Parameters
    ----------
    model : ParafoilModel
        The model whose ``dynamics`` is integrated (normally ``rigid6``).
    settings : NMPCSettings, optional
        Horizon, weights, limits, solver.

    Attributes
    ----------
    problem : NMPCProblem
        The NLP and its QP data (read by the code generator).
    fallbacks : int
        Number of steps that applied a fallback.
    compiled : bool
        Whether the linearization runs as compiled C.
    step_limit : StepLimit
        The model's RK4 stability limit over :meth:`NMPCSettings.trim_brakes`.
    substeps : int
        RK4 sub-steps per interval in use (:func:`stable_substeps`); 0 with a collocation
        ``integrator``.

    Raises
    ------
    SolverError
        If the model is not 12 states and 2 inputs, or (``integrator="rk4"``) the set sub-step
        exceeds ``step_limit``.
    """

    def __init__(self, model: ParafoilModel, settings: NMPCSettings | None = None) -> None:
        if model.nx != NX or model.nu != NU:
            raise SolverError(f"model: expected nx = {NX}, nu = {NU}, got nx = {model.nx}, "
                              f"nu = {model.nu}")
        self.model = model
        self.settings = s = settings or NMPCSettings()
        self.step_limit = performance(model).step_limit(s.trim_brakes())
        self.substeps = (stable_substeps(s, self.step_limit, model.vehicle.name)
                         if s.integrator == "rk4" else 0)
        N = s.horizon
        self.nw = NX * (N + 1) + NU * N + 2 * N
        self.np_ = NX + 3 * N + N + N + 3 + NU + 1
        self._iu = NX * (N + 1)
        self._build()
        self.fallbacks = 0
        self._w: Array | None = None
        self._y: Array | None = None
        self._plan: Array | None = None

    # ------------------------------------------------------------------ problem
    def _interval(self) -> tuple[ca.Function, ca.Function]:
        """``F(x, u, wind) -> xf`` and ``FJ(x, u, wind) -> (xf, A, B)`` over one interval:
        RK4 sub-steps, or Radau IIA collocation (``settings.integrator``)."""
        s, f = self.settings, self.model.dynamics
        if s.integrator != "rk4":
            irk = collocation_interval(f, s.dt, CollocationSettings(
                "radau", INTEGRATORS[s.integrator], s.integrator_steps, s.newton_iterations),
                name="nmpc")
            return irk.cold, irk.cold_jacobian
        h = s.dt / self.substeps
        x, u, wd = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("wind", 3)
        k1 = f(x, u, wd)
        k2 = f(x + 0.5 * h * k1, u, wd)
        k3 = f(x + 0.5 * h * k2, u, wd)
        k4 = f(x + h * k3, u, wd)
        xf = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        # a sub-step chains its Jacobians onto the interval's so far, in SX (with their sparsity)
        Jx, A0, B0 = ca.jacobian(xf, x), ca.SX.sym("A", NX, NX), ca.SX.sym("B", NX, NU)
        chain = ca.Function("nmpc_rk4_sub", [x, u, wd, A0, B0],
                            [xf, ca.mtimes(Jx, A0), ca.mtimes(Jx, B0) + ca.jacobian(xf, u)])
        xm, um, wm = ca.MX.sym("x", NX), ca.MX.sym("u", NU), ca.MX.sym("wind", 3)
        xk, A, B = xm, ca.MX.eye(NX), ca.MX(NX, NU)
        for _ in range(self.substeps):
            xk, A, B = chain(xk, um, wm, A, B)
        FJ = ca.Function("nmpc_interval_jac", [xm, um, wm], [xk, A, B])
        sub_value = ca.Function("nmpc_rk4_sub_value", [x, u, wd], [xf])
        xk = xm
        for _ in range(self.substeps):
            xk = sub_value(xk, um, wm)
        F = ca.Function("nmpc_interval", [xm, um, wm], [xk])
        return F, FJ

    def _terms(self, w: ca.SX, p: ca.SX) -> tuple[Any, Any, Any, Any]:
        """Residuals ``r``, slack cost, constraints ``c`` and their bounds, as SX."""
        s, N = self.settings, self.settings.horizon
        X, U, S = self._split(w)
        _, Pref, psi_ref, chi_ref, wind, u_prev, ds_ref = self._split_p(p)
        res, cons, lo, hi = [], [], [], []
        for k in range(1, N + 1):
            tw = s.terminal_weight if k == N else 1.0
            e = X[0:3, k] - Pref[:, k - 1]
            # along / cross the path's track (not the heading: in a crosswind they differ by
            # the crab angle)
            c, sn = ca.cos(chi_ref[k - 1]), ca.sin(chi_ref[k - 1])
            if s.heading_error == "course":
                # course over ground of the interval ending at step k against the reference
                # course: atan2 of the displacement in the reference's axes (no wrap needed)
                dxy = X[0:2, k] - X[0:2, k - 1]
                cr, sr = ca.cos(psi_ref[k - 1]), ca.sin(psi_ref[k - 1])
                e_psi = ca.atan2(-sr * dxy[0] + cr * dxy[1], cr * dxy[0] + sr * dxy[1])
            else:
                dpsi = X[5, k] - psi_ref[k - 1]
                e_psi = ca.atan2(ca.sin(dpsi), ca.cos(dpsi))
            e_along = c * e[0] + sn * e[1]
            # altitude error to the path at the vehicle's own along-track position: the
            # reference point's altitude moved along the local path slope dU/ds
            j0, j1 = (k - 1, k) if k < N else (k - 2, k - 1)
            d = Pref[:, j1] - Pref[:, j0] if N > 1 else ca.DM.zeros(3)
            slope = d[2] / ca.sqrt(d[0] ** 2 + d[1] ** 2 + 1e-6)
            res += [math.sqrt(tw * s.q_along) * e_along,
                    math.sqrt(tw * s.q_cross) * (-sn * e[0] + c * e[1]),
                    math.sqrt(tw * s.q_alt) * (e[2] - slope * e_along),
                    math.sqrt(tw * s.q_heading) * e_psi]
        prev = u_prev
        rw = np.sqrt([s.r_ds, s.r_da])
        rr = np.sqrt([s.r_rate_ds, s.r_rate_da])
        rate = np.array([s.rate_ds, s.rate_da]) * s.dt
        for k in range(N):
            du = U[:, k] - prev
            res += [rw[0] * (U[0, k] - ds_ref), rw[1] * U[1, k],
                    rr[0] * du[0], rr[1] * du[1]]
            cons += [du[0], du[1]]
            lo += [-rate[0], -rate[1]]
            hi += [rate[0], rate[1]]
            prev = U[:, k]
        res += [math.sqrt(s.slack_l2) * S[i] for i in range(2 * N)]
        inf = np.inf
        for k in range(1, N + 1):
            airspeed = self.model.air_data(X[:, k], wind)[0]
            cons += [X[3, k] - S[k - 1], X[3, k] + S[k - 1], airspeed + S[N + k - 1]]
            lo += [-inf, -s.phi_max, s.v_min]
            hi += [s.phi_max, inf, inf]
        for k in range(N):
            cons += [U[0, k], U[1, k]]
            lo += [s.ds_min, -s.da_max]
            hi += [s.ds_max, s.da_max]
        cons += [S[i] for i in range(2 * N)]
        lo += [0.0] * (2 * N)
        hi += [inf] * (2 * N)
        self._cl, self._cu = np.array(lo, dtype=float), np.array(hi, dtype=float)
        return ca.vertcat(*res), s.slack_l1 * ca.sum1(S), ca.vertcat(*cons), ca.DM(0)

    def _split(self, w: Any) -> tuple[Any, Any, Any]:
        N, iu = self.settings.horizon, self._iu
        X = ca.reshape(w[:iu], NX, N + 1)
        U = ca.reshape(w[iu:iu + NU * N], NU, N)
        return X, U, w[iu + NU * N:]

    def _split_p(self, p: Any) -> tuple[Any, Any, Any, Any, Any, Any, Any]:
        """``p = [x0 (12), P_ref (3N, column-major), psi_ref (N), chi_ref (N), wind (3),
        u_prev (2), ds_ref (1)]``."""
        N = self.settings.horizon
        blocks = [p[i:i + n] for i, n in parameter_layout(N).values()]
        blocks[1] = ca.reshape(blocks[1], 3, N)
        return tuple(blocks)  # type: ignore[return-value]

    def _build(self) -> None:
        s, N = self.settings, self.settings.horizon
        F, FJ = self._interval()
        self._F, self._FJ = F, FJ
        ws, ps = ca.SX.sym("w", self.nw), ca.SX.sym("p", self.np_)
        r, l1, c, _ = self._terms(ws, ps)
        f = ca.dot(r, r) + l1
        Jr, Jc = ca.jacobian(r, ws), ca.jacobian(c, ws)
        # Gauss-Newton Hessian, with a 1e-9 Levenberg-Marquardt term: a full diagonal keeps the
        # pattern fixed and the QP strictly convex; it vanishes with the step at convergence
        H = ca.triu(2.0 * ca.mtimes(Jr.T, Jr)) + REG * ca.SX.eye(self.nw)
        grad = ca.gradient(f, ws)
        terms = ca.Function("nmpc_terms", [ws, ps], [f, grad, H, c, Jc])
        # defects and their Jacobian (MX, interval Function mapped over the horizon)
        w, p = ca.MX.sym("w", self.nw), ca.MX.sym("p", self.np_)
        X, U, _ = self._split(w)
        x0, _, _, _, wind, _, _ = self._split_p(p)
        xf, A, B = FJ.map(N)(X[:, :N], U, ca.repmat(wind, 1, N))
        g = ca.vertcat(X[:, 0] - x0, ca.vec(xf - X[:, 1:]))
        nS = 2 * N
        Ablk = ca.diagcat(*ca.horzsplit(A, NX))
        Bblk = ca.diagcat(*ca.horzsplit(B, NU))
        Jx = ca.vertcat(ca.horzcat(ca.MX.eye(NX), ca.MX(NX, NX * N)),
                        ca.horzcat(Ablk, ca.MX(NX * N, NX))
                        - ca.horzcat(ca.MX(NX * N, NX), ca.MX.eye(NX * N)))
        Ju = ca.vertcat(ca.MX(NX, NU * N), Bblk)
        Jg = ca.horzcat(Jx, Ju, ca.MX(NX * (N + 1), nS))
        fv, gradv, Hv, cv, Jcv = terms(w, p)
        Aqp = ca.vertcat(Jg, Jcv)
        self._P_sp, self._A_sp = Hv.sparsity(), Aqp.sparsity()
        self._ng, self._nc = NX * (N + 1), cv.shape[0]
        self._c_shift = shift_rows([2, 3, 2, 1, 1], N, self._nc)  # c's stage blocks (_terms)
        lin = ca.Function("nmpc_linearize", [w, p],
                          [fv, gradv, g, cv, Hv.nz[:], Aqp.nz[:]],
                          ["w", "p"], ["f", "grad", "g", "c", "Px", "Ax"])
        defects = ca.Function("nmpc_defects", [w, p],
                              [ca.vertcat(X[:, 0] - x0, ca.vec(F.map(N)(X[:, :N], U,
                               ca.repmat(wind, 1, N)) - X[:, 1:]))], ["w", "p"], ["g"])
        # the line search's merit terms at trial points (no Jacobians): cost, defects, c
        merit = ca.Function("nmpc_merit", [w, p],
                            [fv, defects(w, p), ca.densify(cv)], ["w", "p"], ["f", "g", "c"])
        u0 = ca.MX.sym("u", NU)
        roll = F.mapaccum(N)(x0, ca.repmat(u0, 1, N), ca.repmat(wind, 1, N))
        rollout = ca.Function("nmpc_rollout", [p, u0], [roll], ["p", "u"], ["X"])
        self._condensed = s.solver != "ipopt" and s.qp_solver == "daqp"
        # the linearization the SQP iterations call: the QP condensed in the compiled
        # function (DAQP), or the sparse QP's data (OSQP, and IPOPT's final residuals)
        step_lin = (condensed_linearization("nmpc_linearize_condensed", w, p, fv, gradv, g, cv,
                                            Hv, Jcv, A, B, self._cl, self._cu, NX, NU, N)
                    if self._condensed else lin)
        self._lin, self._defects, self._rollout, self._merit = lin, defects, rollout, merit
        self._step_lin = step_lin
        self._compile(F, step_lin, defects, merit)
        self._bufs = [np.zeros(int(step_lin.nnz_out(i))) for i in range(step_lin.n_out())]
        self._gbuf = np.zeros(self._ng)
        self._mbufs = [np.zeros(1), np.zeros(self._ng), np.zeros(self._nc)]
        self._xbuf = np.zeros(NX)
        # the QP's constraint matrix, values replaced in place each iteration (dual residual)
        self._A_csc = sp.csc_matrix((np.zeros(self._A_sp.nnz()), np.array(self._A_sp.row()),
                                     np.array(self._A_sp.colind())), shape=self._A_sp.shape)
        self.problem = self._describe(
            {"interval": F, "interval_jacobian": FJ, "terms": terms, "linearize": lin,
             "step_linearize": step_lin, "defects": defects, "rollout": rollout,
             "merit": merit}, Jcv.sparsity())
        self._cqp: CondensedQP | None = None
        if s.solver == "ipopt":
            self._build_ipopt(w, p, fv, defects(w, p), cv)
        elif s.resolved_hessian != "gauss-newton":  # the Lagrangian's Hessian (nmpc_exact)
            self._cqp = self._exact = ExactHessian(self)
        elif self._condensed:
            self._cqp = CondensedQP(self._P_sp, Jcv.sparsity(), self._ng, s.qp_max_iter,
                                    self._c_shift)
        else:
            self._setup_osqp()

    def _compile(self, F: ca.Function, step_lin: ca.Function, defects: ca.Function,
                 merit: ca.Function) -> None:
        """The native twins of the functions a step calls, or none (the VM; documented)."""
        s = self.settings
        self.compiled = False
        self._lin_native = self._def_native = self._merit_native = self._F_native = None
        if s.compile:
            try:
                from mpc_parafoil.jit import HOST_FLAGS, CompileError, native

                if self._condensed:  # host-only code: this CPU's vector units, -O3
                    try:
                        self._lin_native = native(step_lin, HOST_FLAGS)
                    except CompileError:  # a compiler without -march=native
                        self._lin_native = native(step_lin)
                else:  # the sparse data, which the generated C (-O2) reproduces bit for bit
                    self._lin_native = native(step_lin)
                self._def_native = native(defects)
                self._F_native = native(F)
                if s.solver == "sqp":
                    self._merit_native = native(merit)
                self.compiled = True
            except Exception:  # CompileError, or no compiler: keep the VM (documented)
                self._lin_native = self._def_native = self._merit_native = None
                self._F_native = None

    def _describe(self, functions: dict[str, ca.Function], c_sparsity: ca.Sparsity
                  ) -> NMPCProblem:
        """The public problem description the generated C and the twins read."""
        s, N = self.settings, self.settings.horizon
        return NMPCProblem(
            nx=NX, nu=NU, horizon=N, dt=s.dt, state_names=self.model.state_names,
            state_indices=tuple(range(NX)), input_names=self.model.input_names,
            weights={k: getattr(s, k) for k in (
                "q_along", "q_cross", "q_alt", "q_heading", "r_ds", "r_da", "r_rate_ds",
                "r_rate_da", "terminal_weight", "slack_l1", "slack_l2")},
            n_variables=self.nw, n_parameters=self.np_, n_defects=self._ng,
            n_constraints=self._nc, input_offset=self._iu, parameters=parameter_layout(N),
            functions=functions,
            hessian_sparsity=self._P_sp, jacobian_sparsity=self._A_sp,
            constraint_sparsity=c_sparsity, c_lower=self._cl, c_upper=self._cu,
            condensed=self._condensed, constraint_shift=self._c_shift)

    def _setup_osqp(self) -> None:
        s = self.settings
        nP, nA = self._P_sp, self._A_sp
        rows, cols = np.array(nP.row()), np.array(nP.colind())
        diag = rows == np.repeat(np.arange(nP.shape[1]), np.diff(cols))
        P = sp.csc_matrix((diag.astype(float), rows, cols), shape=nP.shape)
        A = sp.csc_matrix((np.ones(nA.nnz()), np.array(nA.row()), np.array(nA.colind())),
                          shape=nA.shape)
        self._qp = osqp.OSQP()
        m = A.shape[0]
        try:
            self._qp.setup(P, np.zeros(self.nw), A, -np.ones(m), np.ones(m), verbose=False,
                           eps_abs=s.qp_eps, eps_rel=s.qp_eps, max_iter=s.qp_max_iter,
                           polishing=s.polish, warm_starting=True, adaptive_rho=True,
                           time_limit=s.time_limit if s.time_limit > 0 else 1e10)
        except Exception as exc:  # OSQP raises its own exception types
            raise SolverError(f"OSQP setup: expected success, got {exc!r}") from exc

    # ------------------------------------------------------------------ evaluation
    def _linearize(self, w: Array, p: Array) -> list[Array]:
        """Outputs of the SQP's linearization at ``w``: ``(f, grad, g, c, Px, Ax)`` of the
        sparse QP, or :data:`~mpc_parafoil.control.nmpc_qp.CONDENSED_OUTPUTS`."""
        if self._lin_native is not None:
            self._lin_native([w, p], self._bufs)
            return self._bufs
        return [np.asarray(v, dtype=float).ravel(order="F") for v in self._step_lin(w, p)]

    def _defect(self, w: Array, p: Array) -> Array:
        if self._def_native is not None:
            self._def_native([w, p], [self._gbuf])
            return self._gbuf
        return np.asarray(self._defects(w, p), dtype=float).ravel()

    def _interval_end(self, x: Array, u: Array, wind: Array) -> Array:
        """State after one interval from ``x`` at ``u`` (the shift's new last column)."""
        if self._F_native is not None:
            self._F_native([np.ascontiguousarray(x), np.ascontiguousarray(u),
                            np.ascontiguousarray(wind)], [self._xbuf])
            return self._xbuf.copy()
        return np.asarray(self._F(x, u, wind), dtype=float).ravel()

    def _merit_terms(self, w: Array, p: Array) -> tuple[float, float]:
        """Cost and infeasibility ``|g|_1 + |c outside [c_l, c_u]|_1`` at ``w``."""
        if self._merit_native is not None:
            self._merit_native([w, p], self._mbufs)
            f, g, c = self._mbufs
        else:
            f, g, c = (np.asarray(v, dtype=float).ravel() for v in self._merit(w, p))
        return float(f[0]), self._infeasibility(g, c)

    def _infeasibility(self, g: Array, c: Array) -> float:
        viol = np.maximum(self._cl - c, 0.0) + np.maximum(c - self._cu, 0.0)
        return float(np.sum(np.abs(g)) + np.sum(viol))

    def _params(self, x0: npt.ArrayLike, ref_positions: npt.ArrayLike,
                ref_headings: npt.ArrayLike, wind: npt.ArrayLike, u_prev: npt.ArrayLike,
                ref_tracks: npt.ArrayLike | None = None, ds_ref: float | None = None) -> Array:
        N = self.settings.horizon
        ds = self.settings.design_brake if ds_ref is None else ds_ref
        parts = []
        for name, val, shape, unit in (
                ("x0", x0, (NX,), "the model's state"),
                ("ref_positions", ref_positions, (3, N), "NEU positions in m, steps 1..N"),
                ("ref_headings", ref_headings, (N,), "headings in rad"),
                ("ref_tracks", ref_headings if ref_tracks is None else ref_tracks, (N,),
                 "path tracks in rad"),
                ("wind", wind, (3,), "NEU wind in m/s"), ("u_prev", u_prev, (NU,), "inputs"),
                ("ds_ref", ds, (), "a symmetric brake")):
            a = np.asarray(val, dtype=float)
            if name == "ref_positions" and a.shape == (N, 3):
                a = a.T
            if a.shape != shape:
                raise SolverError(f"{name}: expected shape {shape} ({unit}), got {a.shape}")
            parts.append(a.ravel(order="F"))
        return np.concatenate(parts)

    def _initial_guess(self, p: Array, shift: bool) -> Array:
        w = self.initial_guess(p, self._w, shift)
        if self._w is not None and shift:
            self._y = None  # multipliers of the shifted problem are not kept
        return w

    def initial_guess(self, p: Array, previous: Array | None, shift: bool = True) -> Array:
        """The SQP's starting point: from a cold start (``previous`` is ``None``) the rollout
        of the clipped last input, else ``previous`` shifted by one step (``shift``) or as it
        is.

        Parameters
        ----------
        p : (np_,) array
            The parameters (:attr:`problem` ``.parameters``).
        previous : (nw,) array or None
            The previous solution.
        shift : bool
            Shift ``previous`` by one step: the last state extended by one interval of the
            model at the last input, the last input and slacks repeated.
        """
        N, iu = self.settings.horizon, self._iu
        if previous is None:
            u = np.clip(p[-NU - 1:-1], [self.settings.ds_min, -self.settings.da_max],
                        [self.settings.ds_max, self.settings.da_max])
            X = np.asarray(self._rollout(p, u), dtype=float)
            w = np.concatenate([p[:NX], X.ravel(order="F"), np.tile(u, N), np.zeros(2 * N)])
            return w
        w = previous.copy()
        if shift:
            X = w[:iu].reshape(N + 1, NX)
            U = w[iu:iu + NU * N].reshape(N, NU)
            Sl = w[iu + NU * N:].reshape(2, N)
            # the last state is extended by one interval of the model at the last input (not
            # duplicated: a repeated column is a zero displacement, where the course error
            # has no derivative)
            x_end = self._interval_end(X[-1], U[-1], p[NX + 5 * N:NX + 5 * N + 3])
            X = np.vstack([X[1:], x_end[None, :]])
            U = np.vstack([U[1:], U[-1:]])
            Sl = np.hstack([Sl[:, 1:], Sl[:, -1:]])
            w = np.concatenate([X.ravel(), U.ravel(), Sl.ravel()])
        return w

    # ------------------------------------------------------------------ solving
    def solve(self, x0: npt.ArrayLike, ref_positions: npt.ArrayLike,
              ref_headings: npt.ArrayLike, wind: npt.ArrayLike = (0.0, 0.0, 0.0),
              u_prev: npt.ArrayLike = (0.5, 0.0), *, shift: bool = True,
              ref_tracks: npt.ArrayLike | None = None, ds_ref: float | None = None
              ) -> StepResult:
        """One MPC step: build the guess, iterate per ``settings.solver``, return the first input.

        Parameters
        ----------
        x0 : (12,) array
            State now (the model's states and units).
        ref_positions : (3, N) or (N, 3) array
            Reference positions at steps 1..N, NEU, m.
        ref_headings : (N,) array
            Reference angles at steps 1..N, rad (any unwrapping: errors are wrapped): courses
            over ground with ``heading_error="course"`` (default), else headings.
        wind : (3,) array
            Wind over the horizon, NEU, m/s.
        u_prev : (2,) array
            ``[delta_s, delta_a]`` applied over the last step.
        shift : bool
            Shift the previous solution by one step before iterating (closed loop). ``False``
            continues from the previous solution as it is (repeated calls on one problem).
        ref_tracks : (N,) array, optional
            Path track at steps 1..N, rad: the axes of the along- and cross-track errors
            (default: the reference headings, right in still air only).
        ds_ref : float, optional
            Centre of the ``delta_s`` weight (default ``settings.design_brake``); the closed
            loop passes the energy feedforward brake of the guidance.

        Returns
        -------
        StepResult
            ``u = [delta_s, delta_a]``; ``plan`` (N, 2), ``predicted`` (N + 1, 12).

        Raises
        ------
        SolverError
            If an argument has the wrong shape (non-finite values give a fallback instead).
        """
        p = self._params(x0, ref_positions, ref_headings, wind, u_prev, ref_tracks, ds_ref)
        t0 = time.perf_counter()
        if not np.all(np.isfinite(p)):
            return self._fallback(SolveStatus.FAILED, t0, 0, {"reason": "non-finite input"})
        cold = self._w is None
        if self._cqp is not None:  # DAQP's working set: forgotten, or shifted with the guess
            self._cqp.warm_start(cold, shift)
        w = self._initial_guess(p, shift)
        if self.settings.solver == "ipopt":
            return self._solve_ipopt(w, p, t0)
        return self._solve_sqp(w, p, t0, cold)

    def use_osqp(self, solver: osqp.OSQP) -> None:
        """Solve the sparse QP (``qp_solver="osqp"``) with ``solver`` from now on, e.g. one set
        up with the settings of embedded OSQP; it must be set up on :attr:`problem`'s
        patterns.

        Raises
        ------
        SolverError
            If the controller does not solve the sparse QP on OSQP.
        """
        if self.settings.solver == "ipopt" or self._cqp is not None:
            raise SolverError(f"use_osqp: expected a controller with qp_solver='osqp' and an "
                              f"SQP solver, got qp_solver={self.settings.qp_solver!r}, "
                              f"solver={self.settings.solver!r}")
        self._qp = solver

    def reset(self) -> None:
        """Forget the previous solution, multipliers and plan (the next call starts cold)."""
        self._w = self._y = None
        self._plan = None
        if self.settings.solver != "ipopt" and self._cqp is None:
            self._qp.warm_start(x=np.zeros(self.nw), y=np.zeros(self._A_sp.shape[0]))
