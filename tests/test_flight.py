"""Closed loop: guided drops land on a ground target; the harness and the metrics."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from mpc_parafoil import SimulationError, trim
from mpc_parafoil.flight.autopilot import MPCAutopilot, PolePlacementAutopilot
from mpc_parafoil.flight.loop import flight_metrics, fly
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.world.navigation import ExtendedKalmanFilter, NavConfig
from mpc_parafoil.world.sensors import SensorSuite


@dataclass(frozen=True)
class _Ground:
    position: np.ndarray


@dataclass(frozen=True)
class _Window:
    centre: np.ndarray
    normal_deg: float
    width: float = 1.0
    height: float = 1.0


def _straight_drop(model: ParafoilModel, h0: float = 100.0):
    tp = trim(model, 0.5)
    g = tp.glide_ratio
    path = PathDatabase(np.array([[0.0, 0.0, h0], [h0 * g, 0.0, 0.0]]))
    x0 = tp.x.copy()
    x0[2] = h0
    x0[1] = 5.0  # released 5 m to the side of the path
    return path, x0, _Ground(np.array([h0 * g, 0.0, 0.0]))


@pytest.mark.parametrize("autopilot", [MPCAutopilot, PolePlacementAutopilot],
                         ids=["lmpc", "pole-placement"])
def test_still_air_perfect_navigation_lands_within_1_m(rigid6: ParafoilModel,
                                                       autopilot) -> None:
    path, x0, target = _straight_drop(rigid6)
    log = fly(rigid6, autopilot(rigid6, path), x0, target=target)
    m = flight_metrics(log, target)
    assert log.end == "ground"
    assert m["miss_distance_m"] < 1.0, m
    assert m["fallback_count"] == 0
    assert abs(log.x[-1, 2]) < 0.05  # the last sample is at the ground


def test_window_metrics_of_a_known_crossing(rigid6: ParafoilModel) -> None:
    tp = trim(rigid6, 0.5)
    h0, hw = 60.0, 10.0
    L = (h0 - hw) * tp.glide_ratio
    window = _Window(np.array([L, 0.0, hw]), normal_deg=180.0)  # facade faces south
    path = PathDatabase(np.array([[0.0, 0.0, h0], [L, 0.0, hw], [L + 10.0, 0.0, hw - 4.0]]))
    x0 = tp.x.copy()
    x0[2] = h0
    log = fly(rigid6, MPCAutopilot(rigid6, path), x0, target=window)
    m = flight_metrics(log, window)
    assert log.end == "facade" and m["crossed_facade"]
    # the crossing point is where the last two samples straddle the facade plane
    d0, d1 = L - log.x[-2, 0], L - log.x[-1, 0]
    assert d0 > 0.0 >= d1
    s = d0 / (d0 - d1)
    point = log.x[-2, :3] + s * (log.x[-1, :3] - log.x[-2, :3])
    # right of the approach (flying north into a south facade): east
    assert m["window_lateral_error_m"] == pytest.approx(point[1])
    assert m["window_vertical_error_m"] == pytest.approx(point[2] - hw)
    assert m["through_window"] == (abs(point[1]) <= 0.5 and abs(point[2] - hw) <= 0.5)


def test_drop_with_the_estimator_and_sensors(rigid6: ParafoilModel) -> None:
    path, x0, target = _straight_drop(rigid6, h0=40.0)
    nav = ExtendedKalmanFilter(rigid6, x0, NavConfig(dt=0.05))
    log = fly(rigid6, MPCAutopilot(rigid6, path), x0, navigation=nav,
              sensors=SensorSuite.default(seed=3), target=target, nav_dt=0.05)
    assert log.meta["navigation"] == "ekf"
    assert log.est_x.shape[0] == pytest.approx(log.t[-1] / 0.05, abs=2)
    err = np.abs(log.est_x[-1, :2] - log.x[-2, :2])
    assert np.all(err < 5.0)
    assert flight_metrics(log, target)["miss_distance_m"] < 10.0


def test_rates_must_be_multiples_of_the_plant_step(rigid6: ParafoilModel) -> None:
    path, x0, _ = _straight_drop(rigid6)
    with pytest.raises(SimulationError, match=r"nav_dt: expected a multiple of plant_dt"):
        fly(rigid6, MPCAutopilot(rigid6, path), x0, nav_dt=0.033)


def test_replanning_in_flight_is_counted_and_rate_limited() -> None:
    """A turbulent drop whose wind estimate leaves the plan's wind re-plans, at most once per
    min_replan_interval; with re-planning off, none."""
    from mpc_parafoil.flight.drop import DropScenario, run_drop

    scenario = DropScenario(sensors="realistic", turbulence="light", seed=3)
    on = run_drop(scenario, "lmpc")
    off = run_drop(DropScenario(sensors="realistic", turbulence="light", seed=3,
                                replan=False), "lmpc")
    assert on.metrics["replan_count"] >= 1
    assert off.metrics["replan_count"] == 0
    interval = scenario.planner.min_replan_interval
    assert on.metrics["replan_count"] <= on.metrics["flight_time_s"] / interval + 1
    replans = on.log.references["replans"]
    assert np.all(np.diff(replans) >= 0)


def test_pole_placement_below_the_path_end_asks_for_the_flattest_glide(
        rigid6: ParafoilModel) -> None:
    """An aim point that is not below the vehicle (glide ratio infinite) is no error: the
    alpha reference is the polar's flattest glide."""
    from mpc_parafoil.world.navigation import Estimate

    path, x0, _ = _straight_drop(rigid6, h0=20.0)
    ap = PolePlacementAutopilot(rigid6, path)
    x = x0.copy()
    x[0], x[1], x[2] = 20.0 * trim(rigid6, 0.5).glide_ratio - 5.0, 0.0, -1.0  # below the end
    est = Estimate(t=0.0, x=x, wind=np.zeros(3), gyro_bias=np.zeros(3),
                   covariance=np.eye(17))
    out = ap.step(0.0, est)
    assert np.all(np.isfinite(out.command))
    assert out.lateral.fallback.value == "none"
    np.testing.assert_allclose(out.references["alpha_ref"], ap.alpha_reference(np.inf))
    np.testing.assert_allclose(ap.alpha_reference(np.inf), ap.alpha_reference(1e9))


def test_pole_placement_with_no_headway_asks_for_the_flattest_glide(
        rigid6: ParafoilModel) -> None:
    """A headwind gust within 0.1 m/s of the airspeed on the track (ground speed 0.05 m/s): the
    commanded air glide ratio ``g V / V_g`` tends to infinity, so the alpha reference is the
    flattest glide, as for an aim point level with the vehicle; no error ends the flight (a
    study drop in moderate turbulence stopped here with a GuidanceError)."""
    from mpc_parafoil.world.navigation import Estimate

    path, x0, _ = _straight_drop(rigid6, h0=20.0)
    ap = PolePlacementAutopilot(rigid6, path)
    v = ap.speed(ap.pp.settings.design_brake)  # the airspeed the first step flies
    x = x0.copy()
    x[1] = 0.0  # on the path: the track to the aim point is north, into the wind
    est = Estimate(t=0.0, x=x, wind=np.array([-(v - 0.05), 0.0, 0.0]),
                   gyro_bias=np.zeros(3), covariance=np.eye(17))
    out = ap.step(0.0, est)
    assert np.all(np.isfinite(out.command))
    assert out.lateral.fallback.value == "none"
    np.testing.assert_allclose(out.references["alpha_ref"], ap.alpha_reference(np.inf))
