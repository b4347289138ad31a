"""Linear MPC: optimality (KKT) of every OSQP solution, backend agreement, closed form,
fallbacks, settings validation, heading tracking on the nonlinear model."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

from mpc_parafoil import build_model, load_vehicle, trim
from mpc_parafoil.control import Fallback, LinearMPC, LinearMPCSettings, SolveStatus
from mpc_parafoil.errors import SolverError
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.simulation.simulate import Simulator

KKT_TOL = 1e-4  # OSQP at eps 1e-6 with polishing: residuals of the scaled problem


@pytest.fixture(scope="module")
def mpc() -> LinearMPC:
    return LinearMPC(build_model(load_vehicle("warg-2006"), "rigid6"))


def _kkt(qp: dict, z: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Primal residual, dual residual and complementarity of l <= A z <= u."""
    P, q, A, lo, up = qp["P"], qp["q"], qp["A"], qp["l"], qp["u"]
    Az = A @ z
    prim = float(np.max(np.maximum(lo - Az, 0) + np.maximum(Az - up, 0)))
    dual = float(np.max(np.abs(P @ z + q + A.T @ y)))
    comp = float(np.max(np.abs(np.minimum(y, 0) * (Az - lo)) + np.abs(np.maximum(y, 0)
                                                                         * (up - Az))))
    return prim, dual, comp


CASES = [
    (np.zeros(4), np.full(10, 0.05), 0.0),
    (np.zeros(4), np.full(10, 1.5), 0.0),      # saturating: box and rate active
    (np.array([0.1, -0.4, 0.02, -0.05]), np.linspace(-0.4, 0.6, 10), 0.3),
    (np.array([-0.05, 2.0, 0.0, 0.1]), np.full(10, 2.0 - 3.0), -0.8),
]


@pytest.mark.parametrize(("x0", "ref", "u_prev"), CASES,
                         ids=["small", "saturating", "mixed", "big-left"])
def test_osqp_solution_satisfies_kkt_and_matches_clarabel(mpc, x0, ref, u_prev) -> None:
    mpc.reset()
    res = mpc.solve(x0, ref, u_prev)
    assert res.status is SolveStatus.SOLVED and res.fallback is Fallback.NONE
    qp = mpc.qp(x0, ref, u_prev)
    z = np.concatenate([res.predicted.ravel(), res.plan.ravel()])
    # solve the same problem again: the same solution, now with its multipliers
    y = np.asarray(mpc._solver.solve(raise_error=False).y)
    prim, dual, comp = _kkt(qp, z, y)
    assert prim < KKT_TOL and dual < KKT_TOL and comp < KKT_TOL, (prim, dual, comp)
    sol = qpsolvers.solve_problem(mpc.qpsolvers_problem(x0, ref, u_prev), solver="clarabel")
    assert sol.found and sol.is_optimal(1e-6)
    np.testing.assert_allclose(res.plan.ravel(), sol.x[-10:], atol=1e-4,
                               err_msg="OSQP and Clarabel disagree on the input sequence")


def test_unconstrained_mpc_equals_the_closed_form(mpc) -> None:
    mpc.reset()
    x0 = np.array([0.02, 0.0, 0.0, 0.01])
    ref = np.linspace(0.0, 0.08, 10)
    res = mpc.solve(x0, ref, 0.01)
    assert np.max(np.abs(res.plan)) < 0.5 * mpc.settings.rate_max  # no constraint active
    np.testing.assert_allclose(res.plan.ravel(), mpc.unconstrained(x0, ref, 0.01), atol=1e-5)


def test_solution_respects_box_and_rate(mpc) -> None:
    mpc.reset()
    res = mpc.solve(np.zeros(4), np.full(10, 3.0), 0.0)
    plan = res.plan.ravel()
    s = mpc.settings
    assert np.max(np.abs(plan)) <= s.da_max + 1e-6
    steps = np.diff(np.concatenate([[0.0], plan]))
    assert np.max(np.abs(steps)) <= s.rate_max * s.dt + 1e-6


def test_failed_solve_falls_back_to_the_shifted_plan_then_the_safe_command() -> None:
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    mpc = LinearMPC(model, LinearMPCSettings(max_iter=2000))
    good = mpc.solve(np.zeros(4), np.full(10, 0.5), 0.0)
    plan = good.plan.ravel()
    mpc._solver.update_settings(max_iter=1)  # force OSQP to give up
    first = mpc.solve(np.zeros(4), np.full(10, 0.7), float(plan[0]))
    assert first.status is SolveStatus.MAX_ITER
    assert first.fallback is Fallback.SHIFTED_PLAN
    assert first.u[0] == pytest.approx(plan[1])
    for _ in range(9):
        last = mpc.solve(np.zeros(4), np.full(10, 0.7), 0.0)
    assert last.fallback is Fallback.SAFE_COMMAND and last.u[0] == 0.0
    assert mpc.fallbacks == 10


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"dt": 0.0}, "dt"), ({"horizon": 0}, "horizon"), ({"q_heading": 0.0}, "q_heading"),
    ({"da_max": 1.5}, "da_max"), ({"rate_max": -1.0}, "rate_max"),
    ({"design_brake": 2.0}, "design_brake"), ({"max_iter": 0}, "max_iter"),
    ({"r_input": float("nan")}, "r_input"),
], ids=["dt", "horizon", "q", "da_max", "rate", "brake", "iter", "nan"])
def test_settings_validation(kwargs: dict, field: str) -> None:
    with pytest.raises(SolverError, match=rf"LinearMPCSettings\.{field}: expected"):
        LinearMPCSettings(**kwargs)


def test_vector_validation(mpc) -> None:
    with pytest.raises(SolverError, match=r"psi_ref: expected 10 finite headings"):
        mpc.solve(np.zeros(4), np.zeros(3))
    with pytest.raises(SolverError, match=r"x0: expected 4 finite values"):
        mpc.solve(np.zeros(3), np.zeros(10))
    # non-finite values are not a usage error: the step falls back (tests/test_budgets.py)
    assert mpc.solve(np.full(4, np.nan), np.zeros(10)).status is SolveStatus.FAILED


def test_heading_step_on_the_nonlinear_model_has_no_steady_error(rigid6: ParafoilModel) -> None:
    """Closed loop on rigid6 at 1 s: a 0.5 rad heading step settles without error."""
    mpc = LinearMPC(rigid6)
    tp = trim(rigid6, mpc.settings.design_brake, 0.0)
    x = tp.x.copy()
    x[2] = 1000.0
    plant = Simulator(rigid6, dt=0.01)
    u = tp.u.copy()
    for _ in range(40):
        res = mpc.solve(x[[3, 5, 9, 11]], np.full(10, 0.5), float(u[1]))
        u[1] = res.u[0]
        for _ in range(100):
            x = plant.step(x, u, np.zeros(3))
    assert abs(x[5] - 0.5) < 1e-3, f"heading error {x[5] - 0.5:.2e} rad after 40 s"
