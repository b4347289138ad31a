"""Trim points: residuals, agreement with long simulations, error branches."""

from __future__ import annotations

import numpy as np
import pytest

from mpc_parafoil import TrimError, build_model, simulate, trim
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.vehicle import load_vehicle

CASES = [
    ("warg-2006", "rigid6", 0.0, 0.0),
    ("warg-2006", "rigid6", 1.0, 0.0),
    ("warg-2006", "rigid6", 0.0, 1.0),
    ("warg-2006", "rigid6", 0.5, -0.4),
    ("snowflake", "rigid6", 0.0, 0.0),
    ("snowflake", "rigid6", 1.0, 1.0),
    ("seed-2006-verbatim", "seed6", 0.0, 0.0),
    ("seed-2006-verbatim", "seed6", 1.0, 0.0),
    ("seed-2006-verbatim", "rigid6", 0.0, 0.3),
]


@pytest.mark.parametrize(("vehicle", "formulation", "ds", "da"), CASES,
                         ids=[f"{v}-{f}-ds{s}-da{a}" for v, f, s, a in CASES])
def test_trim_residual_is_below_1e_9(vehicle: str, formulation: str, ds: float, da: float) -> None:
    model = build_model(load_vehicle(vehicle), formulation)
    tp = trim(model, ds, da)
    assert tp.residual < 1e-9
    xd = model.xdot(tp.x, tp.u)
    np.testing.assert_allclose(xd[[3, 4, 6, 7, 8, 9, 10, 11]], 0.0, atol=1e-9)
    assert tp.sink_rate > 0.0
    assert tp.glide_ratio == pytest.approx(np.hypot(xd[0], xd[1]) / -xd[2])
    if da == 0.0:
        assert tp.turn_rate == pytest.approx(0.0, abs=1e-12)
        assert np.isinf(tp.turn_radius)
    else:
        assert np.sign(tp.turn_rate) == np.sign(da), "positive delta_a must turn right"


@pytest.mark.parametrize(("ds", "da"), [(0.0, 0.0), (0.7, 0.0), (0.2, 0.6), (1.0, -1.0)],
                         ids=["glide", "braked", "right-turn", "braked-left-turn"])
def test_trim_agrees_with_a_long_simulation(rigid6: ParafoilModel, ds: float, da: float,
                                            x_release: np.ndarray) -> None:
    tp = trim(rigid6, ds, da)
    traj = simulate(rigid6, x_release, (ds, da), t_final=120.0, stop_altitude=None)
    x_end = traj.x[-1]
    idx = [3, 4, 6, 7, 8, 9, 10, 11]
    np.testing.assert_allclose(x_end[idx], tp.x[idx], atol=1e-6,
                               err_msg="simulation did not settle onto the trim point")
    xd = rigid6.xdot(x_end, tp.u)
    assert xd[5] == pytest.approx(tp.turn_rate, abs=1e-6)


def test_seed6_has_no_steady_turn(seed6: ParafoilModel) -> None:
    with pytest.raises(TrimError, match="no side force"):
        trim(seed6, 0.0, 0.3)


@pytest.mark.parametrize(("ds", "da", "field"), [
    (-0.1, 0.0, "delta_s"), (1.5, 0.0, "delta_s"), (0.0, 1.01, "delta_a"),
    (0.0, -2.0, "delta_a"), (float("nan"), 0.0, "delta_s"), (0.0, float("inf"), "delta_a"),
], ids=["ds-negative", "ds-above-1", "da-above-1", "da-below-1", "ds-nan", "da-inf"])
def test_trim_rejects_inputs_out_of_range(rigid6: ParafoilModel, ds: float, da: float,
                                          field: str) -> None:
    with pytest.raises(TrimError, match=rf"{field}: expected a value in"):
        trim(rigid6, ds, da)


def test_trim_from_a_neighbouring_guess(rigid6: ParafoilModel) -> None:
    first = trim(rigid6, 0.2, 0.3)
    second = trim(rigid6, 0.25, 0.35, guess=first)
    direct = trim(rigid6, 0.25, 0.35)
    np.testing.assert_allclose(second.x, direct.x, atol=1e-9)
    assert second.iterations < direct.iterations


def test_braking_slows_and_steepens_the_glide(rigid6: ParafoilModel) -> None:
    """Seed section 4.7, full brake: lower glide ratio, higher pitch."""
    free, braked = trim(rigid6, 0.0), trim(rigid6, 1.0)
    assert braked.glide_ratio < free.glide_ratio
    assert braked.x[4] > free.x[4]
    assert braked.airspeed < free.airspeed
