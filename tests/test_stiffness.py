"""RK4 stability limits from the modes of a model's trims (mpc_parafoil.stiffness)."""

from __future__ import annotations

import numpy as np
import pytest

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.errors import TrimError
from mpc_parafoil.integrators import rk4_step
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.stiffness import RK4_REAL_LIMIT, rk4_growth, rk4_step_limit
from mpc_parafoil.trim import trim


def test_rk4_growth_is_the_stability_polynomial() -> None:
    assert rk4_growth(0.0) == 1.0
    assert rk4_growth(-1.0) == pytest.approx(1 - 1 + 1 / 2 - 1 / 6 + 1 / 24, abs=1e-15)
    assert rk4_growth(-RK4_REAL_LIMIT) == pytest.approx(1.0, abs=1e-12)
    assert rk4_growth(-0.999 * RK4_REAL_LIMIT) < 1.0 < rk4_growth(-1.001 * RK4_REAL_LIMIT)
    # the imaginary axis: inside up to 2 sqrt(2)
    assert rk4_growth(2.8j) < 1.0 < rk4_growth(2.9j)


def test_warg_limit_is_the_yaw_damping_of_the_fastest_turn(rigid6: ParafoilModel) -> None:
    lim = rk4_step_limit(rigid6)
    assert lim.trims == 5
    assert (lim.delta_s, lim.delta_a) == (0.0, 1.0)  # highest airspeed, tightest turn
    assert abs(lim.eigenvalue.imag) < 1e-9 and lim.eigenvalue.real == pytest.approx(-119.36,
                                                                                    abs=0.05)
    assert lim.step == pytest.approx(RK4_REAL_LIMIT / lim.rate, rel=2e-4)
    assert lim.step == pytest.approx(0.02333, rel=1e-3)
    # a straight glide alone gives the looser limit of its own yaw mode (114.8 1/s)
    glide = rk4_step_limit(rigid6, [(0.0, 0.0)])
    assert glide.step == pytest.approx(RK4_REAL_LIMIT / 114.76, rel=1e-3) and glide.trims == 1


@pytest.mark.parametrize(("factor", "grows"), [(0.95, False), (1.1, True)])
def test_rk4_on_the_nonlinear_model_obeys_the_limit(rigid6: ParafoilModel, factor: float,
                                                    grows: bool) -> None:
    """RK4 on the full model from the limiting trim with a 1e-6 rad/s yaw-rate perturbation: a
    step 5 % inside the limit damps it, 10 % beyond amplifies it about 1.5 times per step."""
    lim = rk4_step_limit(rigid6)
    tp = trim(rigid6, lim.delta_s, lim.delta_a)
    step = rk4_step(rigid6)
    h = factor * lim.step
    x, xp = tp.x.copy(), tp.x.copy()
    xp[11] += 1e-6
    for _ in range(40):
        x = np.asarray(step(x, tp.u, np.zeros(3), h), dtype=float).ravel()
        xp = np.asarray(step(xp, tp.u, np.zeros(3), h), dtype=float).ravel()
    dev = float(np.max(np.abs((xp - x)[6:])))
    assert (not np.isfinite(dev) or dev > 1e-3) if grows else (dev < 1e-6), dev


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
