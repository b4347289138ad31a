"""The heading MPC's QP condensed onto the inputs, and its Python twin of the generated C.

:class:`~mpc_parafoil.control.lmpc.LinearMPC` solves a sparse QP in ``z = [x_1..x_N, u_0..u_N-1]``
with the dynamics as equality rows. Eliminating the states through those rows,

.. math::
    z = E\\,U + z_0(v), \\qquad
    \\min_U \\tfrac12 U^T (E^T P E) U + (E^T (q(v) + P z_0(v)))^T U
    \\quad \\text{s.t.} \\quad l_{in}(v) - A_{in} z_0(v) \\le A_{in} E\\, U
    \\le u_{in}(v) - A_{in} z_0(v)

with ``v = [x, psi_ref, u_prev]``, gives the same minimiser with ``N`` variables and ``2 N`` rows
instead of ``5 N`` and ``7 N``: on OSQP one iteration costs about a tenth (measured:
``docs/codegen.md``). :class:`CondensedQP` builds it from the controller's own matrices and
:meth:`LinearMPC.qp_vectors` (no second copy of the cost); :class:`CondensedLinearMPC` steps it
in Python exactly as the generated library does in C (same OSQP settings, same warm start, same
fallbacks), so the C can be checked to rounding.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import numpy.typing as npt
import osqp
import scipy.sparse as sp

from mpc_parafoil.codegen.common import CodegenError, affine_map
from mpc_parafoil.control.base import SolveStatus, StepResult, qp_status, shift_plan
from mpc_parafoil.control.lmpc import NX, LateralStep, LinearMPC, LinearMPCSettings
from mpc_parafoil.errors import SolverError

__all__ = ["CondensedLinearMPC", "CondensedQP"]

Array = npt.NDArray[np.float64]


class CondensedQP:
    """The QP of a :class:`LinearMPC` with the states eliminated (see the module docstring).

    Parameters
    ----------
    mpc : LinearMPC
        The controller whose QP is condensed.

    Attributes
    ----------
    P : (N, N) sparse
        Upper triangle of the condensed Hessian.
    A : (m_in, N) sparse
        The inequality rows on ``U``.
    vectors : tuple of (c, M)
        ``[q; l; u](v) = c + M v`` of the condensed QP, ``v = [x, psi_ref, u_prev]``.
    expand : tuple of (c, M)
        ``z(v, U) = c + M [v; U]``: the full sparse-QP variable.
    shift : (N, nz) array
        The warm start ``U_ws = S z`` from the previous full solution (LinearMPC's shift).
    """

    def __init__(self, mpc: LinearMPC) -> None:
        self.mpc = mpc
        s = mpc.settings
        N = s.horizon
        nv = NX + N + 1
        P = mpc.problem.P.toarray()
        A = mpc.problem.A.toarray()
        nz, iu = P.shape[0], mpc.problem.input_offset

        def full(v: Array) -> Array:
            q, l, u = mpc.qp_vectors(v[:NX], v[NX:NX + N], float(v[-1]))
            return np.concatenate([q, l, u])

        c, M = affine_map(full, nv, what="LinearMPC.qp_vectors")
        m = A.shape[0]
        lc, lM = c[nz:nz + m], M[nz:nz + m]
        uc, uM = c[nz + m:], M[nz + m:]
        eq = np.all(lM == uM, axis=1) & (lc == uc)
        AX, AU = A[eq][:, :iu], A[eq][:, iu:]
        if AX.shape[0] != AX.shape[1] or np.linalg.matrix_rank(AX) < iu:
            raise CodegenError(f"LinearMPC QP: expected {iu} independent equality rows in the "
                               f"states, got {AX.shape[0]} of rank {np.linalg.matrix_rank(AX)}")
        if np.any(A[~eq][:, :iu] != 0.0):
            raise CodegenError("LinearMPC QP: expected inequality rows on the inputs only, got "
                               "rows involving the states")
        T = np.linalg.inv(AX)
        E = np.vstack([-T @ AU, np.eye(N)])
        # z0(v) = [T b(v); 0], b the right-hand side of the equality rows
        z0c = np.concatenate([T @ lc[eq], np.zeros(N)])
        z0M = np.vstack([T @ lM[eq], np.zeros((N, nv))])
        Ain = A[~eq][:, iu:]
        Ain_full = A[~eq]
        qc = E.T @ (c[:nz] + P @ z0c)
        qM = E.T @ (M[:nz] + P @ z0M)
        off_c, off_M = Ain_full @ z0c, Ain_full @ z0M
        self.vectors = (np.concatenate([qc, lc[~eq] - off_c, uc[~eq] - off_c]),
                        np.vstack([qM, lM[~eq] - off_M, uM[~eq] - off_M]))
        self.expand = (z0c, np.hstack([z0M, E]))
        Pc = E.T @ P @ E
        self.P = sp.csc_matrix(np.triu(0.5 * (Pc + Pc.T)))
        self.A = sp.csc_matrix(Ain)
        _, S = affine_map(mpc.shifted, nz, what="LinearMPC shift")
        self.shift = S[iu:]
        self.n, self.m, self.nz, self.nv = N, Ain.shape[0], nz, nv
        for arr in (*self.vectors, *self.expand, self.shift):
            arr[np.abs(arr) < 1e-300] = 0.0

    def qp_vectors(self, v: Array) -> tuple[Array, Array, Array]:
        """``(q, l, u)`` of the condensed QP for ``v = [x, psi_ref, u_prev]``.

        Parameters
        ----------
        v : (4 + N + 1,) array
            State (rad, rad/s), heading reference at steps 1..N (rad), last ``delta_a``.
        """
        c, M = self.vectors
        out = c + M @ v
        return out[:self.n], out[self.n:self.n + self.m], out[self.n + self.m:]

    def full(self, v: Array, U: Array) -> Array:
        """The sparse QP's ``z = [x_1..x_N, U]`` for the parameters ``v`` and inputs ``U``.

        Parameters
        ----------
        v : (4 + N + 1,) array
            As in :meth:`qp_vectors`.
        U : (N,) array
            ``delta_a`` at steps 0..N-1.
        """
        c, M = self.expand
        return c + M @ np.concatenate([v, U])


CHECK_TERMINATION = 10
"""OSQP iterations between termination checks in the library (OSQP's default 25 makes 25 the
least number of iterations; measured in ``docs/codegen.md``)."""
RHO = 0.3
"""The library's fixed ADMM step ``rho`` (measured in ``docs/codegen.md``)."""


def embedded_settings(settings: LinearMPCSettings) -> dict[str, Any]:
    """OSQP settings of the generated library: the controller's tolerances and iteration budget,
    no polishing and a fixed ``rho`` (embedded mode 1 has neither polishing nor
    refactorization), :data:`RHO` and :data:`CHECK_TERMINATION`.

    Parameters
    ----------
    settings : LinearMPCSettings
        Controller settings.
    """
    return {"verbose": False, "eps_abs": settings.eps_abs, "eps_rel": settings.eps_rel,
            "max_iter": settings.max_iter, "warm_starting": True, "polishing": False,
            "adaptive_rho": 0, "rho": RHO,
            "check_termination": CHECK_TERMINATION}


class CondensedLinearMPC(LateralStep):
    """The generated library's step in Python: the condensed QP on OSQP, embedded settings.

    Same interface as :class:`LinearMPC` (``step``, ``solve``, ``reset``, ``settings``,
    ``fallbacks``),
    so the autopilots can fly it; its commands equal the C library's to rounding.

    Parameters
    ----------
    mpc : LinearMPC
        The controller whose QP is condensed.

    Attributes
    ----------
    qp : CondensedQP
        The condensed QP.
    solver : osqp.OSQP
        Its OSQP solver with the embedded settings (the code generator emits it).
    """

    def __init__(self, mpc: LinearMPC) -> None:
        self.mpc = mpc
        self.settings = mpc.settings
        self.qp = qp = CondensedQP(mpc)
        self.solver = osqp.OSQP()
        q, l, u = qp.qp_vectors(np.zeros(qp.nv))
        try:
            self.solver.setup(qp.P, q, qp.A, l, u, **embedded_settings(mpc.settings))
        except Exception as exc:  # OSQP raises its own exception types
            raise SolverError(f"OSQP setup: expected success, got {exc!r}") from exc
        self.fallbacks = 0
        self._z: Array | None = None
        self._plan: Array | None = None

    def solve(self, x0: npt.ArrayLike, psi_ref: npt.ArrayLike, u_prev: float = 0.0
              ) -> StepResult:
        """One MPC step (as :meth:`LinearMPC.solve`).

        Parameters
        ----------
        x0 : (4,) array
            ``[phi, psi, p, r]`` now (rad, rad/s).
        psi_ref : (N,) array
            Desired heading at steps 1..N, rad.
        u_prev : float
            ``delta_a`` applied over the last step.
        """
        s, qp = self.settings, self.qp
        v = np.concatenate([np.asarray(x0, dtype=float).ravel(),
                            np.asarray(psi_ref, dtype=float).ravel(),
                            np.asarray(u_prev, dtype=float).ravel()])
        t0 = time.perf_counter()
        if v.size == qp.nv and not np.all(np.isfinite(v)):  # as the C: fall back, count it
            return self._fallback(SolveStatus.FAILED, t0, 0, {"reason": "non-finite input"})
        self.mpc.qp_vectors(x0, psi_ref, u_prev)  # the controller's own argument checks
        q, l, u = qp.qp_vectors(v)
        self.solver.update(q=q, l=l, u=u)
        if self._z is not None:
            self.solver.warm_start(x=qp.shift @ self._z)
        res = self.solver.solve(raise_error=False)
        elapsed = time.perf_counter() - t0
        status = qp_status("osqp", res.info.status)
        if status in (SolveStatus.SOLVED, SolveStatus.SOLVED_INACCURATE) and \
                np.all(np.isfinite(res.x)):
            z = qp.full(v, np.asarray(res.x, dtype=float))
            self._z = z
            plan = z[-s.horizon:].copy()
            self._plan = plan
            return StepResult(
                u=np.array([plan[0]]), status=status, solve_time=elapsed,
                iterations=int(res.info.iter), cost=float(res.info.obj_val),
                primal_residual=float(res.info.prim_res), dual_residual=float(res.info.dual_res),
                plan=plan[:, None], predicted=z[:-s.horizon].reshape(s.horizon, NX),
            )
        return self._fallback(status, t0, int(res.info.iter), {"osqp_status": res.info.status},
                              elapsed)

    def _fallback(self, status: SolveStatus, t0: float, iterations: int, info: dict[str, Any],
                  elapsed: float | None = None) -> StepResult:
        """The C library's fallback: forget the warm start, shift the plan (then the safe
        command), count it."""
        self.fallbacks += 1
        self._z = None
        self._plan, u_arr, kind = shift_plan(self._plan, 0.0)
        u_fb = float(u_arr)
        return StepResult(u=np.array([u_fb]), status=status, fallback=kind,
                          solve_time=time.perf_counter() - t0 if elapsed is None else elapsed,
                          iterations=iterations, plan=np.array([[u_fb]]), info=info)

    def reset(self) -> None:
        """Forget the warm start (primal and dual iterates set to zero) and the stored plan."""
        self._z = None
        self._plan = None
        self.solver.warm_start(x=np.zeros(self.qp.n), y=np.zeros(self.qp.m))
