"""Simulation health: every run-ending check of the open-loop simulator and the closed loop,
and the downstream consumers (metrics, the study runner) treating a failed flight as failed."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from mpc_parafoil import ModelError, SimulationError, build_model, simulate, trim
from mpc_parafoil.control.base import SolveStatus, StepResult
from mpc_parafoil.flight.loop import AutopilotOutput, FlightLog, flight_metrics, fly
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.vehicle import Vehicle
from mpc_parafoil.montecarlo.schema import load_study
from mpc_parafoil.montecarlo.summary import group_stats
from mpc_parafoil.montecarlo.tasks import fly_drop, study_tasks
from mpc_parafoil.simulation.simulate import (
    PITCH_MARGIN_DEG,
    STALL_FRACTION,
    Simulator,
    default_stall_airspeed,
    release_state,
)
from mpc_parafoil.simulation.trajectory import FAILURE_STATUSES, Trajectory
from mpc_parafoil.world.navigation import Estimate

PITCH_LIMIT = math.radians(90.0 - PITCH_MARGIN_DEG)


def _pitching_up(h: float = 100.0) -> np.ndarray:
    """Nose up at 88 deg and pitching up at 0.5 rad/s: the 89 deg margin is 2 deg away."""
    x = release_state(h)
    x[4], x[10] = math.radians(88.0), 0.5
    return x


def _climbing(h: float = 100.0) -> np.ndarray:
    """Slow (4 m/s) and 70 deg nose up: gravity takes the airspeed below the stall threshold."""
    x = release_state(h, u=4.0, w=0.0)
    x[4] = math.radians(70.0)
    return x


def _tailwind_gust(t: float, position: np.ndarray) -> np.ndarray:
    """From t = 0.3 s on, air moving with the vehicle: 7 m/s from behind (the release heading is
    north) and 2.5 m/s down, about its velocity then; the canopy airspeed falls below 1 m/s."""
    return np.array([7.0, 0.0, -2.5]) if t >= 0.3 else np.zeros(3)


def _assert_ends_on_a_good_sample(sim: Simulator, traj: Trajectory) -> None:
    for name in ("t", "x", "u", "wind", "air"):
        assert np.all(np.isfinite(getattr(traj, name))), f"non-finite {name} returned"
    last = sim.health(traj.x[-1], traj.wind[-1])
    assert last.ok, f"the last row is not a good state: {last}"


# ------------------------------------------------------------------------------ thresholds
def test_default_stall_threshold_is_half_the_full_brake_glide(rigid6: ParafoilModel) -> None:
    v_full = trim(rigid6, 1.0, 0.0).airspeed
    assert default_stall_airspeed(rigid6) == pytest.approx(STALL_FRACTION * v_full, rel=1e-12)
    # warg-2006: 6.02 m/s at full brake, well below the 7.3 m/s of the seed's release state
    assert 2.9 < default_stall_airspeed(rigid6) < 3.1
    assert rigid6.air(release_state(100.0))[0] > 2.0 * default_stall_airspeed(rigid6)
    assert Simulator(rigid6, stall_airspeed=0.0).stall_airspeed == 0.0


def test_every_euler_pitch_angle_is_checked(warg: Vehicle) -> None:
    nine = build_model(warg, "ninedof")
    sim = Simulator(nine)
    x = nine.from_rigid6(release_state(100.0))
    assert sim.health(x).ok
    for name in ("theta", "theta_p"):
        bad = x.copy()
        bad[nine.state_index(name)] = -math.radians(89.5)  # nose down counts as well
        h = sim.health(bad)
        assert h.status == "pitch_singularity" and f"|{name}| = 89.500 deg" in h.reason
    yawed = x.copy()
    yawed[nine.state_index("psi_p")] = math.radians(89.5)  # a heading is not a pitch
    assert sim.health(yawed).ok


@pytest.mark.parametrize(("column", "value", "status", "words"), [
    (8, np.nan, "diverged", "non-finite state (w)"),
    (6, 350.0, "diverged", "|u| = 350 m/s above 300 m/s"),
    (11, -150.0, "diverged", "|r| = 150 rad/s above 100 rad/s"),
    ({6: 250.0, 9: 101.0}, None, "diverged", "|p| = 101 rad/s above 100 rad/s"),  # not |u|
    (4, math.radians(89.2), "pitch_singularity", "within 1 deg of the Euler-angle singularity"),
    (6, 2.0, "stall", "canopy airspeed 2.828 m/s below the stall threshold"),
], ids=["nan", "speed", "rate", "rate-beside-fast", "pitch", "stall"])
def test_health_of_one_state(rigid6: ParafoilModel, column: Any, value: Any, status: str,
                             words: str) -> None:
    sim = Simulator(rigid6)
    x = release_state(100.0)
    for i, v in (column.items() if isinstance(column, dict) else [(column, value)]):
        x[i] = v
    h = sim.health(x)
    assert h.status == status and not h.ok
    assert words in h.reason, h.reason
    assert status in FAILURE_STATUSES


# ------------------------------------------------------------------------------ open loop
CASES: dict[str, tuple[Callable[[], np.ndarray], Any, str]] = {
    "pitch": (_pitching_up, None, "pitch_singularity"),
    "stall-climb": (_climbing, None, "stall"),
    "stall-gust": (lambda: release_state(100.0), _tailwind_gust, "stall"),
    "ground": (lambda: release_state(2.0), None, "ground"),
}


# a varying wind always takes the step-by-step path
PATHS = [(case, path) for case in CASES for path in ("chunks", "steps")
         if CASES[case][1] is None or path == "steps"]


@pytest.mark.parametrize(("case", "path"), PATHS, ids=[f"{c}-{p}" for c, p in PATHS])
def test_open_loop_ends_on_the_last_good_sample(rigid6: ParafoilModel, case: str,
                                                path: str) -> None:
    make_x0, wind, status = CASES[case]
    # a constant input takes the chunked mapaccum path, a callback the step-by-step one
    controls: Any = (0.0, 0.0) if path == "chunks" else (lambda t, x: (0.0, 0.0))
    sim = Simulator(rigid6)
    traj = sim.run(make_x0(), controls, wind=wind, t_final=5.0)
    assert traj.status == status, traj.reason
    assert traj.failed is (status in FAILURE_STATUSES)
    _assert_ends_on_a_good_sample(sim, traj)
    assert len(traj) >= 2 and traj.t[-1] < 5.0
    if status == "pitch_singularity":
        assert np.max(np.abs(traj.x[:, 4])) < PITCH_LIMIT
        assert "|theta| = 89." in traj.reason
    elif status == "stall":
        assert np.min(traj.air[:, 0]) >= sim.stall_airspeed
        assert "below the stall threshold 3.010 m/s" in traj.reason
        # the next sample, the first one below the threshold (in its own wind), is not returned
        x_next = sim.step(traj.x[-1], traj.u[-1], traj.wind[-1])
        w_next = traj.wind[-1] if wind is None else wind(traj.t[-1] + sim.dt, x_next[:3])
        assert rigid6.air(x_next, w_next)[0] < sim.stall_airspeed
    else:
        assert traj.x[-1, 2] == pytest.approx(0.0, abs=1e-9)
        assert traj.reason.startswith("reached the stop altitude 0 m")


def test_same_end_on_both_paths(rigid6: ParafoilModel) -> None:
    sim = Simulator(rigid6)
    a = sim.run(_climbing(), (0.0, 0.3), t_final=2.0)
    b = sim.run(_climbing(), lambda t, x: (0.0, 0.3), t_final=2.0)
    assert a.status == b.status == "stall" and a.reason == b.reason
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)


def test_stall_check_can_be_switched_off(rigid6: ParafoilModel) -> None:
    traj = simulate(rigid6, _climbing(), t_final=0.5, stall_airspeed=0.0)
    assert traj.status == "completed" and traj.reason == "reached t_final = 0.500 s"
    assert np.min(traj.air[:, 0]) < default_stall_airspeed(rigid6)  # it did fly that slow


def test_diverging_seed6_returns_no_nan(seed6: ParafoilModel) -> None:
    """The seed's too-stiff yaw at 10 ms (its defect 4) blows up within two steps."""
    sim = Simulator(seed6)
    traj = sim.run(release_state(500.0), (0.0, 0.2), t_final=5.0)
    assert traj.status == "diverged" and "|r| = " in traj.reason, traj.reason
    _assert_ends_on_a_good_sample(sim, traj)
    bad = sim.step(traj.x[-1], traj.u[-1], traj.wind[-1])
    assert not sim.health(bad).ok  # the sample after the last one returned is the bad one


