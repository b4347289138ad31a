"""What every controller returns: a step result with its status, timing and fallback."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["Fallback", "SolveStatus", "StepResult", "shift_plan"]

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
