"""The SQP converges to the NLP's optimum, and the RTI contracts toward it.

On the closed-loop problems of ``bench/nmpc.py`` (N = 20, a straight glide into a 3 deg/s turn
in a 1.1 m/s wind) the SQP with the exact Hessian of the Lagrangian (``hessian="exact"``, the
default of ``solver="sqp"``) stops SOLVED within the issue's 20 iterations (Newton's quadratic
convergence: 3-5 on these problems), both residuals below 1e-6, at IPOPT's solution (exact
Hessian, the same NLP). The Gauss-Newton SQP took 14-38 iterations there and stopped at its
50-iteration limit from the seventh problem on.

Why: Gauss-Newton drops the curvature of the dynamics weighted by their multipliers (that of
the residuals is small), and the full-step Gauss-Newton iteration (what RTI repeats) then
contracts at the spectral radius of ``I - G^{-1} E`` on the free inputs (``G``, ``E`` the
condensed Gauss-Newton and exact Hessians at the optimum, :func:`gauss_newton_rate`). With
the brake weight ``r_ds = 0.1`` of the earlier default it is 0.92 on the last of the problems
and 1.11 on the first, where the RTI on the frozen problem cannot converge; with today's
``r_ds = 1`` (curvature the Gauss-Newton Hessian holds exactly) 0.51-0.59 on all twelve. The
exact-Hessian RTI converges on both, and so does the RTI with Gauss-Newton plus the dynamics'
curvature by one Euler step per interval (``hessian="euler"``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.control.base import SolveStatus
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.control.nmpc_exact import gauss_newton_rate
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.integrators import rk4_step

DT, N, STEPS = 0.25, 20, 12
WIND = np.array([1.0, 0.5, 0.0])
TURN_RATE = np.deg2rad(3.0)
FIRST_INPUT_TOL = 1e-3  # the bound on the SQP's first input against IPOPT's
SQP_ITER_MAX = 20  # the bound on the SQP's iterations
KKT_TOL = 1e-6  # the bound on both residuals
RTI_CALLS = 60


def _reference(speed: float, sink: float, t0: float) -> tuple[np.ndarray, np.ndarray]:
    """``bench/nmpc.py``'s reference: positions (3, N) and courses (N) from ``t0``."""
    t = t0 + DT * np.arange(1, N + 1)
    psi = TURN_RATE * np.clip(t - 5.0, 0.0, None)
    tt = np.clip(t - 5.0, 0.0, None)
    R = speed / TURN_RATE
    pn = np.minimum(t, 5.0) * speed + R * np.sin(TURN_RATE * tt)
    pe = R * (1.0 - np.cos(TURN_RATE * tt))
    course = np.arctan2(speed * np.sin(psi) + WIND[1], speed * np.cos(psi) + WIND[0])
    return np.vstack([pn + WIND[0] * t, pe + WIND[1] * t, 500.0 - sink * t]), course


@pytest.fixture(scope="module")
def problems(rigid6: ParafoilModel) -> list[tuple[np.ndarray, ...]]:
    """``bench/nmpc.py``'s sequence: the closed loop of the default RTI, recorded."""
    tp = trim(rigid6, 0.5)
    plant = rk4_step(rigid6, 13)
    rti = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N))
    x = np.asarray(tp.x, dtype=float).copy()
    x[2], x[5] = 500.0, 0.1
    u = np.array([0.5, 0.0])
    out = []
    for k in range(STEPS):
        ref, course = _reference(tp.horizontal_speed, tp.sink_rate, k * DT)
        out.append((x.copy(), ref, course, WIND, u.copy()))
        u = rti.solve(x, ref, course, WIND, u).u
        x = np.asarray(plant(x, u, WIND, DT), dtype=float).ravel()
    return out


@pytest.fixture(scope="module")
def sqp(rigid6: ParafoilModel) -> NonlinearMPC:
    return NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, solver="sqp"))