def test_failed_status_and_reason_survive_the_files(rigid6: ParafoilModel, tmp_path) -> None:
    traj = simulate(rigid6, _climbing(), t_final=1.0)
    assert traj.status == "stall"
    for back in (Trajectory.from_npz(traj.to_npz(tmp_path / "t.npz")),
                 Trajectory.from_csv(traj.to_csv(tmp_path / "t.csv"))):
        assert back.status == "stall" and back.reason == traj.reason
        assert back.meta["stall_airspeed"] == pytest.approx(default_stall_airspeed(rigid6))


@pytest.mark.parametrize(("change", "error", "match"), [
    ({4: math.radians(89.9)}, SimulationError, r"x0: expected a state that passes the health "
                                               r"checks, got pitch_singularity: \|theta\| = 89"),
    ({6: 2.0, 8: 0.5}, SimulationError, r"got stall: canopy airspeed 2.062 m/s below"),
    ({10: 150.0}, SimulationError, r"got diverged: \|q\| = 150 rad/s above 100 rad/s"),
    ({9: np.nan}, ModelError, r"x: expected finite values"),
], ids=["pitch", "stall", "rate", "nan"])
def test_an_unhealthy_initial_state_is_refused(rigid6: ParafoilModel, change: dict,
                                               error: type, match: str) -> None:
    x0 = release_state(100.0)
    for i, v in change.items():
        x0[i] = v
    with pytest.raises(error, match=match):
        simulate(rigid6, x0, t_final=1.0)


