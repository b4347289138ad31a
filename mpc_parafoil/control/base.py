"""The controller contract: what every controller takes, returns and describes.

* :class:`Controller` - ``step(t, estimate, reference) -> StepResult`` and ``reset()``; the
  autopilots call every controller (Python or generated C) through it.
* The references a step takes: :class:`LateralReference` (heading MPC),
  :class:`AttitudeReference` (pole placement), :class:`PathReference` (NMPC).
* :class:`StepResult`, :class:`SolveStatus`, :class:`Fallback` and the one map from the QP
  solvers' own outcomes (OSQP's status text, DAQP's exit flag) to :class:`SolveStatus`,
  :func:`qp_status`.
* The public, frozen problem description of each MPC (:class:`LinearMPCProblem`,
  :class:`NMPCProblem`): dimensions, named CasADi Functions, sparsity, bounds, weights and the
  state selection by name, which the solvers, the code generator and the C twins read (the way
  acados separates the optimal control problem from its solver).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    import casadi as ca
    import scipy.sparse as sp

    from mpc_parafoil.world.navigation import Estimate

__all__ = [
    "AttitudeReference", "Controller", "Fallback", "LateralReference", "LinearMPCProblem",
    "NMPCProblem", "PathReference", "SolveStatus", "StepResult", "qp_status", "shift_plan",
]

Array = npt.NDArray[np.float64]


class SolveStatus(Enum):
    """Outcome of one controller step."""

    SOLVED = "solved"
    SOLVED_INACCURATE = "solved_inaccurate"
    MAX_ITER = "max_iter"
    TIME_LIMIT = "time_limit"
    INFEASIBLE = "infeasible"
    FAILED = "failed"
    NOT_AN_OPTIMIZER = "not_an_optimizer"  # e.g. a state-feedback law


QP_STATUS: Mapping[tuple[str, str | int], SolveStatus] = MappingProxyType({
    ("osqp", "solved"): SolveStatus.SOLVED,
    ("osqp", "solved inaccurate"): SolveStatus.SOLVED_INACCURATE,
    ("osqp", "maximum iterations reached"): SolveStatus.MAX_ITER,
    ("osqp", "run time limit reached"): SolveStatus.TIME_LIMIT,
    ("osqp", "primal infeasible"): SolveStatus.INFEASIBLE,
    ("osqp", "primal infeasible inaccurate"): SolveStatus.INFEASIBLE,
    ("osqp", "dual infeasible"): SolveStatus.INFEASIBLE,
    ("osqp", "dual infeasible inaccurate"): SolveStatus.INFEASIBLE,
    ("daqp", 1): SolveStatus.SOLVED,
    ("daqp", 2): SolveStatus.SOLVED_INACCURATE,
    ("daqp", -1): SolveStatus.INFEASIBLE,
    ("daqp", -3): SolveStatus.INFEASIBLE,
    ("daqp", -4): SolveStatus.MAX_ITER,
})
"""``(backend, outcome) -> SolveStatus``: OSQP's status text, DAQP's exit flag."""


def qp_status(backend: str, outcome: str | int) -> SolveStatus:
    """The :class:`SolveStatus` of a QP solver's own outcome (``FAILED`` when unknown).

    Parameters
    ----------
    backend : {"osqp", "daqp"}
        The QP solver.
    outcome : str or int
        OSQP's ``info.status`` text or DAQP's exit flag.
    """
    return QP_STATUS.get((backend, outcome), SolveStatus.FAILED)


class Fallback(Enum):
    """What was applied when the solve did not give a usable command."""

    NONE = "none"
    SHIFTED_PLAN = "shifted_plan"
    SAFE_COMMAND = "safe_command"


@dataclass(frozen=True)
class StepResult:
    """One controller step.

    Attributes
    ----------
    u : (m,) array
        The command of the channels this controller drives.
    status : SolveStatus
        Solver outcome.
    fallback : Fallback
        ``NONE`` when ``u`` is the solver's; otherwise which documented fallback gave it.
    solve_time : float
        Wall time of the update and solve, s.
    iterations : int
        Solver iterations (0 for laws without a solver).
    cost : float
        Objective value (NaN when not an optimizer).
    primal_residual, dual_residual : float
        Solver residuals (NaN when not an optimizer).
    plan : (N, m) array
        The planned input sequence (one row for a static law).
    predicted : (N, n) array
        The predicted state sequence (empty when not available).
    info : dict
        Anything else worth logging.
    """

    u: Array
    status: SolveStatus
    fallback: Fallback = Fallback.NONE
    solve_time: float = 0.0
    iterations: int = 0
    cost: float = float("nan")
    primal_residual: float = float("nan")
    dual_residual: float = float("nan")
    plan: Array = field(default_factory=lambda: np.zeros((0, 1)))
    predicted: Array = field(default_factory=lambda: np.zeros((0, 0)))
    info: dict[str, Any] = field(default_factory=dict)


def shift_plan(plan: npt.NDArray[np.float64] | None, safe: npt.ArrayLike
               ) -> tuple[npt.NDArray[np.float64] | None, npt.NDArray[np.float64], Fallback]:
    """The documented fallback of every MPC: the previous plan shifted by one step while it
    lasts, then the safe command.

    Parameters
    ----------
    plan : array or None
        The plan left (first axis: steps), or ``None``.
    safe : array_like
        The safe command.

    Returns
    -------
    tuple
        The plan left after this step (``None`` when used up), the command, the fallback kind.
    """
    if plan is not None and plan.shape[0] > 1:
        plan = plan[1:]
        return plan, np.array(plan[0], dtype=float), Fallback.SHIFTED_PLAN
    return None, np.array(safe, dtype=float), Fallback.SAFE_COMMAND


@dataclass(frozen=True)
class LateralReference:
    """What the heading MPC tracks over its horizon.

    Attributes
    ----------
    heading : (N,) array
        Desired heading at steps 1..N, rad (unwrapped like ``psi``).
    u_prev : float
        ``delta_a`` applied over the last step.
    """

    heading: Array
    u_prev: float


@dataclass(frozen=True)
class AttitudeReference:
    """What the pole-placement law holds.

    Attributes
    ----------
    alpha : float
        Wind-axes angle of attack, rad.
    heading : float
        Heading, rad.
    """

    alpha: float
    heading: float


@dataclass(frozen=True)
class PathReference:
    """What the NMPC tracks over its horizon.

    Attributes
    ----------
    positions : (3, N) or (N, 3) array
        Reference positions at steps 1..N, NEU, m.
    angles : (N,) array
        Reference courses (``heading_error="course"``) or headings at steps 1..N, rad.
    tracks : (N,) array
        Path track at steps 1..N, rad (axes of the along- and cross-track errors).
    u_prev : (2,) array
        ``[delta_s, delta_a]`` applied over the last step.
    ds_ref : float
        Centre of the ``delta_s`` weight.
    """

    positions: Array
    angles: Array
    tracks: Array
    u_prev: Array
    ds_ref: float


class Controller(Protocol):
    """A controller: one step from the estimate and its reference, and a reset."""

    settings: Any

    def step(self, t: float, estimate: Estimate, reference: Any) -> StepResult:
        """The command of this sample (``t`` in s, the estimate of the navigation)."""
        ...

    def reset(self) -> None:
        """Forget any state from a previous flight."""
        ...


def _frozen(a: Any) -> Any:
    """A read-only copy of an array (other values as they are)."""
    if isinstance(a, np.ndarray):
        a = a.copy()
        a.setflags(write=False)
    return a


@dataclass(frozen=True)
class _Problem:
    """What every MPC's problem description holds (see the subclasses)."""

    nx: int
    nu: int
    horizon: int
    dt: float
    state_names: tuple[str, ...]
    state_indices: tuple[int, ...]
    input_names: tuple[str, ...]
    weights: Mapping[str, float]

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if isinstance(value, np.ndarray):
                object.__setattr__(self, name, _frozen(value))
            elif isinstance(value, dict):
                object.__setattr__(self, name, MappingProxyType(dict(value)))

    def select(self, x: npt.ArrayLike) -> Array:
        """The controller's state out of the model state ``x`` (by :attr:`state_indices`)."""
        return np.asarray(x, dtype=float)[list(self.state_indices)]


