"""RK4 stability limits from the modes of a model's trims (mpc_parafoil.analysis.stiffness)."""

from __future__ import annotations

import numpy as np
import pytest

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.analysis.stiffness import (
    FAST_MODE_LIMIT,
    RK4_REAL_LIMIT,
    fast_mode_warnings,
    rk4_growth,
    rk4_step_limit,
)
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.errors import TrimError
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.integrators import rk4_step


@pytest.fixture(scope="module")
def stiff() -> ParafoilModel:
    """warg-2006 with the seed's own inertia J_1: the 8.7 ms yaw mode."""
    return build_model(load_vehicle("warg-2006-seed-inertia"), "rigid6")


def test_rk4_growth_is_the_stability_polynomial() -> None:
    assert rk4_growth(0.0) == 1.0
    assert rk4_growth(-1.0) == pytest.approx(1 - 1 + 1 / 2 - 1 / 6 + 1 / 24, abs=1e-15)
    assert rk4_growth(-RK4_REAL_LIMIT) == pytest.approx(1.0, abs=1e-12)
    assert rk4_growth(-0.999 * RK4_REAL_LIMIT) < 1.0 < rk4_growth(-1.001 * RK4_REAL_LIMIT)
    # the imaginary axis: inside up to 2 sqrt(2)
    assert rk4_growth(2.8j) < 1.0 < rk4_growth(2.9j)


def test_seed_inertia_limit_is_the_yaw_damping_of_the_fastest_turn(stiff: ParafoilModel) -> None:
    lim = rk4_step_limit(stiff)
    assert lim.trims == 5
    assert (lim.delta_s, lim.delta_a) == (0.0, 1.0)  # highest airspeed, tightest turn
    assert abs(lim.eigenvalue.imag) < 1e-9 and lim.eigenvalue.real == pytest.approx(-119.36,
                                                                                    abs=0.05)
    assert lim.step == pytest.approx(RK4_REAL_LIMIT / lim.rate, rel=2e-4)
    assert lim.step == pytest.approx(0.02333, rel=1e-3)
    # a straight glide alone gives the looser limit of its own yaw mode (114.8 1/s)
    glide = rk4_step_limit(stiff, [(0.0, 0.0)])
    assert glide.step == pytest.approx(RK4_REAL_LIMIT / 114.76, rel=1e-3) and glide.trims == 1


@pytest.mark.parametrize(("factor", "grows"), [(0.95, False), (1.1, True)])
@pytest.mark.parametrize("vehicle", ["warg-2006-seed-inertia", "warg-2006"])
def test_rk4_on_the_nonlinear_model_obeys_the_limit(vehicle: str, factor: float,
                                                    grows: bool) -> None:
    """RK4 on the full model from the limiting trim with a 1e-6 rad/s yaw-rate perturbation: a
    step 5 % inside the limit damps it, 10 % beyond amplifies it."""
    model = build_model(load_vehicle(vehicle), "rigid6")
    lim = rk4_step_limit(model)
    tp = trim(model, lim.delta_s, lim.delta_a)
    step = rk4_step(model)
    h = factor * lim.step
    x, xp = tp.x.copy(), tp.x.copy()
    xp[11] += 1e-6
    for _ in range(40 if lim.step < 0.05 else 200):
        x = np.asarray(step(x, tp.u, np.zeros(3), h), dtype=float).ravel()
        xp = np.asarray(step(xp, tp.u, np.zeros(3), h), dtype=float).ravel()
    dev = float(np.max(np.abs((xp - x)[6:])))
    assert (not np.isfinite(dev) or dev > 1e-3) if grows else (dev < 1e-6), dev


def test_default_vehicle_is_not_stiff(rigid6: ParafoilModel, stiff: ParafoilModel) -> None:
    """The inertia from components slows the fastest mode about sevenfold (docs/model.md)."""
    lim, old = rk4_step_limit(rigid6), rk4_step_limit(stiff)
    assert lim.rate < FAST_MODE_LIMIT < old.rate
    assert lim.step > 5.0 * old.step


def test_fast_mode_warning_names_vehicle_and_mode(rigid6: ParafoilModel,
                                                  stiff: ParafoilModel) -> None:
    (message,) = fast_mode_warnings(stiff)
    assert message.startswith("vehicle warg-2006-seed-inertia: a mode at -114.8")
    assert "faster than 50 1/s" in message and "8.71 ms" in message
    assert fast_mode_warnings(rigid6) == []
    assert fast_mode_warnings(build_model(load_vehicle("snowflake"), "rigid6")) == []
    # the limit is a parameter: the default vehicle's roll-yaw mode (about 16 1/s) trips 10 1/s
    assert len(fast_mode_warnings(rigid6, limit=10.0)) == 1


def test_other_vehicles() -> None:
    seed = rk4_step_limit(build_model(load_vehicle("seed-2006-verbatim"), "seed6"),
                          [(0.0, 0.0), (0.5, 0.0), (1.0, 0.0)])
    assert seed.step < 1.1e-3 and seed.rate > 2500.0  # seed defect 4: stiff yaw
    snow = rk4_step_limit(build_model(load_vehicle("snowflake"), "rigid6"))
    assert snow.step > 0.2


def test_no_trim_converges(seed6: ParafoilModel) -> None:
    with pytest.raises(TrimError, match=r"rk4_step_limit: expected at least one trim of "
                       r".* to converge at brakes \(\(0\.0, 0\.5\),\), got none"):
        rk4_step_limit(seed6, [(0.0, 0.5)])