# ------------------------------------------------------------------------------ closed loop
class _Scripted:
    """An autopilot that commands ``command(t)`` (no guidance, no solver)."""

    name = "scripted"
    dt = 0.1

    def __init__(self, command: Callable[[float], Any]) -> None:
        self.command = command

    def reset(self) -> None:
        """Nothing to forget."""

    def step(self, t: float, estimate: Estimate) -> AutopilotOutput:
        u = np.asarray(self.command(t), dtype=float)
        res = StepResult(u=u, status=SolveStatus.NOT_AN_OPTIMIZER)
        return AutopilotOutput(command=u, lateral=res, longitudinal=res)


def _glide(t: float) -> tuple[float, float]:
    return (0.5, 0.1)


def _nan_after_half_a_second(t: float) -> tuple[float, float]:
    return (0.5, float("nan")) if t >= 0.5 else (0.5, 0.1)


@pytest.mark.parametrize(("x0", "command", "wind", "end", "words"), [
    (release_state(100.0), _nan_after_half_a_second, None, "diverged",
     "non-finite command [0.5, nan] from the autopilot at t = 0.500 s"),
    (_pitching_up(), _glide, None, "pitch_singularity", "|theta| = 89."),
    (release_state(100.0), _glide, _tailwind_gust, "stall", "below the stall threshold"),
    (_climbing(), _glide, None, "stall", "below the stall threshold"),
    (release_state(1.5), _glide, None, "ground", "reached the ground altitude 0 m"),
], ids=["nan-command", "pitch", "stall-gust", "stall-climb", "ground"])
def test_closed_loop_ends_with_the_status(rigid6: ParafoilModel, x0: np.ndarray,
                                         command: Callable[[float], Any], wind: Any, end: str,
                                         words: str) -> None:
    log = fly(rigid6, _Scripted(command), x0, wind=wind, t_max=5.0)
    assert log.end == end, log.end_reason
    assert words in log.end_reason, log.end_reason
    for name in ("t", "x", "u_cmd", "u", "wind", "est_x"):
        assert np.all(np.isfinite(getattr(log, name))), f"non-finite {name} in the log"
    assert log.t[-1] < 5.0 and len(log.t) == len(log.x) == len(log.u_cmd)
    m = flight_metrics(log, _Ground(np.array([50.0, 0.0, 0.0])))
    assert m["end"] == end
    if end in FAILURE_STATUSES:
        assert Simulator(rigid6).health(log.x[-1], log.wind[-1]).ok  # the last good sample
        assert math.isnan(m["miss_distance_m"]) and m["through_window"] is False
    else:
        assert log.x[-1, 2] <= 0.0 < log.x[-2, 2]  # the sample past the ground is kept
        assert m["miss_distance_m"] == pytest.approx(
            float(np.hypot(log.x[-1, 0] - 50.0, log.x[-1, 1])))
    if end == "diverged":
        assert log.t[-1] == pytest.approx(0.5)  # logged with the command held before it
        np.testing.assert_array_equal(log.u_cmd[-1], [0.5, 0.1])


