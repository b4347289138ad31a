"""Nonlinear MPC: agreement with the linear MPC near trim, RTI -> SQP -> IPOPT, KKT residuals,
fallbacks and settings validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mpc_parafoil.analysis.stiffness import StepLimit, rk4_growth
from mpc_parafoil.analysis.trim import TrimPoint, trim
from mpc_parafoil.control.base import Fallback, SolveStatus
from mpc_parafoil.control.lmpc import LinearMPC, LinearMPCSettings
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC, stable_substeps
from mpc_parafoil.errors import SolverError
from mpc_parafoil.model import ParafoilModel, build_model
from mpc_parafoil.model.integrators import rk4_step
from mpc_parafoil.model.vehicle import load_vehicle

N, DT = 10, 0.25
KKT_TOL = 1e-6  # both residuals of every solve reported SOLVED
RTI_TO_SQP_TOL = 1e-4  # first input of repeated RTI vs SQP
SQP_TO_IPOPT_TOL = 1e-3  # first input, SQP vs IPOPT
LMPC_TOL = 0.02  # first delta_a, NMPC vs linear MPC near trim (linearization + ZOH model gap)
# the solver tests' weights: the test problems below were built on them (q_cross 0.05, q_alt
# 0.3, the defaults before the turbulence retuning), where the first input is not saturated
SOLVER_WEIGHTS = {"q_cross": 0.05, "q_alt": 0.3}


@pytest.fixture(scope="module")
def glide(rigid6: ParafoilModel) -> TrimPoint:
    return trim(rigid6, 0.5, 0.0)


def _problem(tp: TrimPoint, psi0: float = 0.1, rate: float = 0.02
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """State at 500 m heading ``psi0``; straight-line positions, heading turning at ``rate``."""
    x0 = tp.x.copy()
    x0[2], x0[5] = 500.0, psi0
    t = DT * np.arange(1, N + 1)
    ref = np.vstack([tp.horizontal_speed * t, 0.0 * t, 500.0 - tp.sink_rate * t])
    return x0, ref, rate * t


@pytest.fixture(scope="module")
def sqp(rigid6: ParafoilModel) -> NonlinearMPC:
    return NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, solver="sqp", **SOLVER_WEIGHTS))


def test_first_delta_a_matches_linear_mpc(rigid6: ParafoilModel, glide: TrimPoint) -> None:
    """Heading-only weights (on the heading, as the linear MPC), same dt and N: near trim both
    give the same first delta_a."""
    ls = LinearMPCSettings(dt=DT, horizon=N, q_heading=1.0, r_input=0.05, r_rate=0.2,
                           terminal_weight=3.0, rate_max=1.0)
    ns = NMPCSettings(dt=DT, horizon=N, q_along=0.0, q_cross=0.0, q_alt=0.0, q_heading=1.0,
                      r_da=0.05, r_rate_da=0.2, terminal_weight=3.0, r_ds=100.0,
                      rate_da=1.0, solver="sqp", heading_error="heading")
    lmpc, nmpc = LinearMPC(rigid6, ls), NonlinearMPC(rigid6, ns)
    for psi0, rate in ((0.02, 0.0), (0.0, 0.005), (-0.01, 0.01)):
        x0, ref, hd = _problem(glide, psi0, rate)
        rl = lmpc.solve(x0[[3, 5, 9, 11]], hd, 0.0)
        rn = nmpc.solve(x0, ref, hd, (0.0, 0.0, 0.0), (0.5, 0.0))
        nmpc.reset()
        assert rn.status is SolveStatus.SOLVED
        assert abs(rl.u[0]) > 1e-3, "the test problem should ask for a turn"
        assert_allclose(rn.u[1], rl.u[0], atol=LMPC_TOL,
                        err_msg=f"first delta_a, NMPC vs LMPC, psi0 = {psi0}, rate = {rate}")


@pytest.mark.parametrize("psi0", [0.1, -0.3], ids=["small_error", "large_error"])
def test_rti_converges_to_sqp(rigid6: ParafoilModel, glide: TrimPoint, sqp: NonlinearMPC,
                              psi0: float) -> None:
    """Warm-started on another problem, then one RTI iteration per call with the state held
    fixed: the iterates contract to the SQP solution."""
    x0, ref, hd = _problem(glide, psi0)
    sqp.reset()
    r_sqp = sqp.solve(x0, ref, hd, (1.0, 0.5, 0.0), (0.5, 0.0))
    assert r_sqp.status is SolveStatus.SOLVED
    # cold_steps = 1: one iteration per call right after the cold start (the RTI measured here)
    rti = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, solver="rti", cold_steps=1,
                                            **SOLVER_WEIGHTS))
    xa, refa, hda = _problem(glide, 0.0, 0.0)
    first = rti.solve(xa, refa, hda, (0.0, 0.0, 0.0), (0.5, 0.0))
    assert first.info["cold_start"] and first.status is SolveStatus.SOLVED
    errors = []
    for _ in range(15):
        r = rti.solve(x0, ref, hd, (1.0, 0.5, 0.0), (0.5, 0.0), shift=False)
        assert r.fallback is Fallback.NONE and not r.info["cold_start"]
        errors.append(float(np.max(np.abs(r.u - r_sqp.u))))
    assert errors[0] > 10 * RTI_TO_SQP_TOL, "the first RTI iterate should not be converged yet"
    assert errors[-1] < RTI_TO_SQP_TOL, f"RTI after 15 calls vs SQP: {errors}"
    assert errors[4] < 0.1 * errors[0], f"no contraction: {errors}"
    assert r.primal_residual < KKT_TOL


def test_delta_s_is_weighted_about_ds_ref(rigid6: ParafoilModel, glide: TrimPoint,
                                          sqp: NonlinearMPC) -> None:
    """With no altitude weight, the symmetric brake plan follows the reference brake."""
    ns = NMPCSettings(dt=DT, horizon=N, solver="sqp", q_alt=0.0, q_along=0.0, r_rate_ds=0.0)
    c = NonlinearMPC(rigid6, ns)
    x0, ref, hd = _problem(glide, 0.0, 0.0)
    plans = {}
    for ds in (0.3, 0.8):
        c.reset()
        r = c.solve(x0, ref, hd, (0.0, 0.0, 0.0), (0.5, 0.0), ds_ref=ds)
        assert r.status is SolveStatus.SOLVED
        plans[ds] = r.plan[:, 0]
    # rate limited at 0.25 per step from 0.5, so at the reference from the second step on
    # (within the small pull of the cross-track and course terms)
    assert_allclose(plans[0.3][1:], 0.3, atol=0.02)
    assert_allclose(plans[0.8][1:], 0.8, atol=0.02)
    with pytest.raises(SolverError, match=r"ds_ref: expected shape \(\)"):
        c.solve(x0, ref, hd, ds_ref=[0.5, 0.5])  # type: ignore[arg-type]


def test_sqp_matches_ipopt_and_kkt(rigid6: ParafoilModel, glide: TrimPoint,
                                   sqp: NonlinearMPC) -> None:
    ipopt = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, solver="ipopt",
                                              **SOLVER_WEIGHTS))
    x0, ref, hd = _problem(glide, 0.4, 0.05)
    x0[3] = 0.3  # 17 deg of roll against a 35 deg soft bound
    results = []
    for c in (sqp, ipopt):
        c.reset()
        results.append(c.solve(x0, ref, hd, (2.0, -1.0, 0.0), (0.5, 0.1)))
    for name, r in zip(("sqp", "ipopt"), results, strict=True):
        assert r.status is SolveStatus.SOLVED, name
        assert r.primal_residual < KKT_TOL and r.dual_residual < KKT_TOL, \
            f"{name}: residuals {r.primal_residual:.3g}, {r.dual_residual:.3g}"
    assert_allclose(results[0].u, results[1].u, atol=SQP_TO_IPOPT_TOL,
                    err_msg="first input, SQP vs IPOPT")
    assert_allclose(results[0].cost, results[1].cost, rtol=1e-6, err_msg="cost, SQP vs IPOPT")


def test_closed_loop_solved_steps_meet_kkt(rigid6: ParafoilModel, glide: TrimPoint,
                                           sqp: NonlinearMPC) -> None:
    """Every step reported SOLVED (RTI and SQP) has both residuals below tolerance."""
    step = rk4_step(rigid6, 13)
    x0, ref, hd = _problem(glide, 0.2, 0.02)
    for c in (NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, solver="rti")), sqp):
        c.reset()
        x, u = x0.copy(), np.array([0.5, 0.0])
        for k in range(8):
            shift = glide.horizontal_speed * DT * k * np.array([[1.0], [0.0], [-0.0]])
            r = c.solve(x, ref + shift, hd + 0.02 * DT * k, (0.0, 0.0, 0.0), u)
            assert r.fallback is Fallback.NONE
            assert np.all(np.isfinite(r.predicted)) and r.plan.shape == (N, 2)
            if r.status is SolveStatus.SOLVED:
                assert max(r.primal_residual, r.dual_residual) < KKT_TOL, \
                    f"{c.settings.solver} step {k}: {r.primal_residual}, {r.dual_residual}"
            else:  # a usable iterate, reported as not optimal
                expected = (SolveStatus.SOLVED_INACCURATE if c.settings.solver == "rti"
                            else SolveStatus.MAX_ITER)
                assert r.status is expected, (c.settings.solver, k, r.status)
            u = r.u
            x = np.asarray(step(x, u, np.zeros(3), DT), dtype=float).ravel()


def test_fallbacks_counted(rigid6: ParafoilModel, glide: TrimPoint, sqp: NonlinearMPC) -> None:
    x0, ref, hd = _problem(glide)
    sqp.reset()
    before = sqp.fallbacks
    good = sqp.solve(x0, ref, hd)
    assert good.fallback is Fallback.NONE
    bad = ref.copy()
    bad[0, 3] = np.nan
    r1 = sqp.solve(x0, bad, hd)
    assert r1.status is SolveStatus.FAILED and r1.fallback is Fallback.SHIFTED_PLAN
    assert_allclose(r1.u, good.plan[1], err_msg="shifted plan")
    for _ in range(N - 2):
        r = sqp.solve(x0, bad, hd)
        assert r.fallback is Fallback.SHIFTED_PLAN
    r = sqp.solve(x0, bad, hd)
    assert r.fallback is Fallback.SAFE_COMMAND
    assert_allclose(r.u, [0.5, 0.0], err_msg="safe command")
    assert sqp.fallbacks - before == N
    tiny = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, solver="rti", qp_max_iter=1))
    r = tiny.solve(x0, ref, hd)
    assert r.status is SolveStatus.MAX_ITER and r.fallback is Fallback.SAFE_COMMAND
    assert tiny.fallbacks == 1


def test_cold_start_after_a_fallback_is_bounded(rigid6: ParafoilModel, glide: TrimPoint
                                                ) -> None:
    """A fallback forgets the solution: the next step is a cold start again, of at most
    ``cold_iterations`` (here 2), and so are the ``cold_steps - 1`` (here 1) after it, then
    one iteration per step; a far-off problem (0.4 rad of heading error) uses each budget."""
    s = NMPCSettings(dt=DT, horizon=N, cold_iterations=2, cold_steps=2, **SOLVER_WEIGHTS)
    rti = NonlinearMPC(rigid6, s)
    x0, ref, hd = _problem(glide, 0.4, 0.05)
    bad = ref.copy()
    bad[0, 3] = np.nan
    for round_ in range(2):  # at release, then after the fallback
        steps = [rti.solve(x0, ref, hd) for _ in range(4)]
        assert [r.iterations for r in steps] == [2, 2, 1, 1], f"round {round_}"
        assert [r.info["cold_start"] for r in steps] == [True, False, False, False]
        assert all(r.status is SolveStatus.SOLVED_INACCURATE for r in steps[:2])
        assert rti.solve(x0, bad, hd).fallback is Fallback.SHIFTED_PLAN
    assert rti.fallbacks == 2


def test_condensed_qp_matches_the_sparse_qp(rigid6: ParafoilModel, glide: TrimPoint) -> None:
    """One SQP iteration with the QP condensed onto DAQP and with the sparse QP on OSQP (tight
    tolerance, polished) from the same cold guess: the same step, the same residuals."""
    x0, ref, hd = _problem(glide, 0.4, 0.05)
    x0[3] = 0.3
    out = {}
    for qp in ("daqp", "osqp"):
        # the same (Gauss-Newton) QP on both: the SQP on DAQP defaults to the exact Hessian,
        # which the OSQP path does not have
        c = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, solver="sqp", max_iter=1,
                                              qp_solver=qp, qp_eps=1e-10, qp_polish=True,
                                              hessian="gauss-newton"))
        out[qp] = c.solve(x0, ref, hd, (2.0, -1.0, 0.0), (0.5, 0.1))
    a, b = out["daqp"], out["osqp"]
    assert a.fallback is Fallback.NONE and b.fallback is Fallback.NONE
    assert_allclose(a.plan, b.plan, atol=1e-7, err_msg="input plan, DAQP vs OSQP")
    assert_allclose(a.predicted, b.predicted, atol=1e-6, err_msg="states, DAQP vs OSQP")
    assert_allclose(a.dual_residual, b.dual_residual, rtol=1e-6, atol=1e-9)
    assert_allclose(a.primal_residual, b.primal_residual, rtol=1e-6, atol=1e-12)
    assert a.info["qp_solver"] == "daqp" and b.info["qp_solver"] == "osqp"


@pytest.mark.parametrize("qp_solver", ["daqp", "osqp"])
def test_infeasible_qp_falls_back(rigid6: ParafoilModel, glide: TrimPoint,
                                  qp_solver: str) -> None:
    """The last brake setting 0.6 above the box: the rate limit (0.25 per step) and the box
    cannot both hold at the first step, the QP is infeasible, the safe command is applied."""
    x0, ref, hd = _problem(glide)
    c = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, qp_solver=qp_solver))
    r = c.solve(x0, ref, hd, (0.0, 0.0, 0.0), (1.6, 0.0))
    assert r.status is SolveStatus.INFEASIBLE, r.info
    assert r.fallback is Fallback.SAFE_COMMAND and c.fallbacks == 1
    assert_allclose(r.u, [0.5, 0.0])


def test_shape_errors(sqp: NonlinearMPC, glide: TrimPoint) -> None:
    x0, ref, hd = _problem(glide)
    with pytest.raises(SolverError, match=r"ref_headings: expected shape \(10,\)"):
        sqp.solve(x0, ref, hd[:-1])
    with pytest.raises(SolverError, match=r"x0: expected shape \(12,\)"):
        sqp.solve(x0[:9], ref, hd)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"dt": 0.0}, r"NMPCSettings\.dt: expected"),
    ({"dt": math.nan}, r"NMPCSettings\.dt: expected"),
    ({"horizon": 0}, r"NMPCSettings\.horizon: expected"),
    ({"horizon": 2.5}, r"NMPCSettings\.horizon: expected"),
    ({"substeps": -1}, r"NMPCSettings\.substeps: expected"),
    ({"q_heading": -1.0}, r"NMPCSettings\.q_heading: expected"),
    ({"r_ds": 0.0}, r"NMPCSettings\.r_ds: expected"),
    ({"r_da": 0.0, "r_rate_da": 0.0}, r"expected r_da or r_rate_da > 0"),
    ({"da_max": 1.5}, r"NMPCSettings\.da_max: expected"),
    ({"ds_min": 0.6, "ds_max": 0.4}, r"NMPCSettings\.ds_max: expected"),
    ({"rate_da": 0.0}, r"NMPCSettings\.rate_da: expected"),
    ({"phi_max": 2.0}, r"NMPCSettings\.phi_max: expected"),
    ({"slack_l2": 0.0}, r"NMPCSettings\.slack_l2: expected"),
    ({"design_brake": 1.2}, r"NMPCSettings\.design_brake: expected"),
    ({"solver": "qrqp"}, r"NMPCSettings\.solver: expected 'rti', 'sqp' or 'ipopt'"),
    ({"max_iter": 0}, r"NMPCSettings\.max_iter: expected"),
    ({"cold_iterations": -1}, r"NMPCSettings\.cold_iterations: expected a valid value "
     r"\(an integer >= 0.*got -1"),
    ({"cold_iterations": 2.5}, r"NMPCSettings\.cold_iterations: expected.*got 2\.5"),
    ({"cold_steps": 0}, r"NMPCSettings\.cold_steps: expected a valid value "
     r"\(an integer >= 1.*got 0"),
    ({"time_limit": -1.0}, r"NMPCSettings\.time_limit: expected"),
    ({"kkt_tol": 0.0}, r"NMPCSettings\.kkt_tol: expected"),
    ({"qp_max_iter": 0}, r"NMPCSettings\.qp_max_iter: expected"),
    ({"compile": 1}, r"NMPCSettings\.compile: expected a bool"),
    ({"terminal_weight": True}, r"NMPCSettings\.terminal_weight: expected"),
    ({"qp_polish": 1}, r"NMPCSettings\.qp_polish: expected a bool or None"),
    ({"heading_error": "track"}, r"NMPCSettings\.heading_error: expected 'course' or"),
    ({"hessian": "newton"}, r"NMPCSettings\.hessian: expected one of"),
    ({"hessian": "exact", "solver": "ipopt"}, r"NMPCSettings\.hessian: expected 'exact' only"),
    ({"hessian": "exact", "solver": "sqp", "qp_solver": "osqp"},
     r"NMPCSettings\.hessian: expected 'exact' only"),
], ids=["dt_zero", "dt_nan", "horizon_zero", "horizon_float", "substeps_negative",
        "q_heading_negative", "r_ds_zero", "no_da_weight", "da_max", "ds_box", "rate_da",
        "phi_max", "slack_l2", "design_brake", "solver", "max_iter", "cold_iterations_negative",
        "cold_iterations_float", "cold_steps_zero", "time_limit", "kkt_tol",
        "qp_max_iter", "compile", "bool_weight", "qp_polish", "heading_error", "hessian",
        "hessian_ipopt", "hessian_osqp"])
def test_settings_validation(kwargs: dict, match: str) -> None:
    with pytest.raises(SolverError, match=match):
        NMPCSettings(**kwargs)


def test_polishing_by_solver() -> None:
    assert not NMPCSettings(solver="rti").polish and NMPCSettings(solver="sqp").polish
    assert NMPCSettings(solver="rti", qp_polish=True).polish


def test_cold_budget_by_solver() -> None:
    """The cold start's budget: ``cold_iterations`` for the RTI, within ``max_iter``, all of
    ``max_iter`` when 0 and for the SQP (which iterates to convergence every call)."""
    assert NMPCSettings(cold_iterations=3).cold_budget == 3
    assert NMPCSettings(cold_iterations=3, max_iter=2).cold_budget == 2
    assert NMPCSettings(cold_iterations=0, max_iter=40).cold_budget == 40
    assert NMPCSettings(solver="sqp", cold_iterations=3).cold_budget == 50


def test_hessian_by_solver() -> None:
    """The SQP on DAQP defaults to the exact Hessian; RTI (and so the generated C), the OSQP
    path and IPOPT's settings to Gauss-Newton (IPOPT has its own)."""
    assert NMPCSettings(solver="sqp").exact_hessian
    assert not NMPCSettings(solver="sqp", hessian="gauss-newton").exact_hessian
    assert not NMPCSettings(solver="sqp", qp_solver="osqp").exact_hessian
    assert not NMPCSettings().exact_hessian and NMPCSettings(hessian="exact").exact_hessian
    assert not NMPCSettings(solver="ipopt").exact_hessian
    assert NMPCSettings().resolved_hessian == "gauss-newton"
    assert NMPCSettings(hessian="euler").resolved_hessian == "euler"
    with pytest.raises(SolverError, match=r"NMPCSettings\.hessian: expected 'euler' only"):
        NMPCSettings(hessian="euler", qp_solver="osqp")


