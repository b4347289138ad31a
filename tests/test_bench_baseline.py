"""The benchmark's numpy baseline is the seed6 model, and the compiled fast paths change no numbers.

* ``bench/numpy_seed6.py`` (hand-written numpy right-hand side and RK4) equals
  ``build_model(..., "seed6").dynamics`` to 1e-10 relative, so ``bench/sim.py`` compares equal work;
* (the compiled fast paths are tested in ``tests/test_jit.py``).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mpc_parafoil import ModelOptions, build_model, load_vehicle
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.vehicle import Vehicle
from mpc_parafoil.simulation.simulate import Simulator, release_state

BENCH = Path(__file__).resolve().parent.parent / "bench"
RHS_RTOL = 1e-10  # numpy vs CasADi right-hand side, relative to the largest derivative
RK4_RTOL = 1e-9  # numpy vs CasADi RK4 trajectory over 2 s


def _baseline() -> ModuleType:
    spec = importlib.util.spec_from_file_location("numpy_seed6", BENCH / "numpy_seed6.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _random_points(rng: np.random.Generator, n: int) -> list[tuple[np.ndarray, ...]]:
    pts: list[tuple[np.ndarray, ...]] = []
    for _ in range(n):
        x = np.concatenate([
            rng.uniform(-500.0, 500.0, 2), rng.uniform(10.0, 2000.0, 1),  # m
            rng.uniform(-0.6, 0.6, 2), rng.uniform(-np.pi, np.pi, 1),  # rad
            rng.uniform(4.0, 12.0, 1), rng.uniform(-2.0, 2.0, 1), rng.uniform(0.0, 5.0, 1),  # m/s
            rng.uniform(-0.5, 0.5, 3),  # rad/s
        ])
        u = np.array([rng.uniform(0.0, 1.0), rng.uniform(-1.0, 1.0)])
        w = rng.uniform(-4.0, 4.0, 3)
        pts.append((x, u, w))
    return pts


@pytest.mark.parametrize(
    ("vehicle", "munk"),
    [("seed-2006-verbatim", False), ("seed-2006-verbatim", True), ("warg-2006", False)],
    ids=["seed-verbatim", "seed-verbatim-munk", "warg-per-radian"],
)
def test_numpy_rhs_equals_casadi_seed6(vehicle: str, munk: bool) -> None:
    veh = load_vehicle(vehicle)
    model = build_model(veh, "seed6", ModelOptions(munk_moment=munk))
    rhs = _baseline().Seed6Numpy(veh, munk_moment=munk)
    for i, (x, u, w) in enumerate(_random_points(np.random.default_rng(20260514), 8)):
        ref = model.xdot(x, u, w)
        got = rhs(x, u, w)
        assert_allclose(got, ref, rtol=RHS_RTOL, atol=RHS_RTOL * np.abs(ref).max(),
                        err_msg=f"{vehicle} munk={munk} point {i}: x={x.tolist()}")


def test_numpy_rk4_follows_the_simulator(seed6: ParafoilModel, seed_vehicle: Vehicle) -> None:
    mod = _baseline()
    x0 = release_state(300.0)
    xs = mod.rk4(mod.Seed6Numpy(seed_vehicle), x0, (0.2, 0.0), (1.0, -0.5, 0.0), 0.01, 200)
    traj = Simulator(seed6, 0.01).run(x0, (0.2, 0.0), (1.0, -0.5, 0.0), 2.0, stop_altitude=None)
    assert_allclose(xs, traj.x, rtol=RK4_RTOL, atol=RK4_RTOL * np.abs(traj.x).max(),
                    err_msg="numpy RK4 vs Simulator (seed6, 2 s)")