class _Ground:
    def __init__(self, position: np.ndarray) -> None:
        self.position = position


class _Window:
    centre = np.array([30.0, 0.0, 50.0])
    normal_deg = 180.0
    width = height = 1.0


def test_failed_flight_has_no_window_score(rigid6: ParafoilModel) -> None:
    log = fly(rigid6, _Scripted(_glide), _climbing(), t_max=5.0, target=_Window())
    m = flight_metrics(log, _Window())
    assert log.end == "stall"
    assert m["crossed_facade"] is False and m["through_window"] is False
    assert all(math.isnan(m[k]) for k in ("miss_distance_m", "window_lateral_error_m",
                                          "window_vertical_error_m"))


def test_an_unhealthy_release_is_refused_by_fly(rigid6: ParafoilModel) -> None:
    x0 = release_state(100.0)
    x0[4] = math.radians(89.9)
    with pytest.raises(SimulationError, match=r"x0: expected a state that passes the health "
                                              r"checks, got pitch_singularity"):
        fly(rigid6, _Scripted(_glide), x0, t_max=1.0)


# ------------------------------------------------------------------------------ study runner
def test_study_records_a_failed_flight_as_failed(tiny_file, monkeypatch) -> None:
    """Drop 1 of the tiny study (pole placement, flown) with an autopilot that breaks at 1 s:
    the row is a failed drop (status ``diverged``, the reason in ``error``), not a miss."""
    import mpc_parafoil.flight.drop as drop_module

    real_fly = drop_module.fly

    def breaking_fly(model: ParafoilModel, autopilot: Any, x0: Any, **kw: Any) -> FlightLog:
        step = autopilot.step

        def broken(t: float, estimate: Estimate) -> AutopilotOutput:
            out = step(t, estimate)
            return replace(out, command=np.array([np.nan, 0.0])) if t >= 1.0 else out

        autopilot.step = broken
        return real_fly(model, autopilot, x0, **kw)

    monkeypatch.setattr(drop_module, "fly", breaking_fly)
    task = study_tasks(load_study(tiny_file))[1]
    row, result = fly_drop(task)
    assert result is not None and result.log.end == "diverged"
    assert row["status"] == row["end"] == "diverged"
    assert row["error"].startswith("non-finite command [nan, 0.0] from the autopilot at t = 1.0")
    assert math.isnan(row["miss_distance_m"]) and row["through_window"] is False
    assert "ground_cross_m" not in row
    stats = group_stats([row], seed=1)
    assert (stats["n"], stats["n_error"], stats["n_guidance_error"]) == (0, 1, 0)
    assert math.isnan(stats["cep50_m"])