def test_auto_substeps() -> None:
    """The accuracy rule: sub-steps of at most 62.5 ms (docs/codegen.md, "The default")."""
    assert NMPCSettings().n_substeps == 4
    assert NMPCSettings(dt=1.0).n_substeps == 16
    assert NMPCSettings(dt=0.25, substeps=11).n_substeps == 11


def _limit(step: float) -> StepLimit:
    return StepLimit(step, 2.785 / step, complex(-2.785 / step), 0.0, 1.0, 5)


def test_substeps_follow_the_model_stability_limit() -> None:
    """Automatic: 62.5 ms sub-steps unless 85 % of the model's RK4 limit is finer; set: refused
    past the limit, with the count that would do."""
    assert stable_substeps(NMPCSettings(), _limit(0.0233)) == 13  # warg-2006-seed-inertia
    assert stable_substeps(NMPCSettings(), _limit(0.168)) == 4  # warg-2006: accuracy rules
    assert stable_substeps(NMPCSettings(), _limit(0.06)) == 5  # 0.25 / (0.85 * 0.06) = 4.9
    assert stable_substeps(NMPCSettings(), _limit(0.000997)) == 296  # seed6 verbatim
    assert stable_substeps(NMPCSettings(substeps=2), _limit(0.268)) == 2
    assert stable_substeps(NMPCSettings(substeps=11), _limit(0.0233)) == 11
    with pytest.raises(SolverError, match=r"NMPCSettings\.substeps: expected dt / substeps <= "
                       r"0\.0233 s .*got 0\.025 s; use substeps >= 11"):
        stable_substeps(NMPCSettings(substeps=10), _limit(0.0233))


