"""Exact linearization: finite-difference checks, prediction of the nonlinear response, ZOH."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from mpc_parafoil import ModelError, build_model, simulate, trim
from mpc_parafoil.analysis.linearize import (
    _body_to_wind,
    _wind_to_body,
    discretize,
    lateral_model,
    linearize,
    longitudinal_model,
    reduce,
)
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.vehicle import load_vehicle

CASES = [
    ("warg-2006", "rigid6", 0.0, 0.0),
    ("warg-2006", "rigid6", 0.4, 0.6),
    ("snowflake", "rigid6", 0.0, 0.0),
    ("snowflake", "rigid6", 1.0, -0.5),
    ("seed-2006-verbatim", "rigid6", 0.0, 0.3),
    ("seed-2006-verbatim", "seed6", 0.0, 0.0),
    ("warg-2006", "seed6", 1.0, 0.0),
]
IDS = [f"{v}-{f}-ds{s}-da{a}" for v, f, s, a in CASES]


def _wind_rhs(model: ParafoilModel, z: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The transformed right-hand side evaluated numerically, independently of linearize()."""
    import casadi as ca

    xb = np.asarray(ca.DM(_wind_to_body(ca.DM(z)))).ravel()
    x = np.concatenate([[0.0, 0.0, 100.0], xb])
    xs = ca.SX.sym("xs", 9)
    T = np.asarray(ca.Function("tj", [xs], [ca.jacobian(_body_to_wind(xs), xs)])(xb))
    return T @ model.xdot(x, u)[3:]


def _central(fun, z0: np.ndarray) -> np.ndarray:
    cols = []
    for j in range(z0.size):
        h = 1e-6 * max(1.0, abs(z0[j]))
        zp, zm = z0.copy(), z0.copy()
        zp[j] += h
        zm[j] -= h
        cols.append((fun(zp) - fun(zm)) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize(("vehicle", "formulation", "ds", "da"), CASES, ids=IDS)
@pytest.mark.parametrize("axes", ["body", "wind"])
def test_jacobians_against_central_differences(vehicle, formulation, ds, da, axes) -> None:
    model = build_model(load_vehicle(vehicle), formulation)
    tp = trim(model, ds, da)
    lin = linearize(model, tp, axes)
    u0 = tp.u
    if axes == "body":
        def f_x(z):
            return model.xdot(np.concatenate([[0.0, 0.0, 100.0], z]), u0)[3:]

        def f_u(v):
            return model.xdot(tp.x, v)[3:]
    else:
        def f_x(z):
            return _wind_rhs(model, z, u0)

        def f_u(v):
            return _wind_rhs(model, lin.x0, v)
    A_fd = _central(f_x, lin.x0.copy())
    B_fd = _central(f_u, u0.copy())
    for name, exact, fd in (("A", lin.A, A_fd), ("B", lin.B, B_fd)):
        rel = np.linalg.norm(exact - fd) / np.linalg.norm(exact)
        assert rel < 1e-6, f"{name}: relative error {rel:.2e} against central differences"


@pytest.mark.parametrize(("ds", "da"), [(0.0, 0.0), (0.5, 0.4)], ids=["glide", "turn"])
def test_linear_model_predicts_the_nonlinear_response(rigid6: ParafoilModel, ds, da) -> None:
    tp = trim(rigid6, ds, da)
    lin = linearize(rigid6, tp, "body")
    dx0 = np.array([0.02, -0.01, 0.0, 0.2, -0.1, 0.05, 0.01, -0.01, 0.01])
    du = np.array([0.02, 0.03])
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    x_lin = lin.response(dx0, du, t)
    x0 = tp.x.copy()
    x0[2] = 1000.0
    x0[3:] += dx0
    nl = simulate(rigid6, x0, tuple(tp.u + du), t_final=10.0, dt=0.01, stop_altitude=None)
    x_nl = nl.x[:, 3:] - tp.x[3:]
    x_nl[:, 2] -= tp.turn_rate * nl.t  # heading deviation from the steady turn
    scale = np.max(np.abs(x_lin), axis=0) + 1e-3
    err = np.max(np.abs(x_nl - x_lin), axis=0) / scale
    # second-order terms of a 2 %-of-trim perturbation: a few percent of the response
    assert np.all(err < 0.05), dict(zip(lin.state_names, err.round(4), strict=True))


def test_one_zero_eigenvalue_from_heading(rigid6: ParafoilModel) -> None:
    for ds, da in [(0.0, 0.0), (0.3, 0.5)]:
        tp = trim(rigid6, ds, da)
        lin = linearize(rigid6, tp, "body")
        ev = lin.eigenvalues()
        zero = np.abs(ev) < 1e-9
        assert zero.sum() == 1
        assert np.all(ev[~zero].real < 0.0), "trim should be stable"
        np.testing.assert_allclose(lin.A[:, lin.index("psi")], 0.0, atol=0)
        nav = linearize(rigid6, tp, "body", keep_navigation=True)
        assert nav.state_names[:3] == ("pN", "pE", "pU")
        assert (np.abs(nav.eigenvalues()) < 1e-9).sum() == 4


@pytest.mark.parametrize("axes", ["body", "wind"])
def test_eigenvalues_do_not_depend_on_trim_heading(rigid6: ParafoilModel, axes: str) -> None:
    tp = trim(rigid6, 0.2, 0.7)
    ref = linearize(rigid6, tp, axes).eigenvalues()
    for psi in (0.5, -2.0, 3.0):
        ev = linearize(rigid6, tp, axes, heading=psi).eigenvalues()
        np.testing.assert_allclose(ev, ref, rtol=1e-10, atol=1e-12)


def test_body_and_wind_axes_are_similar(rigid6: ParafoilModel) -> None:
    tp = trim(rigid6, 0.3, 0.4)
    a = linearize(rigid6, tp, "body").eigenvalues()
    b = linearize(rigid6, tp, "wind").eigenvalues()
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-10)
    wind = linearize(rigid6, tp, "wind")
    V = np.linalg.norm(tp.x[6:9])
    assert wind.x0[wind.index("VT")] == pytest.approx(V)
    assert wind.x0[wind.index("alpha")] == pytest.approx(np.arctan2(tp.x[8], tp.x[6]))