@pytest.mark.slow
def test_sqp_converges_to_ipopt_on_the_bench_sequence(rigid6, problems, sqp) -> None:
    assert sqp.settings.exact_hessian
    ipopt = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, solver="ipopt"))
    sqp.reset()
    for k, prob in enumerate(problems):
        rs, ri = sqp.solve(*prob), ipopt.solve(*prob)
        assert ri.status is SolveStatus.SOLVED
        assert rs.status is SolveStatus.SOLVED, f"step {k}: {rs.status} after {rs.iterations}"
        assert rs.iterations <= SQP_ITER_MAX, f"step {k}"
        assert rs.primal_residual <= KKT_TOL and rs.dual_residual <= KKT_TOL, f"step {k}"
        assert np.max(np.abs(rs.u - ri.u)) <= FIRST_INPUT_TOL, f"step {k}"
        assert rs.cost <= ri.cost + 1e-4  # the same optimum, not another local one


def _rti_errors(mpc: NonlinearMPC, prob: tuple[np.ndarray, ...], w_opt: np.ndarray,
                calls: int) -> np.ndarray:
    """``|w - w*|_inf`` after each of ``calls`` RTI iterations on the frozen problem, from
    the cold rollout (``max_iter = 1``: the cold start is one iteration too)."""
    mpc.reset()
    errors = []
    for _ in range(calls):
        r = mpc.solve(*prob, shift=False)
        assert r.fallback.value == "none"
        errors.append(float(np.max(np.abs(mpc._w - w_opt))))
    return np.array(errors)


def _observed_rate(errors: np.ndarray) -> float:
    """Geometric rate of ``errors`` over the last two thirds of the calls above the roundoff
    floor (1e-9): a linear fixed-point iteration near its fixed point."""
    above = np.flatnonzero(errors > 1e-9)
    lo, hi = int(above[len(above) // 3]), int(above[-1])
    assert hi - lo >= 10, f"too few calls above the roundoff floor: {errors}"
    return math.exp(math.log(errors[hi] / errors[lo]) / (hi - lo))


OLD_WEIGHTS = {"r_ds": 0.1}  # before r_ds = 1: a Gauss-Newton rate above 1 on the first problem


@pytest.mark.parametrize("weights", [{}, OLD_WEIGHTS], ids=["default", "r_ds_0.1"])
def test_rti_contracts_at_the_gauss_newton_rate(rigid6, problems, weights) -> None:
    """RTI from the SQP's start on a frozen problem: where the Gauss-Newton rate at the
    optimum is below 1 its distance to the optimum falls geometrically at that rate (a linear
    fixed-point iteration near its fixed point); where it is above 1 it does not converge; the
    exact-Hessian RTI converges on both (Newton). With the default weights the rate is below 1
    on the first and the last problem (the brake weight ``r_ds = 1`` is curvature the
    Gauss-Newton Hessian holds exactly); with ``r_ds = 0.1`` it is above 1 on the first."""
    sqp = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, solver="sqp", **weights))
    gn = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, max_iter=1, **weights))
    ex = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, max_iter=1, hessian="exact",
                                           **weights))
    eu = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, max_iter=1, hessian="euler",
                                           **weights))
    rates = {}
    for k in (STEPS - 1, 0):
        prob = problems[k]
        sqp.reset()
        rs = sqp.solve(*prob)
        assert rs.status is SolveStatus.SOLVED and rs.iterations <= SQP_ITER_MAX
        assert sqp._w is not None and sqp._exact is not None
        w_opt = sqp._w.copy()
        rates[k] = gauss_newton_rate(gn, sqp._exact, w_opt, sqp._params(*prob))
        e_gn = _rti_errors(gn, prob, w_opt, RTI_CALLS)
        e_ex = _rti_errors(ex, prob, w_opt, 8)
        assert e_ex[0] > 1e-2 and e_ex[-1] < 1e-8, f"exact-Hessian RTI, problem {k}: {e_ex}"
        # the Euler curvature: linear, at a local rate of 0.16-0.18 on these problems (the
        # Gauss-Newton rate's computation with its Hessian, docs/controllers.md): 1e-5 in 8
        e_eu = _rti_errors(eu, prob, w_opt, 8)
        assert e_eu[-1] < 1e-5 * e_eu[0], f"Euler-curvature RTI, problem {k}: {e_eu}"
        if rates[k] > 1.0:
            assert e_gn[-10:].min() > 1e-2, "a rate above 1: no convergence to the optimum"
        else:
            assert 0.3 < rates[k] < 1.0
            assert e_gn[-1] < 0.01 * e_gn[0], f"no contraction: {e_gn}"
            live = e_gn[:int(np.flatnonzero(e_gn > 1e-9)[-1]) + 1]
            assert np.all(live[10::10] < live[:-10:10]), "not falling over every 10 calls"
            observed = _observed_rate(e_gn)
            assert abs(observed - rates[k]) < 0.03, (observed, rates[k])
    if weights:
        assert rates[0] > 1.0 and rates[STEPS - 1] < 1.0
    else:
        assert max(rates.values()) < 0.7, rates