def test_unstable_substeps_refused_for_the_model(rigid6: ParafoilModel) -> None:
    """10 sub-steps of 25 ms pass the settings but not the seed-inertia warg-2006's yaw mode
    (119 1/s in the tightest turn without symmetric brake: |R(h lambda)| = 1.34 > 1); the
    component inertia's roll-yaw mode (16.7 1/s) refuses only a single 0.25 s step."""
    stiff = build_model(load_vehicle("warg-2006-seed-inertia"), "rigid6")
    with pytest.raises(SolverError, match=r"expected dt / substeps <= 0\.02333 s \(RK4 stability "
                       r"of the fastest mode of warg-2006-seed-inertia, 119\.4 1/s at "
                       r"delta_s = 0, delta_a = 1\), got 0\.025 s"):
        NonlinearMPC(stiff, NMPCSettings(substeps=10, compile=False))
    with pytest.raises(SolverError, match=r"expected dt / substeps <= 0\.168\d* s .* of "
                       r"warg-2006, 16\.7\d* 1/s at delta_s = 0, delta_a = 1\), got 0\.25 s; "
                       r"use substeps >= 2"):
        NonlinearMPC(rigid6, NMPCSettings(substeps=1, compile=False))
    assert NonlinearMPC(rigid6, NMPCSettings(substeps=2, compile=False)).substeps == 2
    c = NonlinearMPC(stiff, NMPCSettings(dt=DT, horizon=N, compile=False))
    assert c.substeps == 13 > NMPCSettings().n_substeps  # stability rules, not accuracy
    assert c.step_limit.step == pytest.approx(0.02333, rel=1e-3)
    assert rk4_growth(0.025 * c.step_limit.eigenvalue) == pytest.approx(1.343, abs=1e-3)
    assert rk4_growth(DT / c.substeps * c.step_limit.eigenvalue) < 0.5


