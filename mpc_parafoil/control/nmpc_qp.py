"""The NMPC's QP subproblem condensed onto the inputs and slacks, solved with DAQP.

The SQP subproblem of :class:`~mpc_parafoil.control.nmpc.NonlinearMPC` in the step
``d = [dX, dU, dS]`` is

.. math::
    \\min_d \\tfrac12 d^T P d + q^T d \\quad \\text{s.t.} \\quad
    J_g d = -g, \\quad c_l - c \\le J_c d \\le c_u - c

with the shooting constraints ``J_g`` block lower bidiagonal: ``dX_0 = -g_0`` and
``dX_{k+1} = A_k dX_k + B_k dU_k + g_{k+1}`` (``A_k, B_k`` the exact interval Jacobians).
Condensing eliminates the states by that forward recursion, ``dX = T z + t`` with
``z = [dU, dS]``, and leaves a dense, strictly convex QP in ``z`` alone (``2 N`` inputs and
``2 N`` slacks: 80 variables for ``N = 20`` against 332 in the sparse problem):

.. math::
    \\min_z \\tfrac12 z^T P_c z + q_c^T z \\quad \\text{s.t.} \\quad
    l_c \\le A_c z \\le u_c

which the dual active-set solver DAQP solves exactly (to its feasibility tolerances) in a few
tens of active-set iterations, without the ADMM tail of a first-order method. The condensing
is part of the compiled linearization (:func:`condensed_linearization`: CasADi builds ``T``,
``t``, ``P_c``, ``q_c``, ``A_c`` and the shifted bounds from the exact interval Jacobians with
the sparsity of every block, so the generated C touches only structural nonzeros); Python
only calls DAQP and expands ``d = [T z + t, z]``.

The dual residual is that of the full QP's solution: with the shooting multipliers taken from
the state rows of the stationarity (which makes those rows exact), the NLP's stationarity
residual at the linearization point, ``|grad + J_g^T lambda + J_c^T y|_inf``, equals
``|P d + r|_inf`` with ``r`` the condensed QP's own stationarity residual on the ``z`` rows
(zero to rounding for DAQP's exact solution). It is what the sparse OSQP path reports, to the
QP tolerances.

Condensing costs ``O(N^2)`` in the horizon (``T`` is block lower triangular and dense below
the diagonal); at the horizons of this toolkit (N <= 40) that is cheaper than the sparse
problem's KKT factorization.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import daqp
import numpy as np
import numpy.typing as npt
import scipy.sparse as sp

from mpc_parafoil.control.base import SolveStatus, qp_status
from mpc_parafoil.errors import SolverError

__all__ = ["CONDENSED_OUTPUTS", "CondensedQP", "QPResult", "box_rows", "condensed_linearization",
           "shift_rows", "warm_sense"]

Array = npt.NDArray[np.float64]
DAQP_INF = 1e30  # DAQP's "no bound"
DAQP_EQ_REDUCTION_OFF = -1  # keep equality rows as constraints: no allocation in updates
DAQP_ACTIVE, DAQP_LOWER = 1, 2  # DAQP's constraint marks: in the working set, at the lower bound
CONDENSED_OUTPUTS = ("f", "grad", "g", "c", "Px", "Pc", "qc", "Ac", "lc", "uc", "T", "t")
"""Outputs of :func:`condensed_linearization`, in order."""



def condensed_linearization(name: str, w: ca.MX, p: ca.MX, f: ca.MX, grad: ca.MX, g: ca.MX,
                            c: ca.MX, H: ca.MX, Jc: ca.MX, A: ca.MX, B: ca.MX,
                            cl: Array, cu: Array, nx: int, nu: int, horizon: int,
                            extra_inputs: tuple[tuple[str, ca.MX], ...] = (),
                            extra_outputs: tuple[tuple[str, ca.MX], ...] = ()) -> ca.Function:
    """The linearization with the QP condensed onto ``z = [dU, dS]`` (module docstring).

    Parameters
    ----------
    name : str
        Function name.
    w, p : MX
        Decision variables ``[X, U, S]`` and parameters.
    f, grad, g, c : MX
        Cost, its gradient, shooting defects (initial value first) and the inequality rows.
    H : MX
        Upper triangle of the QP Hessian (its nonzeros are output as ``Px``).
    Jc : MX
        Jacobian of ``c``.
    A, B : MX
        Interval Jacobians side by side: ``nx x nx N`` and ``nx x nu N``.
    cl, cu : arrays
        Bounds of ``c`` (infinite where unbounded).
    nx, nu, horizon : int
        Dimensions and the horizon ``N``.
    extra_inputs, extra_outputs : tuples of (name, MX)
        More inputs after ``(w, p)`` (symbols the other arguments depend on) and outputs after
        :data:`CONDENSED_OUTPUTS` (the exact Hessian's multipliers and ``Ax``,
        :mod:`~mpc_parafoil.control.nmpc_exact`).

    Returns
    -------
    casadi.Function
        ``(w, p) ->`` :data:`CONDENSED_OUTPUTS`, all dense: ``Pc`` (nz x nz), ``qc``, ``Ac``
        (nc x nz), ``lc``, ``uc`` (nc), ``T`` (ng x nu N), ``t`` (ng).
    """
    N, nuN = horizon, nu * horizon
    nw, ng = w.shape[0], nx * (horizon + 1)
    nS = nw - ng - nuN
    As, Bs = ca.horzsplit(A, nx), ca.horzsplit(B, nu)
    Tk, tk = ca.MX(nx, nuN), -g[:nx]
    T_rows, t_rows = [Tk], [tk]
    for k in range(N):
        E = ca.horzcat(ca.MX(nx, nu * k), Bs[k], ca.MX(nx, nu * (N - k - 1)))
        Tk = ca.mtimes(As[k], Tk) + E
        tk = ca.mtimes(As[k], tk) + g[nx * (k + 1):nx * (k + 2)]
        T_rows.append(Tk)
        t_rows.append(tk)
    T, t = ca.vertcat(*T_rows), ca.vertcat(*t_rows)
    Tz = ca.horzcat(T, ca.MX(ng, nS))  # the slacks do not enter the dynamics
    P = H + H.T - ca.diag(ca.diag(H))
    Pxx, Pzx, Pzz = P[:ng, :ng], P[ng:, :ng], P[ng:, ng:]
    PzxT = ca.mtimes(Pzx, Tz)
    Pc = ca.mtimes(Tz.T, ca.mtimes(Pxx, Tz)) + PzxT + PzxT.T + Pzz
    qc = ca.mtimes(Tz.T, grad[:ng] + ca.mtimes(Pxx, t)) + grad[ng:] + ca.mtimes(Pzx, t)
    Acx, Acz = Jc[:, :ng], Jc[:, ng:]
    Ac = ca.mtimes(Acx, Tz) + Acz
    shift = ca.mtimes(Acx, t)
    lo = ca.DM(np.where(np.isfinite(cl), cl, -DAQP_INF))
    hi = ca.DM(np.where(np.isfinite(cu), cu, DAQP_INF))
    outs = [f, grad, g, c, H.nz[:], ca.densify(Pc), qc, ca.densify(Ac), lo - c - shift,
            hi - c - shift, ca.densify(T), t]
    outs += [o for _, o in extra_outputs]
    return ca.Function(name, [w, p, *(v for _, v in extra_inputs)],
                       [ca.densify(o) for o in outs], ["w", "p", *(k for k, _ in extra_inputs)],
                       [*CONDENSED_OUTPUTS, *(k for k, _ in extra_outputs)])


@dataclass(frozen=True)
class QPResult:
    """Solution of one QP subproblem.

    Attributes
    ----------
    status : SolveStatus
        ``SOLVED`` when the QP solver reports an optimal solution, else why not.
    d : (nw,) array or None
        Step in ``w`` (``None`` unless solved).
    y : array or None
        Multipliers (DAQP: of the condensed QP's rows, ``J_c``'s rows; OSQP's sign convention,
        positive at an active upper bound), ``None`` unless solved.
    dual_residual : float
        Stationarity residual of the NLP at the linearization point with the QP's multipliers
        (module docstring).
    iterations : int
        Active-set iterations.
    exitflag : int
        DAQP's own exit flag.
    """

    status: SolveStatus
    d: Array | None
    y: Array | None
    dual_residual: float
    iterations: int
    exitflag: int


class CondensedQP:
    """Solve the condensed QP of :func:`condensed_linearization`'s outputs with DAQP.

    Rows of ``J_c`` that bound a single variable of ``z`` with coefficient 1 (the input box,
    ``S >= 0``) go to DAQP as simple bounds, which it handles without a row of its
    constraint matrix; the structure is read off the sparsity once (a bound row whose
    coefficient is not 1 at a solve fails that solve, which does not happen for the box and
    slack rows, whose derivative is 1 by construction).

    One DAQP workspace is set up at construction (placeholder data: ``H = I``, zero rows,
    infinite bounds) and updated in place with every QP: the same calls, on the same memory
    layouts, as the generated C (``mpc_parafoil/codegen/nmpc_daqp_c.py``), which condenses the
    same QP stage by stage (equal to rounding) and therefore reproduces these solves.

    Each solve starts DAQP from a working set (its ``sense`` marks, :func:`warm_sense`): the
    constraints with a nonzero multiplier in the previous solve, at the bound its sign says;
    :meth:`warm_start` shifts that set by one interval with the primal guess (each row takes
    the mark of its ``shift`` row, the same constraint one stage later) or forgets it (a cold
    start: all constraints inactive). DAQP drops what does not belong to the new optimum, so
    the solution is the same; only the active-set iterations are fewer.

    Parameters
    ----------
    P_sparsity : casadi.Sparsity
        Pattern of the upper-triangular Hessian ``P`` (nw x nw), whose nonzeros are ``Px``.
    Jc_sparsity : casadi.Sparsity
        Pattern of ``J_c`` (nc x nw).
    ng : int
        Number of shooting constraints (states in ``w``: ``nx (N + 1)``).
    iter_limit : int
        DAQP iteration budget.
    shift : int array, optional
        For each row of ``J_c``, the row whose mark it takes when the working set is shifted
        (:func:`shift_rows`); default: each row its own.
    """

    def __init__(self, P_sparsity: ca.Sparsity, Jc_sparsity: ca.Sparsity, ng: int,
                 iter_limit: int, shift: npt.ArrayLike | None = None) -> None:
        self.nw = int(P_sparsity.shape[1])
        self.iter_limit = iter_limit
        self.box, self.gen = box_rows(Jc_sparsity, ng)
        nz, nc = self.nw - ng, int(Jc_sparsity.shape[0])
        self.rows = np.concatenate([self.box, self.gen])
        rows, colind = np.array(P_sparsity.row()), np.array(P_sparsity.colind())
        self._P = sp.csc_matrix((np.zeros(len(rows)), rows, colind), shape=P_sparsity.shape)
        cols = np.repeat(np.arange(self.nw), np.diff(colind))
        self._diag = np.flatnonzero(rows == cols)
        self._diag_at = rows[self._diag]
        self._sense = np.zeros(nc, dtype=np.intc)
        succ = np.arange(nc) if shift is None else np.asarray(shift, dtype=np.intp)
        if succ.shape != (nc,) or np.any((succ < 0) | (succ >= nc)):
            raise SolverError(f"CondensedQP shift: expected {nc} rows of J_c, got {succ!r}")
        pos = np.empty(nc, dtype=np.intp)
        pos[self.rows] = np.arange(nc)
        self.shift = pos[succ[self.rows]]  # in DAQP's row order
        self._model = daqp.Model()
        self._model.settings = {"iter_limit": iter_limit, "eq_reduction": DAQP_EQ_REDUCTION_OFF}
        flag, _ = self._model.setup(np.eye(nz), np.zeros(nz), np.zeros((len(self.gen), nz)),
                                    np.full(nc, DAQP_INF), np.full(nc, -DAQP_INF), self._sense)
        if flag < 0:
            raise SolverError(f"DAQP setup: expected a non-negative exit flag, got {flag}")

    def warm_start(self, cold: bool, shift: bool = True) -> None:
        """Before a step: forget the working set (``cold``), else shift it by one interval
        (``shift``) or keep it."""
        if cold:
            self._sense[:] = 0
        elif shift:
            self._sense[:] = self._sense[self.shift]

    def solve(self, outs: list[Array]) -> QPResult:
        """Solve the QP given the buffers of :data:`CONDENSED_OUTPUTS` (``Pc`` and ``Ac``
        column-major, as CasADi returns them)."""
        _f, _grad, _g, _c, Px, Pcv, qc, Acv, lc, uc, Tv, t = outs
        nz, nc = len(qc), len(lc)
        Ac = Acv.reshape(nc, nz, order="F")
        box, gen, rows = self.box, self.gen, self.rows
        if box.size and not np.all(Ac[box, np.arange(nz)] == 1.0):
            self._sense[:] = 0
            return QPResult(SolveStatus.FAILED, None, None, float("nan"), 0, 0)
        # H as the C passes it: the column-major buffer read row by row (P_c^T = P_c)
        flag = self._model.update(H=Pcv.reshape(nz, nz), f=qc, A=np.ascontiguousarray(Ac[gen]),
                                  bupper=uc[rows], blower=lc[rows], sense=self._sense)
        if flag < 0:
            self._sense[:] = 0
            return QPResult(qp_status("daqp", int(flag)), None, None,
                            float("nan"), 0, int(flag))
        z, _fv, flag, info = self._model.solve()
        its = int(info.get("iterations", 0))
        status = qp_status("daqp", int(flag))
        self._sense[:] = 0
        if status is not SolveStatus.SOLVED or not np.all(np.isfinite(z)):
            bad = status if status is not SolveStatus.SOLVED else SolveStatus.FAILED
            return QPResult(bad, None, None, float("nan"), its, int(flag))
        z = np.asarray(z, dtype=float)
        yc = np.empty(nc)
        yc[rows] = info["lam"]
        self._sense[:] = warm_sense(np.asarray(info["lam"], dtype=float))
        ng = len(t)
        T = Tv.reshape(ng, -1, order="F")
        d = np.concatenate([T @ z[:T.shape[1]] + t, z])
        # P d from the upper triangle: P = U + U' - diag(U)
        self._P.data[:] = Px
        Pd = self._P @ d + self._P.T @ d
        Pd[self._diag_at] -= Px[self._diag] * d[self._diag_at]
        # NLP stationarity with the QP's multipliers: -P d on the state rows, r - P d on z's
        # (r: the condensed QP's own stationarity residual)
        Pd[ng:] -= Pcv.reshape(nz, nz, order="F") @ z + qc + Ac.T @ yc
        return QPResult(SolveStatus.SOLVED, d, yc, float(np.max(np.abs(Pd))), its, int(flag))


def warm_sense(lam: Array) -> npt.NDArray[np.intc]:
    """DAQP's ``sense`` marks of a working set from the multipliers ``lam`` of a solve:
    active at the upper bound where ``lam > 0``, at the lower where ``lam < 0``, inactive where
    zero (the rule of the generated C).

    Parameters
    ----------
    lam : array
        DAQP's multipliers, in its row order.
    """
    return np.where(lam > 0.0, DAQP_ACTIVE,
                    np.where(lam < 0.0, DAQP_ACTIVE | DAQP_LOWER, 0)).astype(np.intc)


def shift_rows(blocks: list[int], horizon: int, n_rows: int) -> npt.NDArray[np.intp]:
    """For each row of ``c``, the same constraint one stage later (the last stage: itself):
    the rows of a working set shifted by one interval, as the primal guess is.

    Parameters
    ----------
    blocks : list of int
        ``c`` as consecutive blocks, each of ``horizon`` stages of that many rows.
    horizon : int
        Stages per block.
    n_rows : int
        Rows of ``c`` (checked against the blocks).

    Raises
    ------
    SolverError
        If the blocks do not make ``n_rows`` rows.
    """
    if sum(blocks) * horizon != n_rows:
        raise SolverError(f"shift_rows: expected blocks of {n_rows} rows, got "
                          f"{sum(blocks)} x {horizon}")
    out, start = [], 0
    for per in blocks:
        k = np.minimum(np.arange(horizon) + 1, horizon - 1)
        out.append((start + per * k[:, None] + np.arange(per)[None, :]).ravel())
        start += per * horizon
    return np.concatenate(out).astype(np.intp)


def box_rows(Jc_sparsity: ca.Sparsity, ng: int) -> tuple[npt.NDArray[np.intp],
                                                          npt.NDArray[np.intp]]:
    """Rows of ``J_c`` that DAQP takes as simple bounds of ``z``, and the general rows.

    A row qualifies when its only structural nonzero is in a column of ``z`` (after the ``ng``
    state columns); when every variable of ``z`` has one (the first, if several), those are the
    simple bounds ``box[j]`` of ``z_j``, else there are none.

    Parameters
    ----------
    Jc_sparsity : casadi.Sparsity
        Pattern of ``J_c`` (nc x nw).
    ng : int
        Number of state entries in ``w``.

    Returns
    -------
    box : (nz,) or (0,) int array
        The bound row of each ``z_j``.
    gen : int array
        The other rows, in order.
    """
    nw, nc = int(Jc_sparsity.shape[1]), int(Jc_sparsity.shape[0])
    jr = np.array(Jc_sparsity.row())
    jcol = np.repeat(np.arange(nw), np.diff(Jc_sparsity.colind()))
    counts = np.bincount(jr, minlength=nc)
    single = {int(r): int(c) - ng for r, c in zip(jr, jcol, strict=True)
              if counts[r] == 1 and c >= ng}
    first: dict[int, int] = {}
    for r, zc in sorted(single.items()):
        first.setdefault(zc, r)
    nz = nw - ng
    if sorted(first) == list(range(nz)):  # every z has one: DAQP's simple bounds
        box = np.array([first[j] for j in range(nz)], dtype=np.intp)
        return box, np.setdiff1d(np.arange(nc), box).astype(np.intp)
    return np.zeros(0, dtype=np.intp), np.arange(nc, dtype=np.intp)
