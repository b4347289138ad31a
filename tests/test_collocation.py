"""Implicit Runge-Kutta collocation (mpc_parafoil.collocation): order, L-stability, Newton,
sensitivities against finite differences and CasADi's own collocation integrator, C."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.analysis.linearize import linearize
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.collocation import (
    CollocationSettings,
    amplification,
    collocation_interval,
    lu_factor,
    lu_solve,
    tableau,
)
from mpc_parafoil.errors import ModelError
from mpc_parafoil.model import ParafoilModel

SEED = 1906
YAW_RATE = 115.0  # 1/s: the yaw damping of warg-2006-seed-inertia in the straight glide


@pytest.fixture(scope="module")
def stiff() -> ParafoilModel:
    """Today's warg-2006 (the seed's inertia): yaw mode about -115 1/s."""
    return build_model(load_vehicle("warg-2006-seed-inertia"), "rigid6")


def _logistic() -> tuple[ca.Function, float]:
    """``x' = u x (1 - x)``, ``y' = x``: smooth, nonlinear, with the closed form of
    :func:`_logistic_exact`."""
    z, u, w = ca.SX.sym("z", 2), ca.SX.sym("u", 1), ca.SX.sym("w", 1)
    f = ca.Function("logistic", [z, u, w], [ca.vertcat(u * z[0] * (1 - z[0]), z[0])])
    return f, 0.2


def _logistic_exact(x0: float, t: float) -> np.ndarray:
    e = np.exp(t)
    return np.array([x0 * e / (1 - x0 + x0 * e), np.log(1 - x0 + x0 * e)])


@pytest.mark.parametrize(("scheme", "stages"), [("radau", 1), ("radau", 2), ("radau", 3),
                                                ("gauss", 2)],
                         ids=["radau1", "radau2", "radau3", "gauss2"])
def test_convergence_order(scheme: str, stages: int) -> None:
    """Global error at t = 2 s against the closed form, steps halved 4 -> 32: the log2 slope is
    the classical order (Radau IIA 2 s - 1, Gauss 2 s) within 0.25."""
    f, x0 = _logistic()
    T = 2.0
    exact = _logistic_exact(x0, T)
    steps = [4, 8, 16, 32]
    errs = []
    for n in steps:
        st = CollocationSettings(scheme, stages, n, 8)  # type: ignore[arg-type]
        xf = np.asarray(collocation_interval(f, T, st).cold([x0, 0.0], 1.0, 0.0)).ravel()
        errs.append(float(np.max(np.abs(xf - exact))))
    slopes = -np.diff(np.log2(errs))
    order = st.order
    assert order == (2 * stages - 1 if scheme == "radau" else 2 * stages)
    assert np.all(np.abs(slopes - order) < 0.25), f"errors {errs}, slopes {slopes}"


def test_tableau_radau2_is_hairer_wanner() -> None:
    """Radau IIA, 2 stages (Hairer and Wanner, table IV.5.5): c = (1/3, 1),
    A = [[5/12, -1/12], [3/4, 1/4]], b = (3/4, 1/4)."""
    tb = tableau("radau", 2)
    np.testing.assert_allclose(tb.c, [1 / 3, 1], atol=1e-14)
    np.testing.assert_allclose(tb.A, [[5 / 12, -1 / 12], [3 / 4, 1 / 4]], atol=1e-14)
    np.testing.assert_allclose(tb.b, [3 / 4, 1 / 4], atol=1e-14)


def _scalar(lam: float) -> ca.Function:
    x, u, w = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("w")
    return ca.Function("lin", [x, u, w], [lam * x])


@pytest.mark.parametrize(("scheme", "stages", "bound"), [("radau", 2, 0.06), ("radau", 3, 0.06),
                                                         ("gauss", 2, 1.0)],
                         ids=["radau2", "radau3", "gauss2"])
def test_yaw_mode_amplification(scheme: str, stages: int, bound: float) -> None:
    """One 0.25 s step on x' = -115 x: Radau IIA damps it (|R| -> 0 as z -> -inf; closed forms
    R2 = (1 + z/3) / (1 - 2z/3 + z^2/6), R3 = (1 + 2z/5 + z^2/20) / (1 - 3z/5 + 3z^2/20 -
    z^3/60)), Gauss keeps |R| -> 1 (R = (1 + z/2 + z^2/12) / (1 - z/2 + z^2/12))."""
    z = -YAW_RATE * 0.25
    closed = {("radau", 2): (1 + z / 3) / (1 - 2 * z / 3 + z**2 / 6),
              ("radau", 3): (1 + 2 * z / 5 + z**2 / 20) / (1 - 3 * z / 5 + 3 * z**2 / 20
                                                            - z**3 / 60),
              ("gauss", 2): (1 + z / 2 + z**2 / 12) / (1 - z / 2 + z**2 / 12)}[(scheme, stages)]
    st = CollocationSettings(scheme, stages, 1, 1)  # type: ignore[arg-type]
    # a linear problem: one Newton iteration solves the stage equations exactly
    R = float(collocation_interval(_scalar(-YAW_RATE), 0.25, st).cold(1.0, 0.0, 0.0))
    assert R == pytest.approx(closed, abs=1e-12)
    assert float(amplification(st, z)) == pytest.approx(abs(closed), abs=1e-12)
    assert abs(R) < bound
    if scheme == "gauss":
        assert abs(R) > 0.6  # barely damped: not L-stable
    # further out on the negative axis Radau keeps falling, Gauss tends to 1
    far = float(amplification(st, -1e4))
    assert far < 1e-3 if scheme == "radau" else far > 0.99


@pytest.mark.parametrize("stages", [2, 3])
def test_interval_of_the_stiff_model_is_its_linearization_mapped_by_R(
        stiff: ParafoilModel, stages: int) -> None:
    """In a straight glide without wind the stages are exact (f is constant along the glide),
    so the interval's sensitivity ``A`` is ``R(dt J)``: its eigenvalues are ``R(dt lambda)``
    of the model's modes, and the yaw mode (about -115 1/s) is damped below 0.06 per 0.25 s."""
    tp = trim(stiff, 0.0, 0.0)
    st = CollocationSettings("radau", stages, 1, 2)
    I = collocation_interval(stiff.dynamics, 0.25, st)
    _, A, _ = I.cold_jacobian(tp.x, tp.u, np.zeros(3))
    mu = np.linalg.eigvals(np.asarray(A))
    lam = np.linalg.eigvals(np.asarray(linearize(stiff, tp).A, dtype=float))
    yaw = lam[np.argmin(lam.real)]
    assert yaw.real < -100.0 and abs(yaw.imag) < 1e-6
    # every decaying mode maps onto R(dt lambda), and nothing grows
    for li in lam[lam.real < -1e-6]:
        Rl = 1 + 0.25 * li * (tableau("radau", stages).b
                              @ np.linalg.solve(np.eye(stages) - 0.25 * li
                                                * tableau("radau", stages).A, np.ones(stages)))
        assert np.min(np.abs(mu - Rl)) < 1e-8, f"mode {li}: R = {Rl}, eigenvalues {mu}"
    assert np.max(np.abs(mu)) < 1.0 + 1e-9
    assert float(amplification(st, 0.25 * yaw)) < 0.06