def test_nmpc_autopilot_lands_on_a_ground_target() -> None:
    """Released 20 m above a straight path to a ground point, 5 m right of it and 20 deg off
    its track: the NMPC autopilot joins the path and lands on its end point."""
    from mpc_parafoil import build_model, load_vehicle, trim
    from mpc_parafoil.flight.autopilot import NMPCAutopilot
    from mpc_parafoil.flight.loop import fly
    from mpc_parafoil.guidance.path import PathDatabase

    model = build_model(load_vehicle("warg-2006"), "rigid6")
    tp = trim(model, 0.5)
    end = np.array([30.0 * tp.glide_ratio, 0.0, 0.0])
    path = PathDatabase(np.array([[0.0, 0.0, 30.0], end]))
    x0 = tp.x.copy()
    x0[1], x0[2], x0[5] = 5.0, 30.0, math.radians(-20.0)
    log = fly(model, NMPCAutopilot(model, path), x0, t_max=40.0)
    assert log.end == "ground"
    assert all(np.isfinite(log.solve_time)) and set(log.fallback) == {"none"}
    miss = np.hypot(*(log.x[-1, :2] - end[:2]))
    assert miss < 1.0, f"landing {miss:.2f} m from the path's end"
    assert abs(log.x[-1, 1]) < 0.1, "lateral landing error"
