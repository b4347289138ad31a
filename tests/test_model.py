"""Model construction, ports, input checks and exact derivatives."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from mpc_parafoil import ModelError, build_model
from mpc_parafoil.model import FORMULATIONS, INPUT_NAMES, STATE_NAMES, ParafoilModel


def test_functions_have_named_ports(rigid6: ParafoilModel, seed6: ParafoilModel) -> None:
    for model in (rigid6, seed6):
        assert model.dynamics.name_in() == ["x", "u", "wind"]
        assert model.dynamics.name_out() == ["xdot"]
        assert model.air_data.name_in() == ["x", "wind"]
        assert model.air_data.name_out() == ["airspeed", "alpha", "beta"]
        assert model.state_names == STATE_NAMES and model.input_names == INPUT_NAMES
        assert len(model.state_units) == 12 and model.nx == 12 and model.nu == 2
        assert model.state_index("psi") == 5 and model.input_index("delta_a") == 1


def test_unknown_formulation_is_a_model_error(warg) -> None:
    assert FORMULATIONS == ("rigid6", "seed6", "ninedof")
    with pytest.raises(ModelError, match=r"formulation: expected one of \['rigid6', 'seed6'\] "
                                         r"or the two-body 'ninedof', got 'ninedof-typo'"):
        build_model(warg, "ninedof-typo")


@pytest.mark.parametrize(("x", "u", "wind", "match"), [
    (np.zeros(11), (0, 0), (0, 0, 0), r"x: expected 12 elements, got 11"),
    (np.full(12, np.nan), (0, 0), (0, 0, 0), r"x: expected finite values"),
    (np.ones(12), (0,), (0, 0, 0), r"u: expected 2 elements, got 1"),
    (np.ones(12), (0, 0), (0, np.inf, 0), r"wind: expected finite values"),
], ids=["short-x", "nan-x", "short-u", "inf-wind"])
def test_numeric_evaluation_checks_vectors(rigid6: ParafoilModel, x, u, wind, match) -> None:
    with pytest.raises(ModelError, match=match):
        rigid6.xdot(x, u, wind)


def test_unknown_state_name(rigid6: ParafoilModel) -> None:
    with pytest.raises(ModelError, match=r"state name: expected one of"):
        rigid6.state_index("altitude")


@pytest.mark.parametrize("formulation", ["rigid6", "seed6"])
def test_jacobians_match_central_differences(warg, formulation: str) -> None:
    model = build_model(warg, formulation)
    x = ca.SX.sym("x", 12)
    u = ca.SX.sym("u", 2)
    w = ca.SX.sym("w", 3)
    f = model.dynamics(x, u, w)
    jac = ca.Function("exact_jacobian", [x, u, w], [ca.jacobian(f, ca.vertcat(x, u, w))])
    x0 = np.array([1.0, 2.0, 100.0, 0.1, -0.05, 0.4, 9.0, 0.4, 3.0, 0.05, -0.02, 0.15])
    u0 = np.array([0.3, 0.2])
    w0 = np.array([1.0, -2.0, 0.1])
    exact = np.asarray(jac(x0, u0, w0))
    z0 = np.concatenate([x0, u0, w0])
    fd = np.zeros_like(exact)
    for j in range(z0.size):
        h = 1e-6 * max(1.0, abs(z0[j]))
        zp, zm = z0.copy(), z0.copy()
        zp[j] += h
        zm[j] -= h
        fd[:, j] = (model.xdot(zp[:12], zp[12:14], zp[14:]) -
                    model.xdot(zm[:12], zm[12:14], zm[14:])) / (2 * h)
    np.testing.assert_allclose(exact, fd, rtol=1e-6, atol=1e-6,
                               err_msg="CasADi Jacobian differs from central differences")


def test_rigid6_air_data_at_the_canopy(rigid6: ParafoilModel) -> None:
    """A pitch rate adds omega x r_c to the canopy velocity: nose-up q moves the canopy aft."""
    x = np.array([0, 0, 100, 0, 0, 0, 10.0, 0, 0, 0, 0.5, 0])
    V, alpha, beta = rigid6.air(x)
    zc = -rigid6.vehicle.canopy.position[2]
    # omega x r_c with omega = (0, q, 0), r_c = (0, 0, -zc): x component -q zc
    u_c = 10.0 - 0.5 * zc
    assert V == pytest.approx(u_c)
    assert alpha == pytest.approx(-rigid6.vehicle.canopy.rigging)
    assert beta == 0.0


def test_munk_option_changes_only_the_moment(warg) -> None:
    plain = build_model(warg, "rigid6")
    munk = build_model(warg, "rigid6", options=type(plain.options)(munk_moment=True))
    x = np.array([0, 0, 100, 0, 0, 0, 9.4, 0.3, 3.0, 0, 0, 0])
    a, b = plain.xdot(x), munk.xdot(x)
    np.testing.assert_allclose(a[:6], b[:6], atol=0)
    assert np.max(np.abs(a[9:] - b[9:])) > 1e-3
