"""The exact Hessian of the NMPC's Lagrangian for the SQP (``NMPCSettings.hessian="exact"``).

The Gauss-Newton Hessian ``2 J_r' J_r`` of :class:`~mpc_parafoil.control.nmpc.NonlinearMPC`
leaves out the curvature of the residuals (the course term ``atan2`` of each interval's
displacement above all) and of the dynamics. On ``bench/nmpc.py``'s problems that makes the
Gauss-Newton SQP contract slowly or oscillate (full steps that flip sign, a halved step then
jumping close to the optimum): 14 to more than 50 iterations to the KKT tolerance. Newton's
Hessian of the Lagrangian

.. math::
    \\nabla^2_{ww} L = \\nabla^2 f + \\textstyle\\sum_k \\lambda_{k+1}^T \\nabla^2_{(x,u)}
    F(x_k, u_k) + \\sum_j y_j \\nabla^2 c_j

(``lambda`` the shooting constraints' multipliers, ``y`` those of ``c``, both from the previous
QP; CasADi's forward-over-adjoint derivatives of the interval, mapped over the horizon) gives the
quadratic local convergence of SQP instead.

The QP stays the condensed one on DAQP (:mod:`~mpc_parafoil.control.nmpc_qp`), which needs a
positive definite condensed Hessian ``P_c``. Away from the optimum ``P_c`` may be indefinite;
a Levenberg shift of the inputs and slacks, ``P + delta diag(0, I)`` (so
``P_c + delta I``, with ``delta`` the smallest that puts the least eigenvalue of ``P_c`` at
``EIG_FLOOR`` times the larger of its largest and 1), makes it definite where DAQP's
Cholesky factorization of it fails; where ``P_c`` is definite already (on all of the bench's
problems, from their first iterations) nothing changes and Newton's convergence is kept. The
shift is applied to ``Px`` too, so the dual residual and the line search see the Hessian the QP
solved with.

``hessian="euler"`` keeps Gauss-Newton for the cost and replaces the interval's second
derivatives by one Euler step's, ``dt lambda_{k+1}' d^2 f(x_k, u_k)`` with ``f`` the model's
``dynamics`` (:func:`euler_hessian`: no second derivatives through the RK4 sub-steps, a cheaper
linearization): a linear local rate of 0.16-0.18 on the bench's problems, enough for an RTI
that contracts where the Gauss-Newton one does not.

The shooting multipliers are not a DAQP output (the condensed QP has no state rows): they
follow from the state rows of the full QP's stationarity, ``J_{g,x}^T lambda =
-(P d + grad + J_c^T y)_x``, a square, triangular system (``J_{g,x}`` is block lower
bidiagonal with identity blocks on its diagonal).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
import numpy.typing as npt
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from mpc_parafoil.control.nmpc_qp import CondensedQP, QPResult, condensed_linearization
from mpc_parafoil.model import INPUT_NAMES, STATE_NAMES

Controller = Any
"""The controller these functions serve, :class:`~mpc_parafoil.control.nmpc.NonlinearMPC`
(typed loosely: ``control/nmpc.py`` imports this module, so it does not import that one)."""

__all__ = ["EIG_FLOOR", "ExactHessian", "euler_hessian", "exact_linearization",
           "gauss_newton_rate", "interval_hessian"]

Array = npt.NDArray[np.float64]
NX, NU = len(STATE_NAMES), len(INPUT_NAMES)
EIG_FLOOR = 1e-8  # least eigenvalue of the shifted P_c, relative to its largest
DAQP_NONCONVEX = -5  # DAQP's exit flag for an indefinite Hessian (its own Cholesky fails)
REG = 1e-9  # the Gauss-Newton path's diagonal term, kept (a full diagonal in the pattern)


def interval_hessian(F: ca.Function) -> ca.Function:
    """``(xu, wind, lam) -> triu(d^2 (lam' F(x, u, wind)) / d(x, u)^2)``, ``(nx + nu)^2``,
    with ``xu = [x; u]``.

    Parameters
    ----------
    F : casadi.Function
        The interval ``(x, u, wind) -> x_next``.
    """
    xu, wd, lam = ca.MX.sym("xu", NX + NU), ca.MX.sym("wind", 3), ca.MX.sym("lam", NX)
    H, _ = ca.hessian(ca.dot(lam, F(xu[:NX], xu[NX:], wd)), xu)
    return ca.Function("nmpc_interval_hessian", [xu, wd, lam], [ca.triu(H)])


def euler_hessian(f: ca.Function, dt: float) -> ca.Function:
    """``(xu, wind, lam) -> triu(dt d^2 (lam' f(x, u, wind)) / d(x, u)^2)``: the interval's
    curvature by one Euler step from its start (``hessian="euler"``), from the model's
    ``dynamics`` ``f`` alone (no second derivatives through the RK4 sub-steps).

    Parameters
    ----------
    f : casadi.Function
        The model's ``dynamics(x, u, wind) -> xdot``.
    dt : float
        The interval, s.
    """
    xu, wd, lam = ca.SX.sym("xu", NX + NU), ca.SX.sym("wind", 3), ca.SX.sym("lam", NX)
    H, _ = ca.hessian(dt * ca.dot(lam, f(xu[:NX], xu[NX:], wd)), xu)
    return ca.Function("nmpc_euler_hessian", [xu, wd, lam], [ca.triu(H)])


def _dynamics_hessian(HF: ca.Function, X: ca.MX, U: ca.MX, wind: ca.MX, lam: ca.MX, nw: int,
                      horizon: int) -> ca.MX:
    """Upper triangle of ``sum_k HF(x_k, u_k, wind, lam_{k+1})`` in all of ``w`` (nw x nw)."""
    N = horizon
    Hs = HF.map(N)(ca.vertcat(X[:, :N], U), ca.repmat(wind, 1, N),
                   ca.reshape(lam[NX:NX * (N + 1)], NX, N))
    blocks = ca.horzsplit(Hs, NX + NU)
    Hxx = ca.diagcat(*[b[:NX, :NX] for b in blocks], ca.MX(NX, NX))
    Hxu = ca.diagcat(*[b[:NX, NX:] for b in blocks])
    nS = nw - NX * (N + 1) - NU * N
    top = ca.horzcat(Hxx, ca.vertcat(Hxu, ca.MX(NX, NU * N)), ca.MX(NX * (N + 1), nS))
    mid = ca.horzcat(ca.MX(NU * N, NX * (N + 1)), ca.diagcat(*[b[NX:, NX:] for b in blocks]),
                     ca.MX(NU * N, nS))
    return ca.vertcat(top, mid, ca.MX(nS, nw))


def _shooting_jacobian(A: ca.MX, B: ca.MX, horizon: int, nS: int) -> ca.MX:
    """``J_g`` of the defects from the interval Jacobians (as the controller builds it)."""
    N = horizon
    Jx = ca.vertcat(ca.horzcat(ca.MX.eye(NX), ca.MX(NX, NX * N)),
                    ca.horzcat(ca.diagcat(*ca.horzsplit(A, NX)), ca.MX(NX * N, NX))
                    - ca.horzcat(ca.MX(NX * N, NX), ca.MX.eye(NX * N)))
    Ju = ca.vertcat(ca.MX(NX, NU * N), ca.diagcat(*ca.horzsplit(B, NU)))
    return ca.horzcat(Jx, Ju, ca.MX(NX * (N + 1), nS))


def exact_linearization(mpc: Controller) -> tuple[ca.Function, ca.Sparsity, ca.Sparsity]:
    """The condensed linearization of ``mpc`` with the Lagrangian's exact Hessian:
    ``(w, p, lam) ->`` :data:`~mpc_parafoil.control.nmpc_qp.CONDENSED_OUTPUTS` and ``Ax``
    (the nonzeros of ``[J_g; J_c]`` in ``mpc.problem.jacobian_sparsity``), with ``lam`` the
    multipliers ``[lambda (nx (N + 1)), y (n_c)]``; the pattern of the upper triangle whose
    nonzeros are ``Px``, and that of ``J_c``."""
    s = mpc.settings
    N, nw, ng = s.horizon, mpc.nw, NX * (s.horizon + 1)
    ws, ps = ca.SX.sym("w", nw), ca.SX.sym("p", mpc.np_)
    r, l1, c, _ = mpc._terms(ws, ps)
    ys = ca.SX.sym("y", c.shape[0])
    f = ca.dot(r, r) + l1
    euler = s.resolved_hessian == "euler"  # Gauss-Newton for the cost, Euler for the dynamics
    Jr = ca.jacobian(r, ws)
    Hf = 2.0 * ca.mtimes(Jr.T, Jr) if euler else ca.hessian(f + ca.dot(ys, c), ws)[0]
    terms = ca.Function("nmpc_terms_exact", [ws, ps, ys],
                        [f, ca.gradient(f, ws), ca.triu(Hf) + REG * ca.SX.eye(nw), c,
                         ca.jacobian(c, ws)])
    HF = euler_hessian(mpc.model.dynamics, s.dt) if euler else interval_hessian(mpc._F)
    w, p, lam = ca.MX.sym("w", nw), ca.MX.sym("p", mpc.np_), ca.MX.sym("lam", ng + c.shape[0])
    X, U, _ = mpc._split(w)
    x0, _, _, _, wind, _, _ = mpc._split_p(p)
    xf, A, B = mpc._FJ.map(N)(X[:, :N], U, ca.repmat(wind, 1, N))
    g = ca.vertcat(X[:, 0] - x0, ca.vec(xf - X[:, 1:]))
    fv, gradv, Hv, cv, Jcv = terms(w, p, lam[ng:])
    H = Hv + _dynamics_hessian(HF, X, U, wind, lam[:ng], nw, N)
    Aqp = ca.vertcat(_shooting_jacobian(A, B, N, 2 * N), Jcv)
    if Aqp.sparsity() != mpc._A_sp:
        Aqp = ca.project(Aqp, mpc._A_sp)
    name = "nmpc_linearize_" + ("euler" if euler else "exact")
    fun = condensed_linearization(name, w, p, fv, gradv, g, cv, H, Jcv, A, B, mpc._cl, mpc._cu,
                                  NX, NU, N, (("lam", lam),), (("Ax", Aqp.nz[:]),))
    return fun, H.sparsity(), Jcv.sparsity()


class ExactHessian(CondensedQP):
    """The condensed QP on DAQP with the exact Hessian (module docstring): the linearization
    (compiled when the controller compiles its own), the Levenberg shift, the multipliers.

    Attributes
    ----------
    lam : array
        Multipliers ``[lambda, y]`` of the last QP (zero from a cold start; shifted by one
        stage with the primal guess).
    delta : float
        The Levenberg ``delta`` of the last :meth:`solve` (0 where none was needed).
    """

    def __init__(self, mpc: Controller) -> None:
        s = mpc.settings
        self.function, P_sp, Jc_sp = exact_linearization(mpc)
        self.ng, self.nc = NX * (s.horizon + 1), len(mpc._cl)
        super().__init__(P_sp, Jc_sp, self.ng, s.qp_max_iter, mpc._c_shift)
        self.P_sparsity = P_sp
        self.native: Any = None
        if s.compile:
            try:
                from mpc_parafoil.jit import native

                self.native = native(self.function)
            except Exception:  # no compiler: CasADi's VM (as the controller's own functions)
                self.native = None
        self._bufs = [np.zeros(int(self.function.nnz_out(i)))
                      for i in range(self.function.n_out())]
        # J_{g,x}' and J_{c,x}' with fixed patterns, their values gathered from Ax
        A_sp, ng = mpc._A_sp, self.ng
        A = sp.csc_matrix((np.arange(1.0, A_sp.nnz() + 1.0), np.array(A_sp.row()),
                           np.array(A_sp.colind())), shape=A_sp.shape)
        self._JgT, self._JcT = A[:ng, :ng].T.tocsc(), A[ng:, :ng].T.tocsc()
        self._g_at = self._JgT.data.astype(np.intp) - 1
        self._c_at = self._JcT.data.astype(np.intp) - 1
        self._zdiag = self._diag[self._diag_at >= self.ng]  # Px's diagonal of z = [dU, dS]
        self._lam_shift = np.concatenate([
            np.minimum(np.arange(s.horizon + 1) + 1, s.horizon).repeat(NX) * NX
            + np.tile(np.arange(NX), s.horizon + 1), self.ng + np.asarray(mpc._c_shift)])
        self.lam = np.zeros(self.ng + self.nc)
        self.delta = 0.0

    def warm_start(self, cold: bool, shift: bool = True) -> None:
        """The working set (:meth:`CondensedQP.warm_start`) and the multipliers: forgotten
        (``cold``), shifted by one stage (``shift``) or kept."""
        super().warm_start(cold, shift)
        if cold:
            self.lam[:] = 0.0
        elif shift:
            self.lam[:] = self.lam[self._lam_shift]

    def linearize(self, w: Array, p: Array) -> list[Array]:
        """The outputs at ``w`` with :attr:`lam` (:meth:`solve` shifts ``P_c`` and ``Px`` where
        DAQP finds ``P_c`` indefinite; module docstring)."""
        if self.native is not None:
            self.native([w, p, self.lam], self._bufs)
            outs = [b.copy() for b in self._bufs]
        else:
            outs = [np.asarray(v, dtype=float).ravel(order="F")
                    for v in self.function(w, p, self.lam)]
        self.delta = 0.0
        return outs

    def _shift(self, outs: list[Array]) -> None:
        """The Levenberg shift of ``P_c`` and ``Px`` to a definite condensed Hessian (only
        where DAQP's factorization found ``P_c`` indefinite: the eigenvalues of a matrix of
        this size cost more than the rest of the step, in LAPACK on a loaded machine up to
        80 ms at N = 40)."""
        nz = len(outs[6])
        Pc = outs[5].reshape(nz, nz, order="F")
        ev = np.linalg.eigvalsh(0.5 * (Pc + Pc.T))
        self.delta = max(0.0, EIG_FLOOR * max(ev[-1], 1.0) - ev[0])
        outs[5][::nz + 1] += self.delta
        outs[4][self._zdiag] += self.delta

    def solve(self, outs: list[Array]) -> QPResult:
        """Solve the QP of :meth:`linearize`'s outputs and keep its multipliers: ``y`` of
        ``c``, and ``lambda`` of the shooting constraints from the state rows of the
        stationarity at the step."""
        res = super().solve(outs[:-1])
        if res.exitflag == DAQP_NONCONVEX:  # P_c indefinite: shift it and solve again
            self._shift(outs)
            res = super().solve(outs[:-1])
        if res.d is None or res.y is None:
            return res
        ng, Ax = self.ng, outs[-1]
        self._JgT.data[:] = Ax[self._g_at]
        self._JcT.data[:] = Ax[self._c_at]
        self._P.data[:] = outs[4]
        P, d = self._P, res.d
        Pd = P @ d + P.T @ d - P.diagonal() * d
        rhs = -(Pd[:ng] + outs[1][:ng] + self._JcT @ res.y)
        self.lam[:ng] = spla.spsolve(self._JgT, rhs)
        self.lam[ng:] = res.y
        return res



def gauss_newton_rate(gauss_newton: Controller, exact: ExactHessian, w: Array, p: Array,
                      active_tol: float = 1e-9) -> float:
    """Local rate of the full-step Gauss-Newton iteration (RTI on a fixed problem) at an
    optimum ``w``: the spectral radius of ``I - G^{-1} E`` on the null space of the active rows
    of the condensed QP, ``G`` and ``E`` the condensed Gauss-Newton and exact Hessians there
    (``exact``'s multipliers, those of its last solve at ``w``). Below 1 the iterates contract
    at this rate; above 1 they do not converge to ``w``.

    Parameters
    ----------
    gauss_newton : NonlinearMPC
        A controller with the Gauss-Newton condensed linearization of the same problem.
    exact : ExactHessian
        The exact-Hessian QP that solved at ``w`` (:attr:`ExactHessian.lam`).
    w, p : arrays
        The optimum and the parameters.
    active_tol : float
        ``|y|`` above which a row of ``c`` counts as active.
    """
    outs = [np.asarray(v, dtype=float).ravel(order="F")
            for v in exact.function(w, p, exact.lam)]
    nz = len(outs[6])
    E = outs[5].reshape(nz, nz, order="F")
    Ac = outs[7].reshape(-1, nz, order="F")[np.abs(exact.lam[exact.ng:]) > active_tol]
    G = np.array(gauss_newton._linearize(w, p)[5]).reshape(nz, nz, order="F")
    Z = np.eye(nz)
    if Ac.shape[0]:
        _, sv, vt = np.linalg.svd(Ac)
        Z = vt[int(np.sum(sv > 1e-10 * max(sv[0], 1.0))):].T
    Gz, Ez = Z.T @ G @ Z, Z.T @ E @ Z
    return float(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(Gz, Gz - Ez)))))