COLD = 3  # cold-start iterations of the bounded cold start's test


@pytest.mark.parametrize("cold_steps", [1, 3], ids=["cold_start_only", "three_steps"])
def test_bounded_cold_start_then_rti_contracts_at_the_gauss_newton_rate(
        rigid6, problems, sqp, cold_steps: int) -> None:
    """``cold_iterations = COLD`` on the frozen last problem: the cold start (and the
    ``cold_steps - 1`` calls after it) stops after COLD full Gauss-Newton steps, not converged
    (``SOLVED_INACCURATE``), each later RTI call is one more step of the same fixed-point map,
    so after ``j`` calls the iterate is the one-iteration RTI's after as many iterations in
    all; the first input then approaches the SQP's at the Gauss-Newton rate at the optimum
    (the spectral radius of ``I - G^{-1} E``, computed from the Hessians, not the iterates)."""
    prob = problems[STEPS - 1]
    sqp.reset()
    rs = sqp.solve(*prob)
    assert rs.status is SolveStatus.SOLVED and sqp._w is not None and sqp._exact is not None
    w_opt, u_opt = sqp._w.copy(), rs.u.copy()
    one = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, max_iter=1))
    rate = gauss_newton_rate(one, sqp._exact, w_opt, sqp._params(*prob))
    assert 0.3 < rate < 1.0
    e_one = _rti_errors(one, prob, w_opt, RTI_CALLS)
    bounded = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, cold_iterations=COLD,
                                                cold_steps=cold_steps))
    assert bounded.settings.cold_budget == COLD
    calls = RTI_CALLS - (COLD - 1) * cold_steps
    e_w, e_u, its = [], [], []
    for j in range(calls):
        r = bounded.solve(*prob, shift=False)
        assert r.fallback.value == "none" and r.info["cold_start"] == (j == 0)
        if j < cold_steps:
            assert r.status is SolveStatus.SOLVED_INACCURATE
        its.append(r.iterations)
        e_w.append(float(np.max(np.abs(bounded._w - w_opt))))
        e_u.append(float(np.max(np.abs(r.u - u_opt))))
    assert its == [COLD] * cold_steps + [1] * (calls - cold_steps)
    np.testing.assert_allclose(e_w, e_one[np.cumsum(its) - 1], rtol=1e-6, atol=1e-12,
                               err_msg="bounded cold start + RTI vs one-iteration RTI")
    e_u_arr = np.array(e_u)
    assert e_u_arr[-1] < 0.01 * e_u_arr[0], f"first input not approaching the SQP's: {e_u}"
    observed = _observed_rate(e_u_arr)
    assert abs(observed - rate) < 0.03, (observed, rate)


