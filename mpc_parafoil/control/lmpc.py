"""Linear MPC of the heading, in the Slegers-Costello formulation, as a sparse QP on OSQP.

Model: the discrete (ZOH) reduced lateral model ``x = [phi, psi, p, r]``, input ``delta_a``, from
the exact linearization of the model about a straight glide
(:func:`~mpc_parafoil.analysis.linearize.lateral_model`, residualized). Over ``N`` steps of ``dt``:

.. math::
    \\min \\sum_{k=1}^{N} q_k (\\psi_{d,k} - \\psi_k)^2 + q_\\phi \\phi_k^2
        + \\sum_{k=0}^{N-1} r\\,\\delta_{a,k}^2 + s (\\delta_{a,k} - \\delta_{a,k-1})^2

with ``q_N = terminal_weight q`` and ``delta_a[-1]`` the command applied last, subject to the
dynamics, ``|delta_a| <= da_max`` and ``|delta_a,k - delta_a,k-1| <= rate_max dt``.

The QP is sparse in ``z = [x_1 .. x_N, u_0 .. u_{N-1}]``. It is set up once; a step only updates
the linear cost (references, last input) and the bounds (initial state, last input) and solves
warm-started from the shifted previous solution. The same QP can be handed to any installed
:mod:`qpsolvers` backend, and the unconstrained problem has the closed-form solution of
Slegers and Costello (condensed least squares), for comparison.

Budgets and fallbacks (``docs/robustness.md``). Every step runs OSQP within an iteration budget
(``max_iter``) and a wall-time budget (``time_limit``, OSQP's own clock over the vector update
and the iterations; 0: none), from the settings or given to that step
(``solve(..., max_iter=, time_limit=)``). The first step's time budget is not charged with the
constructor's factorization. When a step gives no usable solution - OSQP out of iterations
(``MAX_ITER``) or time (``TIME_LIMIT``), an infeasible QP (``INFEASIBLE``, e.g. the last input
further outside ``|delta_a| <= da_max`` than one rate step can bring back), any other OSQP
failure or a non-finite solution (``FAILED``), or non-finite numbers in the state, the
references or the last input (``FAILED``; OSQP is not called) - the controller applies the
previous plan shifted by one step (``Fallback.SHIFTED_PLAN``) and, when none is left, the safe
command ``delta_a = 0``, a straight glide (``Fallback.SAFE_COMMAND``); every fallback is
counted in ``fallbacks``. Wrong shapes raise :class:`~mpc_parafoil.errors.SolverError`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
import osqp
import scipy.sparse as sp

from mpc_parafoil._checks import is_finite, is_integer, short_repr
from mpc_parafoil.analysis.linearize import LinearModel, lateral_model, linearize
from mpc_parafoil.analysis.performance import performance
from mpc_parafoil.control.base import (
    LateralReference,
    LinearMPCProblem,
    SolveStatus,
    StepResult,
    qp_status,
    shift_plan,
)
from mpc_parafoil.errors import SolverError
from mpc_parafoil.model import STATE_NAMES, ParafoilModel

if TYPE_CHECKING:
    from mpc_parafoil.world.navigation import Estimate

__all__ = ["LATERAL_INDICES", "STATES", "LateralStep", "LinearMPC", "LinearMPCSettings"]

Array = npt.NDArray[np.float64]
MAX_HORIZON = 1000  # steps: far beyond any drop; bounds the QP's size (a typo, not a hang)
NX = 4  # [phi, psi, p, r]
_NO_TIME_LIMIT = 1e10  # s: OSQP's "no time limit"

STATES = ("phi", "psi", "p", "r")  # the lateral model's states, picked by name
LATERAL_INDICES = tuple(STATE_NAMES.index(name) for name in STATES)
"""Places of :data:`STATES` in the model state."""


@dataclass(frozen=True)
class LinearMPCSettings:
    """Settings of the heading MPC.

    Attributes
    ----------
    dt : float
        Sample time, s (Slegers-Costello: 1 s).
    horizon : int
        Number of steps N (Slegers-Costello: 10).
    q_heading : float
        Weight on the heading error, 1/rad^2.
    q_roll : float
        Weight on the roll angle, 1/rad^2 (0 in the paper).
    r_input : float
        Weight on ``delta_a``.
    r_rate : float
        Weight on the change of ``delta_a`` per step.
    terminal_weight : float
        Multiplier of ``q_heading`` at the last step.
    da_max : float
        Bound on ``|delta_a|``.
    rate_max : float
        Bound on the rate of ``delta_a``, 1/s (the actuator's).
    design_brake : float
        Symmetric brake of the straight glide the model is linearized about.
    eps_abs, eps_rel : float
        OSQP tolerances.
    max_iter : int
        OSQP iteration budget per step (a step may be given another).
    time_limit : float
        OSQP wall-time budget per step, s (0: none; a step may be given another).
    """

    dt: float = 1.0
    horizon: int = 10
    q_heading: float = 1.0
    q_roll: float = 0.0
    r_input: float = 0.05
    r_rate: float = 0.2
    terminal_weight: float = 3.0
    da_max: float = 1.0
    rate_max: float = 1.0
    design_brake: float = 0.5
    eps_abs: float = 1e-6
    eps_rel: float = 1e-6
    max_iter: int = 4000
    time_limit: float = 0.0

    def __post_init__(self) -> None:
        checks: dict[str, tuple[str, Callable[[Any], bool]]] = {
            "dt": ("> 0 s", lambda v: v > 0.0), "horizon": (f"an integer in [1, {MAX_HORIZON}]",
                                                     lambda v: 1 <= v <= MAX_HORIZON),
            "q_heading": ("> 0", lambda v: v > 0), "q_roll": (">= 0", lambda v: v >= 0),
            "r_input": (">= 0", lambda v: v >= 0), "r_rate": (">= 0", lambda v: v >= 0),
            "terminal_weight": (">= 0", lambda v: v >= 0),
            "da_max": ("in (0, 1]", lambda v: 0.0 < v <= 1.0),
            "rate_max": ("> 0 1/s", lambda v: v > 0.0),
            "design_brake": ("in [0, 1]", lambda v: 0.0 <= v <= 1.0),
            "eps_abs": ("> 0", lambda v: v > 0), "eps_rel": (">= 0", lambda v: v >= 0),
            "max_iter": ("an integer >= 1", lambda v: v >= 1),
            "time_limit": (">= 0 s", lambda v: v >= 0),
        }
        for name, (expected, ok) in checks.items():
            value = getattr(self, name)
            good_type = is_integer(value) if name in ("horizon", "max_iter") else \
                is_finite(value)
            if not good_type or not ok(value):
                raise SolverError(f"LinearMPCSettings.{name}: expected a valid value "
                                  f"({expected}; see the docstring), got {short_repr(value)}")
        if self.r_input == 0.0 and self.r_rate == 0.0:
            raise SolverError("LinearMPCSettings: expected r_input or r_rate > 0 (a strictly "
                              "convex QP), got both 0")


class LateralStep:
    """The :class:`~mpc_parafoil.control.base.Controller` step of every heading MPC (Python,
    its condensed twin, the generated C): ``solve`` on the lateral states of the estimate."""

    def step(self, t: float, estimate: Estimate, reference: LateralReference) -> StepResult:
        """One step: :meth:`LinearMPC.solve` on the estimate's ``[phi, psi, p, r]``.

        Parameters
        ----------
        t : float
            Time, s (the QP does not depend on it).
        estimate : Estimate
            Navigation output (the model's 12 states).
        reference : LateralReference
            Heading reference at steps 1..N and the last ``delta_a``.
        """
        return self.solve(estimate.x[list(LATERAL_INDICES)],  # type: ignore[attr-defined]
                          reference.heading, reference.u_prev)


class LinearMPC(LateralStep):
    """The Slegers-Costello heading MPC (see the module docstring).

    Parameters
    ----------
    model : ParafoilModel
        The formulation it is designed on (normally ``rigid6``).
    settings : LinearMPCSettings, optional
        Weights, horizon, limits.
    lateral : LinearModel, optional
        A continuous lateral model ``[phi, psi, p, r]`` to use instead of the default design.

    Attributes
    ----------
    problem : LinearMPCProblem
        The QP this controller solves (read by the code generator).
    fallbacks : int
        Number of steps that applied a fallback.
    """

    def __init__(self, model: ParafoilModel, settings: LinearMPCSettings | None = None,
                 lateral: LinearModel | None = None) -> None:
        self.settings = s = settings or LinearMPCSettings()
        if lateral is None:
            tp = performance(model).trim(s.design_brake, 0.0)
            lateral = lateral_model(linearize(model, tp, "body"))
        if lateral.state_names != STATES or lateral.input_names != ("delta_a",):
            raise SolverError(f"lateral: expected states ['phi', 'psi', 'p', 'r'] and input "
                              f"['delta_a'], got {list(lateral.state_names)} and "
                              f"{list(lateral.input_names)}")
        self.lateral = lateral
        d = lateral.discretize(s.dt)
        self.Ad, self.Bd = d.A, d.B
        self._build()
        self.fallbacks = 0
        self._plan: Array | None = None
        self._z: Array | None = None

    # ------------------------------------------------------------------ QP structure
    def _build(self) -> None:
        s = self.settings
        N, n = s.horizon, NX
        nz = N * n + N
        self._iu = N * n  # index of u_0
        q = np.full(N, s.q_heading)
        q[-1] *= s.terminal_weight
        self._qk = q
        P = sp.lil_matrix((nz, nz))
        for k in range(N):
            P[k * n + 1, k * n + 1] = 2.0 * q[k]
            P[k * n + 0, k * n + 0] = 2.0 * s.q_roll
        for k in range(N):
            i = self._iu + k
            P[i, i] += 2.0 * (s.r_input + s.r_rate)
            if k + 1 < N:
                P[i, i] += 2.0 * s.r_rate
                P[i, i + 1] -= 2.0 * s.r_rate
                P[i + 1, i] -= 2.0 * s.r_rate
        self.P = sp.csc_matrix(sp.triu(P.tocsc()))
        self._P_full = P.tocsc()
        rows: list[sp.spmatrix] = []
        # dynamics: x_{k+1} - A x_k - B u_k = 0 (first block: x_1 - B u_0 = A x0)
        Aeq = sp.lil_matrix((N * n, nz))
        for k in range(N):
            Aeq[k * n:(k + 1) * n, k * n:(k + 1) * n] = np.eye(n)
            if k > 0:
                Aeq[k * n:(k + 1) * n, (k - 1) * n:k * n] = -self.Ad
            Aeq[k * n:(k + 1) * n, self._iu + k] = -self.Bd
        rows.append(Aeq)
        box = sp.hstack([sp.csc_matrix((N, N * n)), sp.eye(N)])
        rows.append(box)
        D = sp.lil_matrix((N, nz))
        for k in range(N):
            D[k, self._iu + k] = 1.0
            if k > 0:
                D[k, self._iu + k - 1] = -1.0
        rows.append(D)
        self.A = sp.csc_matrix(sp.vstack(rows))
        self._neq = N * n
        self._nbox = N
        step = s.rate_max * s.dt
        self._l = np.concatenate([np.zeros(N * n), -np.full(N, s.da_max), -np.full(N, step)])
        self._u = np.concatenate([np.zeros(N * n), np.full(N, s.da_max), np.full(N, step)])
        self.problem = LinearMPCProblem(
            nx=n, nu=1, horizon=N, dt=s.dt, state_names=STATES,
            state_indices=LATERAL_INDICES,
            input_names=("delta_a",),
            weights={k: getattr(s, k) for k in ("q_heading", "q_roll", "r_input", "r_rate",
                                                "terminal_weight")},
            Ad=self.Ad, Bd=self.Bd, P=self._P_full, P_upper=self.P, A=self.A, lower=self._l,
            upper=self._u, input_offset=self._iu, n_equalities=self._neq, n_box=self._nbox,
            stage_weights=q)
        self._solver = osqp.OSQP()
        try:
            self._solver.setup(
                self.P, np.zeros(nz), self.A, self._l, self._u, verbose=False,
                eps_abs=s.eps_abs, eps_rel=s.eps_rel, max_iter=s.max_iter,
                time_limit=_NO_TIME_LIMIT, warm_starting=True, polishing=True,
            )
            # OSQP charges its first solve with the setup time: solve the zero problem once (its
            # solution is z = 0) so that the first step's budget is the step's own
            self._solver.solve(raise_error=False)
            self._solver.warm_start(x=np.zeros(nz), y=np.zeros(self.A.shape[0]))
            self._budget = (s.max_iter, _NO_TIME_LIMIT)
            self._set_budget(s.max_iter, s.time_limit)
        except Exception as exc:  # OSQP raises its own exception types
            raise SolverError(f"OSQP setup: expected success, got {exc!r}") from exc

    def _set_budget(self, max_iter: int, time_limit: float) -> None:
        """Give OSQP this iteration and time budget (0 s: none) unless it already has it."""
        budget = (int(max_iter), float(time_limit) if time_limit > 0 else _NO_TIME_LIMIT)
        if budget != self._budget:
            self._solver.update_settings(max_iter=budget[0], time_limit=budget[1])
            self._budget = budget

    def qp_vectors(self, x0: npt.ArrayLike, psi_ref: npt.ArrayLike, u_prev: float
                   ) -> tuple[Array, Array, Array]:
        """``(q, l, u)`` of the QP for a state, heading reference and last input.

        Parameters
        ----------
        x0 : (4,) array
            ``[phi, psi, p, r]`` now (rad, rad/s).
        psi_ref : (N,) array
            Desired heading at steps 1..N, rad (unwrapped like ``psi``).
        u_prev : float
            ``delta_a`` applied over the last step.
        """
        s = self.settings
        N, n = s.horizon, NX
        x0_ = np.asarray(x0, dtype=float).ravel()
        ref = np.asarray(psi_ref, dtype=float).ravel()
        if x0_.size != n or not np.all(np.isfinite(x0_)):
            raise SolverError(f"x0: expected {n} finite values [phi, psi, p, r], got {x0_}")
        if ref.size != N or not np.all(np.isfinite(ref)):
            raise SolverError(f"psi_ref: expected {N} finite headings in rad, got {ref.size}")
        if not math.isfinite(u_prev):
            raise SolverError(f"u_prev: expected a finite delta_a, got {u_prev}")
        q = np.zeros(N * n + N)
        q[1:N * n:n] = -2.0 * self._qk * ref
        q[self._iu] = -2.0 * s.r_rate * u_prev
        l, u = self._l.copy(), self._u.copy()
        ax0 = self.Ad @ x0_
        l[:n] = ax0
        u[:n] = ax0
        step = s.rate_max * s.dt
        i_rate = self._neq + self._nbox
        l[i_rate] = u_prev - step
        u[i_rate] = u_prev + step
        return q, l, u

    # ------------------------------------------------------------------ solving
    def solve(self, x0: npt.ArrayLike, psi_ref: npt.ArrayLike, u_prev: float = 0.0, *,
              max_iter: int | None = None, time_limit: float | None = None) -> StepResult:
        """One MPC step: update the QP, solve warm-started, return the first input.

        Parameters
        ----------
        x0 : (4,) array
            ``[phi, psi, p, r]`` now.
        psi_ref : (N,) array
            Desired heading at steps 1..N, rad.
        u_prev : float
            ``delta_a`` applied over the last step.
        max_iter : int, optional
            OSQP iteration budget of this step (default ``settings.max_iter``).
        time_limit : float, optional
            OSQP wall-time budget of this step, s, 0 for none (default ``settings.time_limit``).

        Returns
        -------
        StepResult
            ``u = [delta_a]``; on a fallback (module docstring) ``fallback`` says which and
            ``info`` holds ``osqp_status`` or ``reason``.

        Raises
        ------
        SolverError
            If an argument has the wrong shape or a budget is invalid (non-finite values give
            a fallback instead).
        """
        s = self.settings
        t0 = time.perf_counter()
        budget_iter = s.max_iter if max_iter is None else max_iter
        budget_time = s.time_limit if time_limit is None else time_limit
        if not (is_integer(budget_iter) and budget_iter >= 1):
            raise SolverError(f"max_iter: expected an integer >= 1, got {short_repr(max_iter)}")
        if not (is_finite(budget_time) and budget_time >= 0.0):
            raise SolverError(f"time_limit: expected a finite time >= 0 s, got "
                              f"{short_repr(time_limit)}")
        x0_ = np.asarray(x0, dtype=float).ravel()
        ref = np.asarray(psi_ref, dtype=float).ravel()
        if x0_.size == NX and ref.size == s.horizon and not (
                np.all(np.isfinite(x0_)) and np.all(np.isfinite(ref))
                and math.isfinite(u_prev)):
            return self._fallback(SolveStatus.FAILED, t0, 0, {"reason": "non-finite input"})
        q, l, u = self.qp_vectors(x0_, ref, u_prev)
        self._set_budget(int(budget_iter), float(budget_time))
        self._solver.update(q=q, l=l, u=u)
        if self._z is not None:
            self._solver.warm_start(x=self.shifted(self._z))
        res = self._solver.solve(raise_error=False)
        elapsed = time.perf_counter() - t0
        status = qp_status("osqp", res.info.status)
        usable = status in (SolveStatus.SOLVED, SolveStatus.SOLVED_INACCURATE)
        if usable and res.x is not None and np.all(np.isfinite(res.x)):
            z = np.asarray(res.x, dtype=float)
            self._z = z
            plan = z[self._iu:].copy()
            self._plan = plan
            return StepResult(
                u=np.array([plan[0]]), status=status, solve_time=elapsed,
                iterations=int(res.info.iter), cost=float(res.info.obj_val),
                primal_residual=float(res.info.prim_res), dual_residual=float(res.info.dual_res),
                plan=plan[:, None], predicted=z[:self._iu].reshape(s.horizon, NX),
            )
        return self._fallback(SolveStatus.FAILED if usable else status, t0,
                              int(res.info.iter), {"osqp_status": res.info.status})

    def _fallback(self, status: SolveStatus, t0: float, iterations: int, info: dict[str, Any]
                  ) -> StepResult:
        """The documented fallback (module docstring), counted."""
        self.fallbacks += 1
        self._z = None
        self._plan, u_arr, kind = shift_plan(self._plan, 0.0)
        u_fb = float(u_arr)
        return StepResult(u=np.array([u_fb]), status=status, fallback=kind,
                          solve_time=time.perf_counter() - t0, iterations=iterations,
                          plan=np.array([[u_fb]]), info=info)

    def shifted(self, z: Array) -> Array:
        """The warm start of the next step: the solution ``z`` shifted by one step (the last
        state advanced by the model at the last input, the last input repeated).

        Parameters
        ----------
        z : (N * 5,) array
            A solution ``[x_1 .. x_N, u_0 .. u_{N-1}]``.
        """
        s = self.settings
        n, N = NX, s.horizon
        x = z[:self._iu].reshape(N, n)
        uu = z[self._iu:]
        x_s = np.vstack([x[1:], self.Ad @ x[-1] + self.Bd[:, 0] * uu[-1]])
        u_s = np.concatenate([uu[1:], uu[-1:]])
        return np.concatenate([x_s.ravel(), u_s])

    def reset(self) -> None:
        """Forget the warm start (primal and dual iterates set to zero) and the stored plan."""
        self._z = None
        self._plan = None
        self._solver.warm_start(x=np.zeros(self.P.shape[0]), y=np.zeros(self.A.shape[0]))

    # ------------------------------------------------------------------ cross-checks
    def qp(self, x0: npt.ArrayLike, psi_ref: npt.ArrayLike, u_prev: float = 0.0
           ) -> dict[str, Any]:
        """The QP of one step as ``P`` (full, symmetric), ``q``, ``A``, ``l``, ``u``.

        Parameters
        ----------
        x0, psi_ref, u_prev
            As in :meth:`solve`.
        """
        q, l, u = self.qp_vectors(x0, psi_ref, u_prev)
        return {"P": self._P_full.copy(), "q": q, "A": self.A.copy(), "l": l, "u": u}

    def qpsolvers_problem(self, x0: npt.ArrayLike, psi_ref: npt.ArrayLike,
                          u_prev: float = 0.0) -> Any:
        """The same QP as a :class:`qpsolvers.Problem` (equalities as ``A x = b``, the rest as
        ``G x <= h``), for any installed backend.

        Parameters
        ----------
        x0, psi_ref, u_prev
            As in :meth:`solve`.
        """
        import qpsolvers

        d = self.qp(x0, psi_ref, u_prev)
        A, l, u = d["A"].tocsr(), d["l"], d["u"]
        eq = np.isclose(l, u, rtol=0.0, atol=0.0)
        G = sp.vstack([A[~eq], -A[~eq]]).tocsc()
        h = np.concatenate([u[~eq], -l[~eq]])
        return qpsolvers.Problem(P=d["P"], q=d["q"], G=G, h=h, A=A[eq].tocsc(), b=l[eq])

    def unconstrained(self, x0: npt.ArrayLike, psi_ref: npt.ArrayLike, u_prev: float = 0.0
                      ) -> Array:
        """Closed-form minimiser without input bounds (Slegers-Costello's solution).

        Condensed: ``psi = F x0 + G U``; ``U* = H^-1 (G' Q (psi_ref - F x0) + S u_prev)``.

        Parameters
        ----------
        x0, psi_ref, u_prev
            As in :meth:`solve`.

        Returns
        -------
        (N,) array
            The optimal ``delta_a`` sequence.
        """
        s = self.settings
        N = s.horizon
        x0_ = np.asarray(x0, dtype=float).ravel()
        ref = np.asarray(psi_ref, dtype=float).ravel()
        Xs = np.zeros((N * NX, NX))
        Gs = np.zeros((N * NX, N))
        Ak = np.eye(NX)
        for k in range(N):
            Ak = self.Ad @ Ak
            Xs[k * NX:(k + 1) * NX] = Ak
            for j in range(k + 1):
                Gs[k * NX:(k + 1) * NX, j] = (np.linalg.matrix_power(self.Ad, k - j)
                                              @ self.Bd[:, 0])
        Wx = np.zeros(N * NX)
        Wx[1::NX] = self._qk
        Wx[0::NX] = s.q_roll
        target = np.zeros(N * NX)
        target[1::NX] = ref
        D = np.eye(N) - np.eye(N, k=-1)
        e0 = np.zeros(N)
        e0[0] = u_prev
        H = Gs.T @ (Wx[:, None] * Gs) + s.r_input * np.eye(N) + s.r_rate * D.T @ D
        g = Gs.T @ (Wx * (target - Xs @ x0_)) + s.r_rate * D.T @ e0
        return np.linalg.solve(H, g)