def test_zoh_against_direct_matrix_exponential(rigid6: ParafoilModel) -> None:
    lin = linearize(rigid6, trim(rigid6, 0.0, 0.3), "body")
    dt = 0.1
    d = discretize(lin, dt)
    np.testing.assert_allclose(d.A, scipy.linalg.expm(lin.A * dt), rtol=1e-10, atol=1e-12)
    integral, _ = scipy.integrate.quad_vec(lambda s: scipy.linalg.expm(lin.A * s), 0.0, dt,
                                           epsabs=1e-13, epsrel=1e-12)
    np.testing.assert_allclose(d.B, integral @ lin.B, rtol=1e-8, atol=1e-11)
    np.testing.assert_allclose(d.E, integral @ lin.E, rtol=1e-8, atol=1e-11)
    assert d.dt == dt
    with pytest.raises(ModelError, match="expected a continuous-time model"):
        discretize(d, dt)


def test_reduced_lateral_model_step_response(rigid6: ParafoilModel) -> None:
    """Residualizing v keeps the heading response (1.3 %); truncation is 6.8 % off."""
    tp = trim(rigid6, 0.0, 0.0)
    lin = linearize(rigid6, tp, "body")
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    x0 = tp.x.copy()
    x0[2] = 1000.0
    nl = simulate(rigid6, x0, (0.0, 0.05), t_final=10.0, stop_altitude=None)
    psi_nl = nl.state("psi")
    res = lateral_model(lin, "residualize")
    trunc = lateral_model(lin, "truncate")
    assert res.state_names == ("phi", "psi", "p", "r") and res.input_names == ("delta_a",)
    y_res = res.response(np.zeros(4), [0.05], t)[:, 1]
    y_tr = trunc.response(np.zeros(4), [0.05], t)[:, 1]
    err_res = np.max(np.abs(y_res - psi_nl)) / np.max(np.abs(psi_nl))
    err_tr = np.max(np.abs(y_tr - psi_nl)) / np.max(np.abs(psi_nl))
    assert err_res < 0.02, f"residualized lateral model: heading error {err_res:.3%}"
    assert err_tr > 3 * err_res


def test_longitudinal_model_is_exact_at_a_straight_glide(rigid6: ParafoilModel) -> None:
    lin = linearize(rigid6, trim(rigid6, 0.5), "body")
    lon = longitudinal_model(lin)
    assert lon.state_names == ("u", "w", "theta", "q") and lon.input_names == ("delta_s",)
    res = longitudinal_model(lin, "residualize")
    np.testing.assert_allclose(lon.A, res.A, atol=1e-12)  # decoupled: nothing to residualize
    full = lin.eigenvalues()
    for ev in lon.eigenvalues():
        assert np.min(np.abs(full - ev)) < 1e-9


def test_validation_errors(rigid6: ParafoilModel, seed6: ParafoilModel) -> None:
    tp = trim(rigid6, 0.0)
    with pytest.raises(ModelError, match=r"trim: expected a trim of seed6"):
        linearize(seed6, tp)
    with pytest.raises(ModelError, match=r"axes: expected 'body' or 'wind'"):
        linearize(rigid6, tp, "stability")  # type: ignore[arg-type]
    lin = linearize(rigid6, tp)
    with pytest.raises(ModelError, match=r"state name: expected one of"):
        reduce(lin, ("phi", "VT"))
    with pytest.raises(ModelError, match=r"dt: expected a positive sample time"):
        discretize(lin, 0.0)
    with pytest.raises(ModelError, match=r"lateral_model: expected a body-axes model"):
        lateral_model(linearize(rigid6, tp, "wind"))
    with pytest.raises(ModelError, match=r"residualize: expected an invertible block"):
        reduce(linearize(seed6, trim(seed6, 0.0)), ("phi", "p", "r"), method="residualize")


def test_to_control_state_space(rigid6: ParafoilModel) -> None:
    control = pytest.importorskip("control")
    lin = linearize(rigid6, trim(rigid6, 0.0))
    sys = lin.to_control()
    assert isinstance(sys, control.StateSpace)
    np.testing.assert_allclose(sys.A, lin.A)
