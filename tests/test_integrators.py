"""Integrator order and agreement with the adaptive reference."""

from __future__ import annotations

import numpy as np
import pytest

from mpc_parafoil import simulate
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.integrators import reference_integrator, rk4_step, rk4_steps

X0 = np.array([0.0, 0.0, 300.0, 0.05, -0.02, 0.3, 7.0, 0.3, 2.0, 0.05, -0.1, 0.2])
U = np.array([0.3, 0.6])
T = 2.0


def _rk4_final(model: ParafoilModel, dt: float) -> np.ndarray:
    n = round(T / dt)
    xs = rk4_steps(rk4_step(model), n)(X0, U, [0.0, 0.0, 0.0], dt)
    return np.asarray(xs)[:, -1]


def test_rk4_is_fourth_order(rigid6: ParafoilModel) -> None:
    """Error ratio near 2^4 = 16 when dt halves (the fastest mode, 63 ms, needs dt <= 20 ms to
    be in the asymptotic range; 10 ms and below, with CVODES at 1e-13, before round-off)."""
    ref = np.asarray(reference_integrator(rigid6, T, rtol=1e-13, atol=1e-13)(
        x0=X0, p=np.concatenate([U, [0, 0, 0]]))["xf"]).ravel()
    errors = [np.max(np.abs(_rk4_final(rigid6, dt) - ref)) for dt in (0.02, 0.01, 0.005)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    for r in ratios:
        assert 14.0 < r < 19.0, f"error ratios {ratios} for dt halving, errors {errors}"


def test_rk4_substeps_equal_smaller_steps(rigid6: ParafoilModel) -> None:
    one = np.asarray(rk4_step(rigid6, substeps=4)(X0, U, [0, 0, 0], 0.04)).ravel()
    four = np.asarray(rk4_steps(rk4_step(rigid6), 4)(X0, U, [0, 0, 0], 0.01))[:, -1]
    np.testing.assert_allclose(one, four, rtol=1e-13, atol=1e-13)


def test_simulator_rk4_matches_cvodes_reference(rigid6: ParafoilModel) -> None:
    fixed = simulate(rigid6, X0, tuple(U), t_final=20.0, dt=0.01)
    ref = simulate(rigid6, X0, tuple(U), t_final=20.0, dt=0.01, method="cvodes")
    # the input step excites the 63 ms roll-yaw mode; its transient dominates the difference
    np.testing.assert_allclose(fixed.x, ref.x, atol=5e-4, err_msg="RK4 at 10 ms vs CVODES")


@pytest.mark.parametrize("bad", [0, -1], ids=["zero", "negative"])
def test_bad_step_counts_are_rejected(rigid6: ParafoilModel, bad: int) -> None:
    with pytest.raises(ValueError, match="expected an integer >= 1"):
        rk4_step(rigid6, substeps=bad)
    with pytest.raises(ValueError, match="expected an integer >= 1"):
        rk4_steps(rk4_step(rigid6), bad)
