"""Simulator behaviour: inputs, wind forms, ground stop, batches, persistence, errors."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from mpc_parafoil import (
    ControlSchedule,
    SimulationError,
    Trajectory,
    simulate,
    simulate_batch,
)
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.simulation.simulate import Simulator, release_state


def test_stops_at_the_ground_on_the_exact_altitude(rigid6: ParafoilModel) -> None:
    traj = simulate(rigid6, release_state(30.0), (0.0, 0.0), t_final=100.0)
    assert traj.status == "ground"
    assert traj.x[-1, 2] == pytest.approx(0.0, abs=1e-9)
    assert np.all(traj.x[:-1, 2] > 0.0)
    assert traj.t[-1] < 100.0 and np.all(np.diff(traj.t) > 0)


def test_stops_at_a_given_altitude(rigid6: ParafoilModel) -> None:
    traj = simulate(rigid6, release_state(100.0), (0.0, 0.0), t_final=100.0, stop_altitude=60.0)
    assert traj.status == "altitude"
    assert traj.x[-1, 2] == pytest.approx(60.0, abs=1e-9)


def test_constant_schedule_and_callback_controls_agree(rigid6: ParafoilModel) -> None:
    x0 = release_state(300.0)
    sched = ControlSchedule.steps((0.0, 0.2, 0.0), (5.0, 0.2, 0.5), (12.0, 1.0, -0.3))
    a = simulate(rigid6, x0, sched, t_final=20.0)
    b = simulate(rigid6, x0, lambda t, x: sched(t), t_final=20.0)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(a.u, b.u)
    assert tuple(a.u[round(5.0 / 0.01)]) == (0.2, 0.5)
    assert tuple(a.u[round(5.0 / 0.01) - 1]) == (0.2, 0.0)


@dataclass(frozen=True)
class _Breeze:
    north: float

    def at(self, t: float, position: np.ndarray) -> np.ndarray:
        return np.array([self.north, 0.0, 0.0])


def test_wind_forms_agree(rigid6: ParafoilModel) -> None:
    x0 = release_state(300.0)
    const = simulate(rigid6, x0, (0.0, 0.2), wind=(1.5, 0.0, 0.0), t_final=15.0)
    func = simulate(rigid6, x0, (0.0, 0.2), wind=lambda t, p: (1.5, 0.0, 0.0), t_final=15.0)
    obj = simulate(rigid6, x0, (0.0, 0.2), wind=_Breeze(1.5), t_final=15.0)
    np.testing.assert_allclose(func.x, const.x, atol=1e-12)
    np.testing.assert_allclose(obj.x, const.x, atol=1e-12)
    np.testing.assert_array_equal(const.wind[:, 0], 1.5)


def test_batch_matches_single_runs(rigid6: ParafoilModel) -> None:
    rng = np.random.default_rng(11)
    x0 = np.tile(release_state(500.0), (3, 1))
    x0[:, 6] += rng.uniform(-1.0, 1.0, 3)
    controls = np.array([[0.0, 0.0], [0.5, 0.4], [1.0, -0.8]])
    wind = np.array([[0.0, 0.0, 0.0], [2.0, 1.0, 0.0], [-1.0, 3.0, 0.0]])
    batch = simulate_batch(rigid6, x0, controls, wind, t_final=10.0, threads=2)
    assert batch.shape == (3, 1001, 12)
    for i in range(3):
        single = simulate(rigid6, x0[i], controls[i], wind=wind[i], t_final=10.0,
                          stop_altitude=None)
        np.testing.assert_allclose(batch[i], single.x, rtol=0, atol=1e-12)


@pytest.mark.parametrize("form", ["csv", "npz"])
def test_trajectory_round_trip(rigid6: ParafoilModel, tmp_path, form: str) -> None:
    traj = simulate(rigid6, release_state(50.0), (0.3, 0.5), wind=(1.0, 2.0, 0.0), t_final=30.0)
    path = tmp_path / f"traj.{form}"
    if form == "csv":
        traj.to_csv(path)
        back = Trajectory.from_csv(path)
    else:
        traj.to_npz(path)
        back = Trajectory.from_npz(path)
    for name in ("t", "x", "u", "wind", "air"):
        np.testing.assert_array_equal(getattr(back, name), getattr(traj, name), err_msg=name)
    assert back.status == traj.status == "ground"
    assert back.meta == traj.meta


def test_reference_method_and_air_data_columns(rigid6: ParafoilModel) -> None:
    traj = simulate(rigid6, release_state(300.0), (0.0, 0.0), t_final=3.0, method="cvodes")
    v, alpha, beta = rigid6.air(traj.x[-1], traj.wind[-1])
    np.testing.assert_allclose(traj.air[-1], [v, alpha, beta], rtol=1e-14)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"dt": 0.0}, r"dt: expected a positive step"),
    ({"dt": float("nan")}, r"dt: expected a positive step"),
    ({"t_final": -1.0}, r"t_final: expected a positive duration"),
    ({"x0": np.full(12, np.nan)}, r"x: expected finite values"),
    ({"x0": np.zeros(5)}, r"x: expected 12 elements"),
    ({"x0": release_state(-5.0)}, r"x0 altitude: expected above the stop altitude"),
    ({"x0": np.array([0, 0, 100.0] + [0.0] * 9)}, r"canopy airspeed above"),
    ({"controls": (1.5, 0.0)}, r"controls: expected delta_s in \[0.0, 1.0\]"),
    ({"controls": (0.0, 0.0, 0.0)}, r"controls: expected 2 values"),
    ({"wind": (1.0, 2.0)}, r"wind: expected 3 finite"),
    ({"wind": lambda t, p: (np.nan, 0.0, 0.0)}, r"wind at t=0.000 s: expected 3 finite"),
    ({"controls": lambda t, x: (np.nan, 0.0)}, r"controls at t=0.000 s: expected 2 finite"),
    ({"method": "euler"}, r"method: expected 'rk4' or 'cvodes'"),
], ids=["dt-zero", "dt-nan", "t-negative", "x0-nan", "x0-short", "x0-underground",
        "x0-no-airspeed", "brake-range", "controls-size", "wind-size", "wind-nan",
        "callback-nan", "method"])
def test_simulate_rejects_bad_input(rigid6: ParafoilModel, kwargs: dict, match: str) -> None:
    args = {"x0": release_state(100.0), "controls": (0.0, 0.0), "t_final": 1.0, **kwargs}
    with pytest.raises(SimulationError if "x: expected" not in match else ValueError,
                       match=match):
        simulate(rigid6, **args)


@pytest.mark.parametrize(("times", "values", "match"), [
    ([0.0, 1.0], [[0, 0]], r"expected K times and K x 2 values"),
    ([1.0], [[0, 0]], r"strictly increasing from 0 s"),
    ([0.0, 2.0, 1.0], [[0, 0]] * 3, r"strictly increasing from 0 s"),
], ids=["size-mismatch", "not-from-zero", "not-increasing"])
def test_schedule_validation(times, values, match: str) -> None:
    with pytest.raises(SimulationError, match=match):
        ControlSchedule(np.array(times), np.array(values, dtype=float))


@pytest.mark.parametrize(("args", "match"), [
    ({"x0": np.zeros(11)}, r"x0: expected shape \(B, 12\), got \(1, 11\)"),
    ({"controls": (0.1, 0.0, 0.0)}, r"controls: expected shape \(2,\) or \(2, 2\), got \(1, 3\)"),
    ({"controls": np.zeros((3, 2))}, r"controls: expected shape \(2,\) or \(2, 2\), got \(3, 2\)"),
    ({"wind": (1.0, 0.0)}, r"wind: expected shape \(3,\) or \(2, 3\), got \(1, 2\)"),
    ({"wind": (np.nan, 0.0, 0.0)}, r"wind: expected finite values"),
    ({"t_final": 0.0}, r"t_final / dt: expected 1 to"),
], ids=["x0-size", "controls-size", "controls-batch", "wind-size", "wind-nan", "no-steps"])
def test_batch_validation(rigid6: ParafoilModel, args: dict, match: str) -> None:
    x0 = np.tile(release_state(100.0), (2, 1))
    kwargs = {"x0": x0, "controls": (0.1, 0.0), "wind": (0.0, 0.0, 0.0), "t_final": 1.0, **args}
    with pytest.raises(SimulationError, match=match):
        simulate_batch(rigid6, **kwargs)


def test_simulator_is_reusable(rigid6: ParafoilModel) -> None:
    sim = Simulator(rigid6, dt=0.02)
    a = sim.run(release_state(200.0), (0.0, 0.1), t_final=5.0)
    b = sim.run(release_state(200.0), (0.0, 0.1), t_final=5.0)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.meta["dt"] == 0.02