def _perturbed_state(model: ParafoilModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(SEED)
    tp = trim(model, 0.5, 0.3)
    x = np.asarray(tp.x, dtype=float) + 1e-2 * rng.standard_normal(12)
    return x, np.asarray(tp.u, dtype=float) + np.array([0.05, -0.1]), np.array([2.0, -1.0, 0.0])


@pytest.mark.parametrize(("stages", "steps"), [(2, 1), (2, 2), (3, 1)],
                         ids=["radau2x1", "radau2x2", "radau3x1"])
def test_matches_casadi_collocation_integrator(stiff: ParafoilModel, stages: int,
                                               steps: int) -> None:
    """Converged (6 Newton iterations), the end state and both sensitivities equal CasADi's
    ``integrator("collocation")`` with the same scheme (radau, degree s, s finite elements)."""
    x, u, w = _perturbed_state(stiff)
    I = collocation_interval(stiff.dynamics, 0.25, CollocationSettings("radau", stages, steps, 6))
    xf, A, B = (np.asarray(v) for v in I.cold_jacobian(x, u, w))
    xs, ps = ca.SX.sym("x", 12), ca.SX.sym("p", 5)
    ref = ca.integrator("ref", "collocation",
                        {"x": xs, "p": ps, "ode": stiff.dynamics(xs, ps[:2], ps[2:])}, 0.0, 0.25,
                        {"collocation_scheme": "radau", "interpolation_order": stages,
                         "number_of_finite_elements": steps})
    J = ref.factory("J", ["x0", "p"], ["xf", "jac:xf:x0", "jac:xf:p"])(x, np.r_[u, w])
    np.testing.assert_allclose(xf.ravel(), np.asarray(J[0]).ravel(), rtol=0, atol=1e-11)
    np.testing.assert_allclose(A, np.asarray(J[1]), rtol=0, atol=1e-10)
    np.testing.assert_allclose(B, np.asarray(J[2])[:, :2], rtol=0, atol=1e-10)


def test_sensitivities_against_finite_differences(stiff: ParafoilModel) -> None:
    """``A``, ``B`` from two Newton iterations warm-started near the solution (the RTI case)
    equal central differences of the converged map (step 1e-6, error O(h^2) ~ 1e-9)."""
    x, u, w = _perturbed_state(stiff)
    I = collocation_interval(stiff.dynamics, 0.25, CollocationSettings("radau", 2, 1, 2))
    conv = collocation_interval(stiff.dynamics, 0.25, CollocationSettings("radau", 2, 1, 8))
    K = np.asarray(conv.value(x, u, w, conv.initial_stages(x, u, w))[1])
    _, A, B, _ = (np.asarray(v) for v in I.jacobian(x, u, w, K * 1.001))

    def F(xx: np.ndarray, uu: np.ndarray) -> np.ndarray:
        return np.asarray(conv.cold(xx, uu, w), dtype=float).ravel()

    eps = 1e-6
    Afd = np.column_stack([(F(x + eps * e, u) - F(x - eps * e, u)) / (2 * eps)
                           for e in np.eye(12)])
    Bfd = np.column_stack([(F(x, u + eps * e) - F(x, u - eps * e)) / (2 * eps)
                           for e in np.eye(2)])
    np.testing.assert_allclose(A, Afd, rtol=0, atol=2e-6 * max(1.0, np.abs(Afd).max()))
    np.testing.assert_allclose(B, Bfd, rtol=0, atol=2e-6 * max(1.0, np.abs(Bfd).max()))


def test_newton_converges_quadratically_from_a_warm_start(stiff: ParafoilModel) -> None:
    """From the converged stages scaled by 1.01, each fixed Newton iteration squares the
    relative stage error (up to a constant): 1e-2 -> < 1e-4 -> < 1e-9, and the stages output
    after k iterations are those the next call would start from."""
    x, u, w = _perturbed_state(stiff)
    conv = collocation_interval(stiff.dynamics, 0.25, CollocationSettings("radau", 2, 1, 10))
    Kc = np.asarray(conv.value(x, u, w, conv.initial_stages(x, u, w))[1])
    scale = np.abs(Kc).max()
    K0 = Kc * 1.01
    errs = [np.abs(K0 - Kc).max() / scale]
    K = K0
    one = collocation_interval(stiff.dynamics, 0.25, CollocationSettings("radau", 2, 1, 1))
    for _ in range(3):
        K = np.asarray(one.value(x, u, w, K)[1])
        errs.append(np.abs(K - Kc).max() / scale)
    assert errs[1] < 1e-4 and errs[2] < 1e-9 and errs[3] < 1e-13, errs
    assert errs[2] < 10.0 * errs[1] ** 2 + 1e-15
    # two iterations in one call are two calls of one
    two = collocation_interval(stiff.dynamics, 0.25, CollocationSettings("radau", 2, 1, 2))
    K2 = np.asarray(two.value(x, u, w, K0)[1])
    K11 = np.asarray(one.value(x, u, w, one.value(x, u, w, K0)[1])[1])
    np.testing.assert_allclose(K2, K11, rtol=0, atol=1e-12)


def test_lu_without_pivoting_solves_and_skips_structural_zeros() -> None:
    """The SX LU solves a random diagonally dominant system like numpy, and on a block
    diagonal matrix builds no operation coupling the blocks."""
    rng = np.random.default_rng(SEED)
    n = 9
    M = rng.standard_normal((n, n)) + n * np.eye(n)
    b = rng.standard_normal((n, 2))
    Ms, bs = ca.SX.sym("M", n, n), ca.SX.sym("b", n, 2)
    sol = ca.Function("s", [Ms, bs], [lu_solve(lu_factor(Ms), bs)])
    np.testing.assert_allclose(np.asarray(sol(M, b)), np.linalg.solve(M, b), atol=1e-12)
    blk = ca.diagcat(ca.SX.sym("a", 3, 3), ca.SX.sym("c", 3, 3))
    rhs = ca.SX.sym("r", 6)
    x = lu_solve(lu_factor(blk), rhs)
    assert not ca.depends_on(x[:3], blk[3:, 3:]) and not ca.depends_on(x[3:], rhs[:3])


@pytest.mark.parametrize(("field", "kwargs", "match"), [
    ("scheme", {"scheme": "lobatto"}, r"scheme: expected one of \['radau', 'gauss'\], "
                                      r"got 'lobatto'"),
    ("stages", {"stages": 0}, r"stages: expected an integer in \[1, 5\], got 0"),
    ("stages", {"stages": 2.0}, r"stages: expected an integer"),
    ("steps", {"steps": 0}, r"steps: expected an integer >= 1, got 0"),
    ("newton_iterations", {"newton_iterations": 0}, r"newton_iterations: expected an integer "
                                                    r">= 1, got 0"),
], ids=["scheme", "stages0", "stages-float", "steps0", "newton0"])
def test_bad_settings_name_the_field(field: str, kwargs: dict, match: str) -> None:
    with pytest.raises(ModelError, match=rf"CollocationSettings\.{match}"):
        CollocationSettings(**kwargs)


def test_bad_interval_arguments() -> None:
    with pytest.raises(ModelError, match=r"dt: expected a finite number > 0 s, got 0"):
        collocation_interval(_scalar(-1.0), 0.0)
    x = ca.SX.sym("x", 2)
    with pytest.raises(ModelError, match=r"dynamics: expected \(x, u, wind\) -> xdot"):
        collocation_interval(ca.Function("g", [x], [x]), 0.25)


@pytest.mark.cc
def test_generated_c_equals_the_sx_function(stiff: ParafoilModel) -> None:
    """The sensitivity Function compiles through ``Function.generate`` (no linear-solver
    plugin) and the C gives the same numbers to rounding."""
    from mpc_parafoil.jit import CompileError, compiled

    I = collocation_interval(stiff.dynamics, 0.25, CollocationSettings("radau", 2, 1, 2),
                             name="test_irk")
    x, u, w = _perturbed_state(stiff)
    K0 = np.asarray(I.initial_stages(x, u, w))
    try:
        C = compiled(I.jacobian)
    except CompileError as exc:
        pytest.skip(f"no C compiler: {exc}")
    for a, b in zip(I.jacobian(x, u, w, K0), C(x, u, w, K0), strict=True):
        np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-13, atol=1e-12)