@dataclass(frozen=True)
class LinearMPCProblem(_Problem):
    """The heading MPC's sparse QP in ``z = [x_1 .. x_N, u_0 .. u_{N-1}]``.

    Attributes
    ----------
    nx, nu, horizon, dt
        Controller states, inputs, steps, sample time (s).
    state_names, state_indices, input_names
        The controller's states by name and their places in the model state; its inputs.
    weights
        The cost's weights by settings name (``q_heading``, ``q_roll``, ...).
    Ad, Bd : arrays
        The discrete lateral model.
    P : sparse
        The full symmetric Hessian (``P_upper``: its upper triangle, as OSQP takes it).
    A : sparse
        Constraint rows: dynamics, input box, input rate.
    lower, upper : arrays
        The constant parts of the bounds (the first ``nx`` rows and the first rate row
        follow the state and the last input).
    input_offset : int
        Index of ``u_0`` in ``z``.
    n_equalities, n_box : int
        Rows of the dynamics and of the input box.
    stage_weights : (N,) array
        Heading weight of each step (``terminal_weight`` applied at the last).
    """

    Ad: Array = field(default_factory=lambda: np.zeros((0, 0)))
    Bd: Array = field(default_factory=lambda: np.zeros((0, 0)))
    P: sp.csc_matrix | None = None
    P_upper: sp.csc_matrix | None = None
    A: sp.csc_matrix | None = None
    lower: Array = field(default_factory=lambda: np.zeros(0))
    upper: Array = field(default_factory=lambda: np.zeros(0))
    input_offset: int = 0
    n_equalities: int = 0
    n_box: int = 0
    stage_weights: Array = field(default_factory=lambda: np.zeros(0))

    @property
    def n_variables(self) -> int:
        """Length of ``z``."""
        return self.horizon * (self.nx + self.nu)