def test_exact_hessian_is_the_derivative_of_the_lagrangian_gradient(rigid6) -> None:
    """The QP Hessian of ``hessian="exact"`` against central differences of the gradient of
    the Lagrangian, ``grad f + J_g' lambda + J_c' y``, all from the same linearization, at a
    perturbed guess with seeded multipliers (a short horizon, CasADi's VM)."""
    import scipy.sparse as sp

    n = 3
    mpc = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=n, solver="sqp", compile=False))
    ex = mpc._exact
    assert ex is not None
    tp = trim(rigid6, 0.5)
    x0 = np.asarray(tp.x, dtype=float).copy()
    x0[2] = 500.0
    t = DT * np.arange(1, n + 1)
    ref = np.vstack([tp.horizontal_speed * t, 2.0 + 0.0 * t, 500.0 - tp.sink_rate * t])
    p = mpc._params(x0, ref, 0.05 * t, WIND, (0.5, 0.0))
    rng = np.random.default_rng(19)
    w = mpc.initial_guess(p, None) + 1e-3 * rng.standard_normal(mpc.nw)
    lam = rng.standard_normal(len(ex.lam))

    def outs(wv: np.ndarray) -> list[np.ndarray]:
        return [np.asarray(v, dtype=float).ravel(order="F") for v in ex.function(wv, p, lam)]

    A_sp, P_sp = mpc.problem.jacobian_sparsity, ex.P_sparsity
    A = sp.csc_matrix((np.zeros(A_sp.nnz()), np.array(A_sp.row()), np.array(A_sp.colind())),
                      shape=A_sp.shape)

    def lagrangian_gradient(wv: np.ndarray) -> np.ndarray:
        o = outs(wv)
        A.data[:] = o[-1]
        return o[1] + A.T @ lam

    U = sp.csc_matrix((outs(w)[4], np.array(P_sp.row()), np.array(P_sp.colind())),
                      shape=P_sp.shape).toarray()
    H = U + U.T - np.diag(np.diag(U))
    h = 1e-6
    fd = np.column_stack([(lagrangian_gradient(w + h * e) - lagrangian_gradient(w - h * e))
                          / (2 * h) for e in np.eye(mpc.nw)])
    np.testing.assert_allclose(H, 0.5 * (fd + fd.T), atol=1e-5 * max(1.0, np.abs(fd).max()))


def test_indefinite_condensed_hessian_gets_the_levenberg_shift(rigid6) -> None:
    """A condensed Hessian made indefinite on purpose (its inputs' and slacks' diagonal
    lowered, in ``P_c`` and ``Px`` alike): DAQP's factorization refuses it, the shift makes it
    definite (least eigenvalue ``EIG_FLOOR`` times the larger of the largest and 1) and the QP
    solves."""
    from mpc_parafoil.control.nmpc_exact import EIG_FLOOR

    n = 3
    mpc = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=n, solver="sqp", compile=False))
    ex = mpc._exact
    assert ex is not None
    tp = trim(rigid6, 0.5)
    x0 = np.asarray(tp.x, dtype=float).copy()
    t = DT * np.arange(1, n + 1)
    ref = np.vstack([tp.horizontal_speed * t, 0.0 * t, -tp.sink_rate * t])
    p = mpc._params(x0, ref, 0.0 * t, WIND, (0.5, 0.0))
    outs = ex.linearize(mpc.initial_guess(p, None), p)
    nz = len(outs[6])
    Pc = outs[5].reshape(nz, nz, order="F")
    drop = np.linalg.eigvalsh(Pc)[-1] + 1.0  # below zero on the whole diagonal
    outs[5][::nz + 1] -= drop
    outs[4][ex._zdiag] -= drop
    res = ex.solve(outs)
    assert res.status is SolveStatus.SOLVED and ex.delta > 0.0
    ev = np.linalg.eigvalsh(outs[5].reshape(nz, nz, order="F"))
    assert ev[0] >= 0.99 * EIG_FLOOR  # EIG_FLOOR times the largest before, here below 1
