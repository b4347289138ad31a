"""Fault injection: each fault does what it says in the closed loop, a flight without faults is
the fault-free one number for number, bad definitions name their field, and a faults study runs
through the study runner with its seeds paired."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mpc_parafoil.analysis.trim import TrimPoint, trim
from mpc_parafoil.control.base import SolveStatus, StepResult
from mpc_parafoil.errors import (
    SensorError,
    SimulationError,
    StudyError,
    VehicleError,
    WindError,
)
from mpc_parafoil.flight.loop import AutopilotOutput, FlightLog, fly
from mpc_parafoil.model import ParafoilModel, build_model
from mpc_parafoil.model.vehicle import load_vehicle
from mpc_parafoil.montecarlo.runner import StudyResult, run_study
from mpc_parafoil.montecarlo.schema import load_study
from mpc_parafoil.montecarlo.tasks import input_columns, study_tasks
from mpc_parafoil.world.faults import (
    FAULT_KINDS,
    AHRSBias,
    FaultInjector,
    GPSDropout,
    GPSSpikes,
    Gust,
    SlowActuator,
    StuckActuator,
    WrongMass,
    describe,
    with_seed,
)
from mpc_parafoil.world.measurements import measurement_model, wrap_angle
from mpc_parafoil.world.navigation import Estimate, ExtendedKalmanFilter, NavConfig
from mpc_parafoil.world.sensors import SensorSuite
from mpc_parafoil.world.wind import wind_from_spec

STUDIES = Path(__file__).resolve().parents[1] / "studies"


# ---------------------------------------------------------------------------- helpers
class _Scripted:
    """An autopilot without guidance: ``delta_s`` held, ``delta_a`` a constant plus a sine, or a
    step at ``step_at``; every 0.25 s."""

    name = "scripted"

    def __init__(self, delta_s: float = 0.5, delta_a: float = 0.0, amplitude: float = 0.0,
                 period: float = 6.0, step_at: float | None = None, dt: float = 0.25) -> None:
        self.delta_s, self.delta_a, self.amplitude = delta_s, delta_a, amplitude
        self.period, self.step_at, self.dt = period, step_at, dt

    def reset(self) -> None:
        pass

    def step(self, t: float, estimate: Estimate) -> AutopilotOutput:
        da = self.delta_a + self.amplitude * math.sin(2 * math.pi * t / self.period)
        if self.step_at is not None and t < self.step_at:
            da = 0.0
        u = np.array([self.delta_s, da])
        res = StepResult(u=u, status=SolveStatus.NOT_AN_OPTIMIZER)
        return AutopilotOutput(command=u, lateral=res, longitudinal=res, references={})


class _Recorder:
    """Navigation that returns the truth and keeps every measurement it is handed."""

    def __init__(self) -> None:
        self.seen: list[Any] = []

    def step(self, t: float, u: Any, measurements: list[Any],
             truth: tuple[np.ndarray, np.ndarray] | None = None) -> Estimate:
        assert truth is not None
        self.seen += measurements
        return Estimate(t=t, x=truth[0].copy(), wind=truth[1].copy(), gyro_bias=np.zeros(3),
                        covariance=np.eye(17))


@pytest.fixture(scope="module")
def glide(rigid6: ParafoilModel) -> TrimPoint:
    return trim(rigid6, 0.5)


@pytest.fixture(scope="module")
def x0(glide: TrimPoint) -> np.ndarray:
    """The straight glide at delta_s = 0.5, heading north, 100 m up."""
    x = glide.x.copy()
    x[2] = 100.0
    return x


def _truth_at(log: FlightLog, t: float) -> np.ndarray:
    i = int(np.argmin(np.abs(log.t - t)))
    assert abs(log.t[i] - t) < 1e-9
    return log.x[i]


# ---------------------------------------------------------------------------- no fault
def test_no_fault_flight_is_the_fault_free_one() -> None:
    """Scripted inputs, light turbulence, sensors and the EKF, 8 s: the numbers below were
    printed by ``fly`` as it was before fault injection existed (same machine: bit-identical;
    the tolerance only absorbs other platforms' last bits), on warg-2006 as it was then (the
    seed's inertia, kept as ``warg-2006-seed-inertia``)."""
    rigid6 = build_model(load_vehicle("warg-2006-seed-inertia"), "rigid6")
    glide = trim(rigid6, 0.5)
    x0 = glide.x.copy()
    x0[2] = 100.0

    def run(faults: Any) -> FlightLog:
        wind = wind_from_spec(speed=3.0, from_deg=270.0, turbulence="light", seed=5, dt=0.01,
                              airspeed=glide.airspeed, duration=20.0, release_altitude=100.0,
                              sink_rate=glide.sink_rate)
        nav = ExtendedKalmanFilter(rigid6, x0, NavConfig(dt=0.05))
        return fly(rigid6, _Scripted(amplitude=0.3), x0, wind=wind, navigation=nav,
                   sensors=SensorSuite.default(seed=5), t_max=8.0, faults=faults)

    log = run(None)
    assert (len(log.t), len(log.est_t), log.end) == (801, 160, "time")
    assert "faults" not in log.meta
    reference = {
        "x": [62.94127069673171, 23.473475623767076, 81.9777777194624, 0.06587508775062778,
              0.04208999893186301, 0.16303898045900803, 7.779056435832589, 2.369206221774067,
              1.7019300100809653, 0.028240028469987886, 0.03189540480122635,
              0.06514328932584026],
        "est_x": [64.06302978045005, 23.20065900247545, 81.13961795469993, 0.0650199951401542,
                  0.04091732217579996, 0.1554699329369016, 8.72423777475847,
                  1.9275794003993927, 2.5184596761087734, 0.03446181212174029,
                  0.02789160657560493, 0.060966760010701185],
        "est_wind": [1.8796893147886018, 2.370704559625299, 0.0],
    }
    for key, value in reference.items():
        assert_allclose(getattr(log, key)[-1], value, rtol=1e-9, atol=1e-9, err_msg=key)
    assert_allclose([log.u.sum(), log.x.sum(), log.est_x.sum()],
                    [424.7528480019697, 116330.76521815108, 23527.19342139391], rtol=1e-9)
    empty = run(())  # an empty fault list is no fault, bit for bit
    for key in ("x", "u", "wind", "est_x", "est_wind"):
        assert np.array_equal(getattr(empty, key), getattr(log, key)), key


# ---------------------------------------------------------------------------- actuator
def test_stuck_asymmetric_brake_is_constant_after_t0_and_turns_right(
        rigid6: ParafoilModel, x0: np.ndarray) -> None:
    t0 = 2.0
    log = fly(rigid6, _Scripted(amplitude=0.3, period=3.0), x0, t_max=8.0,
              faults=[StuckActuator("delta_a", t0, deflection=0.2)])
    after = log.t >= t0 - 1e-9
    assert np.all(log.u[after, 1] == 0.2)
    assert np.ptp(log.u[~after, 1]) > 0.1  # it moved before
    assert np.ptp(log.u_cmd[after, 1]) > 0.5  # while the command kept moving
    psi = log.x[:, 5][np.flatnonzero(after)[0] + 100:]  # from 1 s after t0
    assert np.all(np.diff(psi) > 0) and psi[-1] - psi[0] > 0.2  # positive delta_a: turns right
    assert log.meta["faults"] == "stuck_actuator(channel=delta_a, t0=2, deflection=0.2)"


def test_frozen_side_holds_while_the_other_follows(rigid6: ParafoilModel,
                                                   x0: np.ndarray) -> None:
    t0 = 1.5
    log = fly(rigid6, _Scripted(amplitude=0.3, period=3.0), x0, t_max=5.0,
              faults=[StuckActuator("left", t0)])
    left, right = log.u[:, 0] - 0.5 * log.u[:, 1], log.u[:, 0] + 0.5 * log.u[:, 1]
    after = log.t >= t0 - 1e-9
    i0 = int(np.flatnonzero(after)[0])
    assert_allclose(left[after], left[i0 - 1], rtol=0, atol=1e-12,
                    err_msg="the left brake is frozen where it was at t0")
    # the right servo does what it does in a healthy flight with the same (scripted) commands
    healthy = fly(rigid6, _Scripted(amplitude=0.3, period=3.0), x0, t_max=5.0)
    assert np.array_equal(healthy.u_cmd, log.u_cmd)
    right_healthy = healthy.u[:, 0] + 0.5 * healthy.u[:, 1]
    assert_allclose(right, right_healthy, rtol=0, atol=1e-12)
    assert np.ptp(right[after]) > 0.25
    assert np.max(np.abs(log.u[~after] - healthy.u[~after])) == 0.0


def test_slow_actuator_lags_by_its_factor(rigid6: ParafoilModel, x0: np.ndarray) -> None:
    """A 0.5 step of delta_a: rate limit then lag; both scale with the factor, so does t90."""
    def t90(faults: Any) -> tuple[float, FlightLog]:
        log = fly(rigid6, _Scripted(delta_a=0.5, step_at=1.0), x0, t_max=4.0, faults=faults)
        reached = log.t[log.u[:, 1] >= 0.45]
        return float(reached[0]) - 1.0, log

    nominal, log_n = t90(None)
    slow, log_s = t90([SlowActuator(4.0)])
    assert nominal == pytest.approx(0.47, abs=0.02)  # 0.395 s at 1/s, then tau = 0.1 s
    assert slow / nominal == pytest.approx(4.0, rel=0.05)
    assert np.all(log_s.u[:, 1] <= log_n.u[: len(log_s.t), 1] + 1e-12)
    assert np.max(np.diff(log_s.u[:, 1])) <= 0.25 * 0.01 + 1e-12  # rate limit 1/s / 4


# ---------------------------------------------------------------------------- sensors
def test_gps_dropout_withholds_every_fix_and_the_ekf_coasts(
        rigid6: ParafoilModel, x0: np.ndarray) -> None:
    t0, duration = 3.0, 3.0
    rec = _Recorder()
    fly(rigid6, _Scripted(amplitude=0.2), x0, navigation=rec, sensors=SensorSuite.default(seed=2),
        t_max=8.0, faults=[GPSDropout(t0, duration)])
    gps = [m.t_valid for m in rec.seen if m.kind.startswith("gps")]
    assert gps and not any(t0 - 1e-9 <= t < t0 + duration - 1e-9 for t in gps)
    assert min(gps) < t0 and max(gps) > t0 + duration  # fixes before and after
    ahrs = [m.t_valid for m in rec.seen if m.kind == "ahrs_attitude"]
    assert sum(t0 <= t < t0 + duration for t in ahrs) == pytest.approx(20 * duration, abs=1)

    nav = _Keeping(ExtendedKalmanFilter(rigid6, x0, NavConfig(dt=0.05)))
    log = fly(rigid6, _Scripted(amplitude=0.2), x0, navigation=nav,
              sensors=SensorSuite.default(seed=2), t_max=8.0, faults=[GPSDropout(t0, duration)])
    std_n = np.array([e.std[0] for e in nav.estimates])  # north position, m
    t = log.est_t
    fused = np.array([e.gps_fused for e in nav.estimates])
    inside = (t > t0 + 1.0) & (t < t0 + duration)  # after the last delayed fix arrived
    assert fused[-1] > fused[inside][-1] > 0 and np.ptp(fused[inside]) == 0
    assert np.all(np.diff(std_n[inside]) > 0), "the position covariance grows while coasting"
    assert std_n[inside][-1] > 1.25 * std_n[t < t0][-1]
    assert std_n[-1] < std_n[inside][-1]  # and shrinks again after


class _Keeping:
    """An estimator that keeps its estimates."""

    def __init__(self, inner: ExtendedKalmanFilter) -> None:
        self.inner = inner
        self.estimates: list[Estimate] = []

    def estimate(self) -> Estimate:
        return self.inner.estimate()

    def step(self, t: float, u: Any, measurements: list[Any], truth: Any = None) -> Estimate:
        self.estimates.append(self.inner.step(t, u, measurements, truth))
        return self.estimates[-1]


def test_perfect_navigation_extrapolates_through_a_dropout(rigid6: ParafoilModel,
                                                           x0: np.ndarray) -> None:
    t0, duration = 2.0, 3.0
    def wind(t: float, position: Any) -> np.ndarray:
        return np.array([0.0, 0.5 * t, 0.0])  # a freshening westerly

    log = fly(rigid6, _Scripted(delta_a=0.3), x0, wind=wind, t_max=7.0,
              faults=[GPSDropout(t0, duration)])
    t = log.est_t
    inside = (t >= t0 - 1e-9) & (t < t0 + duration - 1e-9)
    k = int(np.flatnonzero(inside)[0]) - 1  # the last estimate before the dropout
    fix = _truth_at(log, t[k])
    v = measurement_model("gps_velocity", fix)
    expected = fix[:2] + np.outer(t[inside] - t[k], v[:2])
    assert_allclose(log.est_x[inside, :2], expected, rtol=0, atol=1e-9)
    truth = np.array([_truth_at(log, ti) for ti in t])
    assert_allclose(log.est_x[inside, 2:], truth[inside, 2:], rtol=0, atol=0,
                    err_msg="altitude, attitude, velocities and rates stay true")
    assert_allclose(log.est_wind[inside], np.tile(log.est_wind[k], (inside.sum(), 1)),
                    rtol=0, atol=0, err_msg="the wind is held")
    assert log.wind[-1, 1] > log.est_wind[inside][-1, 1] + 1.0
    drift = np.linalg.norm(log.est_x[inside, :2] - truth[inside, :2], axis=1)
    assert drift[-1] > 1.0  # in a turn, straight-line dead reckoning drifts
    assert_allclose(log.est_x[~inside & (t > t0)], truth[~inside & (t > t0)], rtol=0, atol=0)


def test_gps_spikes_are_seeded_poisson_outliers_of_the_given_size(
        rigid6: ParafoilModel, x0: np.ndarray) -> None:
    spikes = GPSSpikes(size=10.0, rate_hz=0.5, seed=3, t_start=1.0)
    times, offsets = spikes.spikes(t_max=2000.0)
    rng = np.random.default_rng(3)
    t, expected = 1.0, []
    while True:
        t += rng.exponential(2.0)
        rng.uniform(0.0, 2 * math.pi)
        if t >= 2000.0:
            break
        expected.append(t)
    assert_allclose(times, expected, rtol=0, atol=0)
    assert abs(len(times) - 0.5 * 1999.0) < 4 * math.sqrt(0.5 * 1999.0)
    assert_allclose(np.linalg.norm(offsets, axis=1), 10.0, rtol=1e-12)
    assert np.all(offsets[:, 2] == 0.0)
    # the first spikes are a prefix of the longer draw
    assert_allclose(spikes.spikes(t_max=10.0)[0], times[times < 10.0], rtol=0, atol=0)

    rec = _Recorder()
    log = fly(rigid6, _Scripted(amplitude=0.2), x0, navigation=rec, t_max=12.0,
              sensors=SensorSuite.default(seed=4, perfect=True), faults=[spikes])
    assert_allclose(log.meta["gps_spike_times"], times[times < 12.0], rtol=0, atol=0)
    hit = []
    for m in rec.seen:
        if m.kind == "gps_position":
            d = m.value - _truth_at(log, m.t_valid)[:3]
            k = np.flatnonzero((times <= m.t_valid + 1e-9) & (m.t_valid < times + 0.2 - 1e-9))
            assert_allclose(d, offsets[k].sum(axis=0), rtol=0, atol=1e-9)
            hit += list(k)
        elif m.kind == "gps_velocity":
            v = measurement_model("gps_velocity", _truth_at(log, m.t_valid))
            assert_allclose(m.value, v, rtol=0, atol=1e-12)
    # one 5 Hz fix per 0.2 s spike: the first at or after t_k, delivered 0.5 s later
    delivered = [k for k, tk in enumerate(times)
                 if math.ceil(tk / 0.2 - 1e-9) * 0.2 + 0.5 <= 12.0 + 1e-9]
    assert len(delivered) > 3 and sorted(hit) == delivered


def test_ahrs_bias_shows_in_the_measured_and_the_perfect_attitude(
        rigid6: ParafoilModel, x0: np.ndarray) -> None:
    bias = AHRSBias(t0=2.0, bias_deg=(1.0, -2.0, 5.0))
    rec = _Recorder()
    log = fly(rigid6, _Scripted(), x0, navigation=rec, t_max=4.0,
              sensors=SensorSuite.default(seed=1, perfect=True), faults=[bias])
    att = [m for m in rec.seen if m.kind == "ahrs_attitude"]
    for m in att:
        d = m.value - _truth_at(log, m.t_valid)[3:6]
        d[2] = wrap_angle(d[2])
        assert_allclose(d, np.radians([1.0, -2.0, 5.0]) if m.t_valid >= 2.0 - 1e-9 else 0.0,
                        rtol=0, atol=1e-12, err_msg=f"t = {m.t_valid}")
    assert sum(m.t_valid >= 2.0 for m in att) == pytest.approx(40, abs=1)  # 20 Hz for 2 s
    perfect = fly(rigid6, _Scripted(), x0, t_max=4.0, faults=[bias])
    d = perfect.est_x[:, 3:6] - np.array([_truth_at(perfect, t)[3:6] for t in perfect.est_t])
    after = perfect.est_t >= 2.0 - 1e-9
    assert_allclose(d[after], np.tile(np.radians([1.0, -2.0, 5.0]), (after.sum(), 1)),
                    rtol=0, atol=1e-12)
    assert np.all(d[~after] == 0.0)


# ---------------------------------------------------------------------------- wind
def test_gust_is_in_the_plant_wind_not_in_what_navigation_is_told(
        rigid6: ParafoilModel, x0: np.ndarray) -> None:
    gust = Gust(start=1.0, length_s=4.0, speed=2.0, from_deg=0.0)  # a headwind gust
    mean = np.array([0.0, 1.0, 0.0])
    log = fly(rigid6, _Scripted(), x0, wind=mean, t_max=9.0, faults=[gust])
    calm = fly(rigid6, _Scripted(), x0, wind=mean, t_max=9.0)
    expected = mean + np.array([gust.at(t) for t in log.t])
    assert_allclose(log.wind, expected, rtol=0, atol=1e-15)
    assert np.max(np.abs(log.wind[:, 0])) == pytest.approx(2.0, abs=1e-3)  # peak, blowing south
    assert_allclose(log.est_wind, np.tile(mean, (len(log.est_t), 1)), rtol=0, atol=0)
    # the air mass moved the vehicle about a T / 2 = 4 m downwind (south)
    shift = log.x[-1, :2] - calm.x[-1, :2]
    assert -5.0 < shift[0] < -3.0, shift
    assert abs(shift[1]) < 0.5, shift


def test_gust_is_not_in_the_plan() -> None:
    from mpc_parafoil.flight.drop import DropScenario, run_drop

    s = DropScenario(release_height=30.0, release_distance=65.0, replan=False)
    gust = Gust(start=2.0, length_s=3.0, speed=3.0, from_deg=90.0)
    result = run_drop(s, "pp", faults=[gust])
    plain = run_drop(s, "pp")
    assert_allclose(result.plan.wind, plain.plan.wind, rtol=0, atol=0)
    n = min(len(result.log.t), len(plain.log.t))
    assert_allclose(result.log.wind[:n] - plain.log.wind[:n],
                    np.array([gust.at(ti) for ti in result.log.t[:n]]), rtol=0, atol=1e-12)
    assert_allclose(result.log.est_wind[:10], plain.log.est_wind[:10], rtol=0, atol=0)
    assert result.metrics["miss_distance_m"] != plain.metrics["miss_distance_m"]


# ---------------------------------------------------------------------------- vehicle
def test_wrong_mass_scales_mass_inertia_and_the_sink_rate(rigid6: ParafoilModel,
                                                          glide: TrimPoint,
                                                          x0: np.ndarray) -> None:
    f = 1.3
    heavy = WrongMass(f).apply(rigid6)
    v, n = heavy.vehicle, rigid6.vehicle
    assert v.mass.mass == pytest.approx(f * n.mass.mass)
    assert_allclose(v.mass.inertia_matrix, f * n.mass.inertia_matrix, rtol=1e-15)
    assert n.joint is not None and v.joint is not None
    assert v.joint.canopy_mass == pytest.approx(f * n.joint.canopy_mass)
    assert v.joint.stiffness == n.joint.stiffness and v.canopy == n.canopy
    tp = trim(heavy, 0.5)
    assert tp.alpha == pytest.approx(glide.alpha, abs=1e-9)  # moment balance: no mass in it
    assert tp.sink_rate / glide.sink_rate == pytest.approx(math.sqrt(f), rel=1e-6)
    # in the loop: the plant sinks faster, the design model is untouched
    log = fly(rigid6, _Scripted(), x0, t_max=10.0, faults=[WrongMass(f)])
    assert log.meta["plant_vehicle"] == "warg-2006*mass1.3"
    assert log.meta["vehicle"] == "warg-2006"
    late = log.t > 7.0
    sink = -np.diff(log.x[:, 2]) / np.diff(log.t)
    assert np.mean(sink[late[1:]]) / glide.sink_rate == pytest.approx(math.sqrt(f), rel=0.02)
    two_body = WrongMass(f).apply(build_model(n, "ninedof"))
    assert two_body.nx == 18 and two_body.vehicle.mass.mass == pytest.approx(f * 4.0)


# ---------------------------------------------------------------------------- validation
@pytest.mark.parametrize(("make", "error", "match"), [
    (lambda: StuckActuator("middle", 1.0), VehicleError,
     r"StuckActuator.channel: expected one of \['delta_s', 'delta_a', 'left', 'right'\], "
     r"got 'middle'"),
    (lambda: StuckActuator("delta_s", -1.0), VehicleError,
     r"StuckActuator.t0: expected a finite time >= 0 s, got -1.0"),
    (lambda: StuckActuator("delta_a", 1.0, 1.5), VehicleError,
     r"StuckActuator.deflection: expected a deflection in \[-1, 1\] for channel 'delta_a'"),
    (lambda: StuckActuator("left", 1.0, -0.2), VehicleError,
     r"StuckActuator.deflection: expected a deflection in \[0, 1\] for channel 'left'"),
    (lambda: SlowActuator(0.5), VehicleError,
     r"SlowActuator.factor: expected a finite factor >= 1 \(slower than modelled\), got 0.5"),
    (lambda: SlowActuator(math.nan), VehicleError, r"SlowActuator.factor: expected"),
    (lambda: GPSDropout(1.0, 0.0), SensorError,
     r"GPSDropout.duration: expected a duration > 0 s \(inf: to the end\), got 0.0"),
    (lambda: GPSDropout(math.inf, 1.0), SensorError, r"GPSDropout.t0: expected a finite time"),
    (lambda: GPSSpikes(0.0, 1.0), SensorError, r"GPSSpikes.size: expected a finite size > 0 m"),
    (lambda: GPSSpikes(5.0, -1.0), SensorError, r"GPSSpikes.rate_hz: expected a finite rate"),
    (lambda: GPSSpikes(5.0, 1.0, seed=-3), SensorError,
     r"GPSSpikes.seed: expected an int >= 0 or None, got -3"),
    (lambda: GPSSpikes(5.0, 1.0, t_start=10.0, t_end=5.0), SensorError,
     r"GPSSpikes.t_end: expected a time > t_start = 10 s"),
    (lambda: AHRSBias(1.0, (0.0, 0.0)), SensorError,  # type: ignore[arg-type]
     r"AHRSBias.bias_deg: expected 3 finite angles"),
    (lambda: AHRSBias(1.0, (0.0, 0.0, 120.0)), SensorError, r"within \+-90 deg, got"),
    (lambda: Gust(0.0, 0.0, 3.0, 270.0), WindError,
     r"Gust.length_s: expected a finite duration > 0 s, got 0.0"),
    (lambda: Gust(0.0, 2.0, -1.0, 270.0), WindError, r"Gust.speed: expected a finite speed"),
    (lambda: Gust(0.0, 2.0, 3.0, 400.0), WindError,
     r"Gust.from_deg: expected a direction in \[0, 360\] deg, got 400.0"),
    (lambda: WrongMass(0.0), VehicleError, r"WrongMass.factor: expected a mass ratio in "
                                           r"\(0, 10\], got 0.0"),
    (lambda: WrongMass(True), VehicleError, r"WrongMass.factor: expected .* got True"),
    (lambda: FaultInjector(["gust"], 10.0), SimulationError,  # type: ignore[list-item]
     r"faults\[0\]: expected a fault of mpc_parafoil.world.faults .* got str"),
    (lambda: FaultInjector([GPSSpikes(5.0, 1.0)], 10.0), SensorError,
     r"GPSSpikes.seed: expected a seed to draw the spikes from"),
], ids=["channel", "t0", "deflection-da", "deflection-side", "slow-below-1", "slow-nan",
        "dropout-duration", "dropout-t0", "spike-size", "spike-rate", "spike-seed",
        "spike-window", "bias-length", "bias-range", "gust-length", "gust-speed",
        "gust-direction", "mass-zero", "mass-bool", "not-a-fault", "unseeded-spikes"])
def test_bad_fault_definitions_name_the_field(make: Any, error: type, match: str) -> None:
    with pytest.raises(error, match=match) as info:
        make()
    assert isinstance(info.value, ValueError | RuntimeError)


def test_kinds_descriptions_and_derived_spike_seeds() -> None:
    assert sorted(FAULT_KINDS) == ["ahrs_bias", "gps_dropout", "gps_spikes", "gust",
                                   "slow_actuator", "stuck_actuator", "wrong_mass"]
    assert describe([]) == "none"
    assert describe([GPSDropout(12.0, 8.0), WrongMass(1.3)]) == \
        "gps_dropout(t0=12, duration=8) + wrong_mass(factor=1.3)"
    a, b = with_seed([GPSSpikes(5.0, 1.0), GPSDropout(1.0, 1.0)], 11)
    assert isinstance(a, GPSSpikes) and a.seed is not None and b == GPSDropout(1.0, 1.0)
    assert with_seed([GPSSpikes(5.0, 1.0)], 11)[0] == a  # the same drop seed, the same spikes
    assert with_seed([GPSSpikes(5.0, 1.0)], 12)[0] != a
    assert with_seed([GPSSpikes(5.0, 1.0, seed=4)], 11)[0].seed == 4  # type: ignore[union-attr]


# ---------------------------------------------------------------------------- studies
TINY = """
[study]
name = "tiny_faults"
seed = 7
n = 1

[scenario]
release_height = 30.0
release_distance = 65.0
dispersion = 2.0

[[controllers]]
label = "mpc"
kind = "lmpc"
settings = { dt = 0.5, horizon = 6 }

[grid]
fault = ["none", "stuck", "gust"]

[sample]
wind_from_rel_deg = [-90.0, 90.0]

[[faults]]
label = "stuck"
kind = "stuck_actuator"
channel = "delta_a"
t0 = 2.0
deflection = 0.4

[[faults]]
label = "gust"
kind = "gust"
start = 3.0
length_s = 3.0
speed = 3.0
from_deg = 90.0
"""


def _write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(("old", "new", "match"), [
    ('kind = "gust"', 'kind = "explode"',
     r"faults\[1\].kind: expected one of \['ahrs_bias', .*'wrong_mass'\], got 'explode'"),
    ("t0 = 2.0\n", "t_zero = 2.0\n", r"\[faults\[0\]\] unknown key 't_zero': expected one of"),
    ("length_s = 3.0\n", "", r"faults\[1\].length_s: expected a value \(a field of Gust "
                             r"without default\), got none"),
    ("t0 = 2.0\n", "t0 = -2.0\n",
     r"faults\[0\] \(stuck\): StuckActuator.t0: expected a finite time >= 0 s, got -2.0"),
    ("t0 = 2.0\n", 't0 = "soon"\n', r"faults\[0\].t0: expected a finite number, got 'soon'"),
    ('label = "gust"', 'label = "none"', r"faults\[1\].label: expected a label used once "
                                         r"and not 'none'"),
    ('label = "gust"', 'label = "stuck"', r"faults\[1\].label: expected a label used once"),
    ('fault = ["none", "stuck", "gust"]', 'fault = ["none", "stuk"]',
     r"\[grid\] fault: expected one of \['none', 'stuck', 'gust'\] \(the \[\[faults\]\] "
     r"labels\), got 'stuk'"),
    ('fault = ["none", "stuck", "gust"]\n', "wind_speed = [0.0]\n",
     r"\[\[faults\]\]: expected the fault key in \[grid\] or \[scenario\]"),
    ('[sample]\n', '[sample]\nfault = ["none", "gust"]\n',
     r"\[sample\] fault: expected it in \[scenario\] or \[grid\]"),
    ('[grid]\nfault = ["none", "stuck", "gust"]\n', '[grid]\n',
     r"\[\[faults\]\]: expected the fault key"),
], ids=["kind", "unknown-key", "missing-field", "bad-value", "wrong-type", "reserved-label",
        "duplicate-label", "unknown-label", "unused", "in-sample", "empty-grid"])
def test_bad_study_faults_name_file_and_key(tmp_path: Path, old: str, new: str,
                                            match: str) -> None:
    assert old in TINY
    path = _write(tmp_path, TINY.replace(old, new, 1), "bad.toml")
    with pytest.raises(StudyError, match=match) as info:
        load_study(path)
    assert str(info.value).startswith(f"{path}: ")


def test_faults_fly_the_seeds_of_the_baseline(tmp_path: Path) -> None:
    text = TINY.replace('fault = ["none", "stuck", "gust"]',
                        'wind_speed = [0.0, 3.66]\nfault = ["none", "stuck", "gust"]')
    study = load_study(_write(tmp_path, text.replace("n = 1", "n = 3")))
    tasks = study_tasks(study)
    assert len(tasks) == 2 * 3 * 3
    by_key = {(dict(t.values)["wind_speed"], t.fault, t.replicate): t for t in tasks}
    for (wind, fault, rep), t in by_key.items():
        base = by_key[(wind, "none", rep)]
        assert (t.seed, t.scenario) == (base.seed, base.scenario), (wind, fault, rep)
        assert t.faults == study.fault_of(fault)
    assert len({t.seed for t in tasks}) == 2 * 3  # the wind still changes the world
    plain = load_study(STUDIES / "crosswind.toml")
    assert "fault" not in input_columns(plain) and "faults" not in plain.to_dict()
    assert {t.fault for t in study_tasks(plain.with_n(1))} == {None}


def test_shipped_faults_study() -> None:
    study = load_study(STUDIES / "faults.toml")
    assert study.labels == ("lmpc", "pp") and study.n_cells == 8
    assert {f.faults[0].kind for f in study.faults} == set(FAULT_KINDS)
    tasks = study_tasks(study)
    per_fault = len(tasks) // 8
    for k in range(1, 8):
        for a, b in zip(tasks[:per_fault], tasks[k * per_fault:(k + 1) * per_fault],
                        strict=True):
            assert (a.fault, a.label, a.seed, a.scenario) == ("none", b.label, b.seed,
                                                               b.scenario)
            assert b.faults and b.fault != "none"
    assert all(t.scenario is not None and t.scenario.sensors == "realistic" for t in tasks)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> StudyResult:
    path = tmp_path_factory.mktemp("faults") / "tiny.toml"
    path.write_text(TINY, encoding="utf-8")
    return run_study(path, path.parent / "out", figures=False, command="test tiny faults")


def test_tiny_faults_study_runs_and_records_the_fault(tiny: StudyResult) -> None:
    rows = tiny.rows
    assert [(r["index"], r["fault"], r["status"]) for r in rows] == [
        (0, "none", "ok"), (1, "stuck", "ok"), (2, "gust", "ok")]
    assert len({r["seed"] for r in rows}) == 1
    assert len({r["wind_from_rel_deg"] for r in rows}) == 1
    miss = [r["miss_distance_m"] for r in rows]
    assert miss[1] > miss[0] + 5.0  # a brake stuck in a right turn from 2 s misses by far
    assert miss[2] != miss[0]
    with (tiny.out / "drops.csv").open(encoding="utf-8", newline="") as fh:
        reader = csv.DictReader(fh)
        header = list(reader.fieldnames or [])
        table = list(reader)
    assert header[header.index("plant") + 1:header.index("plant") + 3] == ["fault",
                                                                           "fault_spec"]
    assert [r["fault_spec"] for r in table] == [
        "none", "stuck_actuator(channel=delta_a, t0=2, deflection=0.4)",
        "gust(start=3, length_s=3, speed=3, from_deg=90, up=0)"]
    comparisons = tiny.summary["fault_comparisons"]
    assert [(c["fault"], c["controller"], c["pairs"], c["baseline_cell"]) for c in
            comparisons] == [("stuck", "mpc", 1, 0), ("gust", "mpc", 1, 0)]
    assert comparisons[0]["cep50_difference_m"] == pytest.approx(miss[1] - miss[0])
    assert comparisons[0]["verdict"] == "no clear difference"  # one pair says nothing
    report = (tiny.out / "report.md").read_text(encoding="utf-8")
    assert "## Faults against the fault-free baseline" in report
    assert set(tiny.summary["by_factor"]["fault"]) == {"none", "stuck", "gust"}