@dataclass(frozen=True)
class NMPCProblem(_Problem):
    """The NMPC's multiple-shooting NLP and the QP data of its SQP iterations.

    Attributes
    ----------
    nx, nu, horizon, dt
        Model states, inputs, intervals, interval length (s).
    state_names, state_indices, input_names, weights
        As in :class:`LinearMPCProblem` (all the model's states).
    n_variables, n_parameters : int
        Lengths of ``w = [vec X, vec U, S]`` and ``p``.
    n_defects, n_constraints : int
        Rows of the shooting defects (initial value included) and of ``c``.
    input_offset : int
        Index of ``U`` in ``w``.
    parameters : mapping
        ``name -> (start, length)`` of each block of ``p`` (``x0`` first).
    functions : mapping
        The named CasADi Functions: ``interval`` ``(x, u, wind) -> xf``,
        ``interval_jacobian`` ``(x, u, wind) -> (xf, A, B)`` (its exact Jacobians),
        ``terms`` ``(w, p) -> (f, grad, P, c, J_c)`` (cost, gradient, upper-triangular
        Gauss-Newton Hessian, constraints and their Jacobian, all but the model), ``linearize``
        (the sparse QP's data), ``step_linearize`` (what an SQP iteration calls: the condensed
        QP's data on DAQP, else ``linearize``), ``defects``, ``rollout``, ``merit``.
    hessian_sparsity, jacobian_sparsity, constraint_sparsity : casadi.Sparsity
        Patterns of the QP's ``P`` (upper triangle), of ``A = [J_g; J_c]`` and of ``J_c``.
    c_lower, c_upper : arrays
        Bounds of ``c``.
    condensed : bool
        Whether the SQP's QP is the condensed one (DAQP).
    constraint_shift : int array
        For each row of ``c``, the same constraint one stage later (the last stage: itself):
        how DAQP's working set is shifted from step to step with the primal guess.
    """

    n_variables: int = 0
    n_parameters: int = 0
    n_defects: int = 0
    n_constraints: int = 0
    input_offset: int = 0
    parameters: Mapping[str, tuple[int, int]] = field(default_factory=dict)
    functions: Mapping[str, ca.Function] = field(default_factory=dict)
    hessian_sparsity: ca.Sparsity | None = None
    jacobian_sparsity: ca.Sparsity | None = None
    constraint_sparsity: ca.Sparsity | None = None
    c_lower: Array = field(default_factory=lambda: np.zeros(0))
    c_upper: Array = field(default_factory=lambda: np.zeros(0))
    condensed: bool = False
    constraint_shift: npt.NDArray[np.intp] = field(
        default_factory=lambda: np.zeros(0, dtype=np.intp))
