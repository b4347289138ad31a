"""Solver budgets and fallbacks of the nonlinear MPC, through its public interface only and
as its module docstring documents them: ``solver="sqp"`` stops with ``MAX_ITER`` (a usable
iterate) when the iteration budget runs out and with ``TIME_LIMIT`` when the time budget does; a
failed step or non-finite numbers in ``x0``, the references or the wind apply the shifted plan,
then the straight-glide command ``(design_brake, 0)``, and are counted in ``fallbacks``."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from mpc_parafoil import trim
from mpc_parafoil.control import Fallback, SolveStatus
from mpc_parafoil.control.base import StepResult
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.errors import SolverError
from mpc_parafoil.model import ParafoilModel

N = 5  # a short horizon: small problems, built without the C compiler


@pytest.fixture(scope="module")
def problem(rigid6: ParafoilModel) -> dict[str, np.ndarray]:
    """Trimmed glide north at 100 m, the path 5 m to the east: the plan turns right."""
    tp = trim(rigid6, 0.5, 0.0)
    x0 = tp.x.copy()
    x0[2] = 100.0
    dt = NMPCSettings().dt
    steps = dt * np.arange(1, N + 1)
    ref = np.column_stack([tp.horizontal_speed * steps, np.full(N, 5.0),
                           100.0 - tp.sink_rate * steps])
    return {"x0": x0, "ref_positions": ref, "ref_headings": np.zeros(N)}


def _nmpc(model: ParafoilModel, **settings: Any) -> NonlinearMPC:
    return NonlinearMPC(model, NMPCSettings(horizon=N, solver="sqp", compile=False, **settings))


SAFE = np.array([NMPCSettings().design_brake, 0.0])


def _assert_usable(res: StepResult) -> None:
    assert res.fallback is Fallback.NONE
    assert res.plan.shape == (N, 2) and np.all(np.isfinite(res.plan))
    np.testing.assert_array_equal(res.u, res.plan[0])
    assert 0.0 <= res.u[0] <= 1.0 and abs(res.u[1]) <= 1.0


def _assert_fallbacks(mpc: NonlinearMPC, plan: np.ndarray | None, failing: dict) -> None:
    """Failing steps apply ``plan[1:]`` one by one (if there is a plan), then the safe command."""
    before = mpc.fallbacks
    left = 0 if plan is None else len(plan) - 1
    for k in range(1, left + 3):
        res = mpc.solve(**failing)
        assert res.status is SolveStatus.FAILED and mpc.fallbacks == before + k
        if k <= left:
            assert plan is not None and res.fallback is Fallback.SHIFTED_PLAN, k
            np.testing.assert_array_equal(res.u, plan[k], err_msg=f"step {k}")
        else:
            assert res.fallback is Fallback.SAFE_COMMAND, k
            np.testing.assert_array_equal(res.u, SAFE)


def test_iteration_budget_gives_a_usable_iterate(rigid6, problem) -> None:
    mpc = _nmpc(rigid6, max_iter=1)
    res = mpc.solve(**problem)
    assert res.status is SolveStatus.MAX_ITER and res.iterations == 1
    _assert_usable(res)
    assert mpc.fallbacks == 0
    assert np.ptp(res.plan[:, 1]) > 0.05 and res.plan[0, 1] > 0.0  # turning right, not constant
    # then non-finite state: the rest of that plan, then the straight glide
    _assert_fallbacks(mpc, res.plan, {**problem, "x0": np.full(12, np.nan)})
    again = mpc.solve(**problem)  # and back to the budgeted solve
    assert again.status is SolveStatus.MAX_ITER
    _assert_usable(again)


def test_time_budget(rigid6, problem) -> None:
    mpc = _nmpc(rigid6, time_limit=1e-7)
    res = mpc.solve(**problem)
    assert res.status is SolveStatus.TIME_LIMIT, res.info
    assert mpc.fallbacks == (res.fallback is not Fallback.NONE)
    if res.fallback is Fallback.NONE:  # the iterate when time ran out
        _assert_usable(res)
        plan = res.plan
    else:  # the step itself failed: no plan yet, so the straight glide
        assert res.fallback is Fallback.SAFE_COMMAND
        np.testing.assert_array_equal(res.u, SAFE)
        plan = None
    _assert_fallbacks(mpc, plan, {**problem, "wind": (np.nan, 0.0, 0.0)})


@pytest.mark.parametrize(("name", "value"), [
    ("x0", np.r_[np.zeros(2), np.inf, np.zeros(9)]),
    ("ref_positions", np.full((N, 3), np.nan)),
    ("ref_headings", np.r_[np.zeros(N - 1), np.nan]),
    ("wind", (0.0, np.inf, 0.0)),
], ids=["x0", "ref_positions", "ref_headings", "wind"])
def test_non_finite_input_falls_back(rigid6, problem, name: str, value) -> None:
    mpc = _nmpc(rigid6, max_iter=1)
    _assert_fallbacks(mpc, None, {**problem, name: value})  # no plan yet: the straight glide
    plan = mpc.solve(**problem).plan
    _assert_fallbacks(mpc, plan, {**problem, name: value})


def test_wrong_shape_raises(rigid6, problem) -> None:
    mpc = _nmpc(rigid6, max_iter=1)
    with pytest.raises(SolverError):
        mpc.solve(**{**problem, "ref_headings": np.zeros(N + 1)})
    assert mpc.fallbacks == 0
