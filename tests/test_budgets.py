"""Solver budgets and fallbacks of the linear MPC: each way a step can fail (iteration budget,
time budget, infeasible QP, non-finite input) gives its status, the shifted plan while one is
left, then the safe straight-glide command, and is counted; in the closed loop too."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from mpc_parafoil import trim
from mpc_parafoil.analysis.linearize import LinearModel
from mpc_parafoil.control import Fallback, LinearMPC, LinearMPCSettings, SolveStatus
from mpc_parafoil.control.base import StepResult
from mpc_parafoil.errors import SolverError
from mpc_parafoil.flight.loop import AutopilotOutput, flight_metrics, fly
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.world.navigation import Estimate

BASE = LinearMPCSettings(dt=0.5, horizon=6)
X0 = np.array([0.02, 0.0, 0.0, 0.0])  # [phi, psi, p, r]
REF = np.full(6, 0.5)  # a 0.5 rad heading change: a plan that is not all zeros
# out of reach in a few iterations (at 1e-12 OSQP stops "solved inaccurate" on warg-2006)
TIGHT = {"eps_abs": 1e-11, "eps_rel": 1e-11}


@pytest.fixture(scope="module")
def lateral(rigid6: ParafoilModel) -> LinearModel:
    """The design model of the default MPC, computed once (trim and linearization)."""
    return LinearMPC(rigid6, BASE).lateral


def _mpc(rigid6: ParafoilModel, lateral: LinearModel, **settings: Any) -> LinearMPC:
    return LinearMPC(rigid6, replace(BASE, **settings), lateral=lateral)


def _solved_plan(mpc: LinearMPC) -> np.ndarray:
    good = mpc.solve(X0, REF, 0.0)
    assert good.status is SolveStatus.SOLVED and good.fallback is Fallback.NONE
    plan = good.plan.ravel()
    assert np.ptp(plan) > 0.05, "the plan should not be constant"
    return plan


def _assert_shifted_then_safe(mpc: LinearMPC, plan: np.ndarray, failing: Callable[[], StepResult],
                              status: SolveStatus) -> None:
    """After a solved step, each failing step applies the next entry of its plan, then 0."""
    before = mpc.fallbacks
    n = plan.size
    for k in range(1, n + 2):
        res = failing()
        assert res.status is status, (k, res.status, res.info)
        assert mpc.fallbacks == before + k
        if k < n:
            assert res.fallback is Fallback.SHIFTED_PLAN, k
            assert res.u[0] == pytest.approx(plan[k], abs=1e-12)
        else:
            assert res.fallback is Fallback.SAFE_COMMAND, k
            assert res.u[0] == 0.0
        assert res.plan.shape == (1, 1) and res.plan[0, 0] == res.u[0]


# ------------------------------------------------------------------------------ iterations
@pytest.mark.parametrize("max_iter", [1, 3, 5])
def test_iteration_budget_of_the_settings(rigid6, lateral, max_iter: int) -> None:
    mpc = _mpc(rigid6, lateral, max_iter=max_iter, **TIGHT)
    res = mpc.solve(X0, REF, 0.0)
    assert res.status is SolveStatus.MAX_ITER and res.iterations == max_iter
    assert res.fallback is Fallback.SAFE_COMMAND and res.u[0] == 0.0  # no plan yet
    assert mpc.fallbacks == 1 and res.info["osqp_status"] == "maximum iterations reached"


def test_iteration_budget_of_a_step_then_the_settings_again(rigid6, lateral) -> None:
    mpc = _mpc(rigid6, lateral, **TIGHT)
    plan = _solved_plan(mpc)
    _assert_shifted_then_safe(mpc, plan, lambda: mpc.solve(X0, REF, 0.0, max_iter=3),
                              SolveStatus.MAX_ITER)
    again = mpc.solve(X0, REF, 0.0)  # the budget given to a step does not stay
    assert again.status is SolveStatus.SOLVED and again.iterations > 3
    np.testing.assert_allclose(again.plan.ravel(), plan, atol=1e-6)


# ------------------------------------------------------------------------------ time
def test_time_budget_of_the_settings(rigid6, lateral) -> None:
    mpc = _mpc(rigid6, lateral, time_limit=1e-7)
    for k in (1, 2):
        res = mpc.solve(X0, REF, 0.0)
        assert res.status is SolveStatus.TIME_LIMIT, res.info
        assert res.info["osqp_status"] == "run time limit reached"
        assert res.fallback is Fallback.SAFE_COMMAND and res.u[0] == 0.0
        assert mpc.fallbacks == k


def test_time_budget_of_a_step(rigid6, lateral) -> None:
    mpc = _mpc(rigid6, lateral)
    plan = _solved_plan(mpc)
    _assert_shifted_then_safe(mpc, plan, lambda: mpc.solve(X0, REF, 0.0, time_limit=1e-7),
                              SolveStatus.TIME_LIMIT)
    assert mpc.solve(X0, REF, 0.0).status is SolveStatus.SOLVED


# ------------------------------------------------------------------------------ infeasible
def test_infeasible_qp(rigid6, lateral) -> None:
    """``|delta_a| <= 0.3``, rate step 0.2/s x 0.5 s: from a last input of 1 no first input
    meets both the box and the rate bound."""
    mpc = _mpc(rigid6, lateral, da_max=0.3, rate_max=0.2)
    qp = mpc.qp(X0, REF, 1.0)
    i_box = 6 * 4  # the first box row (on u_0), after the 24 dynamics rows
    i_rate = i_box + 6  # the first rate row (u_0 - u_prev), after the 6 box rows
    assert qp["u"][i_box] == pytest.approx(0.3) and qp["l"][i_rate] == pytest.approx(0.9)
    assert qp["l"][i_rate] > qp["u"][i_box]  # u_0 >= 0.9 and u_0 <= 0.3: no feasible point
    plan = _solved_plan(mpc)
    _assert_shifted_then_safe(mpc, plan, lambda: mpc.solve(X0, REF, 1.0),
                              SolveStatus.INFEASIBLE)
    assert mpc.solve(X0, REF, 0.0).status is SolveStatus.SOLVED  # feasible again


# ------------------------------------------------------------------------------ non-finite
@pytest.mark.parametrize(("x0", "ref", "u_prev"), [
    (np.array([np.nan, 0.0, 0.0, 0.0]), REF, 0.0),
    (X0, np.array([0.5, 0.5, np.inf, 0.5, 0.5, 0.5]), 0.0),
    (X0, REF, float("nan")),
], ids=["x0", "psi_ref", "u_prev"])
def test_non_finite_input(rigid6, lateral, x0, ref, u_prev) -> None:
    mpc = _mpc(rigid6, lateral)
    plan = _solved_plan(mpc)

    def failing() -> StepResult:
        res = mpc.solve(x0, ref, u_prev)
        assert res.iterations == 0 and res.info == {"reason": "non-finite input"}  # no OSQP
        return res

    _assert_shifted_then_safe(mpc, plan, failing, SolveStatus.FAILED)
    assert mpc.solve(X0, REF, 0.0).status is SolveStatus.SOLVED  # OSQP was left intact


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"x0": np.zeros(3)}, r"x0: expected 4 finite values"),
    ({"psi_ref": np.full(5, np.nan)}, r"psi_ref: expected 6 finite headings in rad, got 5"),
    ({"max_iter": 0}, r"max_iter: expected an integer >= 1, got 0"),
    ({"max_iter": 2.5}, r"max_iter: expected an integer >= 1, got 2.5"),
    ({"time_limit": -1.0}, r"time_limit: expected a finite time >= 0 s, got -1.0"),
    ({"time_limit": float("nan")}, r"time_limit: expected a finite time >= 0 s, got nan"),
], ids=["x0-shape", "ref-shape", "iter-zero", "iter-float", "time-negative", "time-nan"])
def test_usage_errors_raise(rigid6, lateral, kwargs: dict, match: str) -> None:
    mpc = _mpc(rigid6, lateral)
    args = {"x0": X0, "psi_ref": REF, **kwargs}
    with pytest.raises(SolverError, match=match):
        mpc.solve(**args)
    assert mpc.fallbacks == 0


# ------------------------------------------------------------------------------ closed loop
class _HeadingMPC:
    """Straight glide brake and the MPC on the heading (no guidance): the smallest loop that
    applies what the MPC returns."""

    name = "heading-mpc"

    def __init__(self, mpc: LinearMPC, heading: float, brake: float) -> None:
        self.mpc, self.dt = mpc, mpc.settings.dt
        self.heading, self.brake = heading, brake
        self.u_prev = 0.0

    def reset(self) -> None:
        """Forget the last input and the MPC's warm start and plan."""
        self.mpc.reset()
        self.u_prev = 0.0

    def step(self, t: float, estimate: Estimate) -> AutopilotOutput:
        ref = np.full(self.mpc.settings.horizon, self.heading)
        lat = self.mpc.solve(estimate.x[[3, 5, 9, 11]], ref, self.u_prev)
        self.u_prev = float(lat.u[0])
        lon = StepResult(u=np.array([self.brake]), status=SolveStatus.NOT_AN_OPTIMIZER)
        return AutopilotOutput(command=np.array([self.brake, lat.u[0]]), lateral=lat,
                               longitudinal=lon)


def test_closed_loop_applies_and_counts_the_fallbacks(rigid6, lateral) -> None:
    tp = trim(rigid6, BASE.design_brake, 0.0)
    x0 = tp.x.copy()
    x0[2] = 100.0
    good = _HeadingMPC(_mpc(rigid6, lateral), 0.5, tp.u[0])
    log = fly(rigid6, good, x0, t_max=3.0)
    assert set(log.fallback) == {"none"} and set(log.status) == {"solved"}
    assert np.max(np.abs(log.u_cmd[:, 1])) > 0.1  # it turns towards 0.5 rad
    starved = _HeadingMPC(_mpc(rigid6, lateral, time_limit=1e-7), 0.5, tp.u[0])
    log = fly(rigid6, starved, x0, t_max=3.0)
    steps = len(log.ctrl_t)
    assert steps == 7 and log.end == "time"
    assert log.status == ["time_limit"] * steps and log.fallback == ["safe_command"] * steps
    assert flight_metrics(log)["fallback_count"] == steps == starved.mpc.fallbacks
    np.testing.assert_array_equal(log.u_cmd[:, 1], 0.0)  # the straight glide, all along
    np.testing.assert_allclose(log.x[:, 5], x0[5], atol=1e-9)  # and no turn
