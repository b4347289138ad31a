"""Extended Kalman filter: consistency (NEES), delayed-measurement replay, dropouts, wind."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import scipy.stats

from mpc_parafoil import SensorError, trim
from mpc_parafoil.frames import dcm_body_from_ned
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.world.navigation import (
    ExtendedKalmanFilter,
    NavConfig,
    PerfectNavigation,
)

SIGMA = {
    "gps_position": np.array([2.0, 2.0, 3.0]),
    "gps_velocity": np.array([0.1, 0.1, 0.2]),
    "ahrs_attitude": np.deg2rad([0.1, 0.1, 0.5]),
    "ahrs_rates": np.full(3, np.deg2rad(0.1)),
    "baro_altitude": np.array([0.5]),
}


@dataclass(frozen=True)
class Meas:
    """The fields of sensors.Measurement the filter reads."""

    kind: str
    t_valid: float
    t_available: float
    value: np.ndarray
    sigma: np.ndarray


def _observe(kind: str, s: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    x = s[:12]
    if kind == "gps_position":
        y = x[:3]
    elif kind == "gps_velocity":
        y = (np.asarray(dcm_body_from_ned(*x[3:6])).T @ x[6:9]) * np.array([1, 1, -1])
    elif kind == "ahrs_attitude":
        y = x[3:6]
    elif kind == "ahrs_rates":
        y = x[9:12] + s[14:17]
    else:
        y = x[2:3]
    return y + rng.normal(size=y.shape) * SIGMA[kind]


def _flight(model: ParafoilModel, seed: int, t_end: float, *, delay: float = 0.5,
            dropout: tuple[float, float] | None = None, filters: int = 1,
            delays: tuple[float, ...] | None = None):
    """Truth from the filter's own discrete model with its process noise (consistency test).

    With ``delays``, one filter per delay sees the same GPS fixes delivered that late.
    """
    delays = delays or (delay,) * filters
    cfg = NavConfig()
    rng = np.random.default_rng(seed)
    tp = trim(model, 0.0, 0.2)
    x0 = tp.x + np.r_[0, 0, 300.0, np.zeros(9)]
    ekfs = [ExtendedKalmanFilter(model, x0, cfg) for _ in delays]
    s = np.concatenate([x0, [2.0, -1.0], np.zeros(3)])
    s = s + rng.multivariate_normal(np.zeros(17), cfg.initial_covariance())
    lq = np.linalg.cholesky(cfg.process_noise())
    u = np.array([0.0, 0.2])
    pending: list[list[tuple[float, Meas]]] = [[] for _ in delays]
    out = []
    for k in range(1, round(t_end / cfg.dt) + 1):
        t = k * cfg.dt
        s = np.asarray(ekfs[0]._predict(s, u)[0]).ravel() + lq @ rng.normal(size=17)
        now = [Meas(kd, t, t, _observe(kd, s, rng), SIGMA[kd])
               for kd in ("ahrs_attitude", "ahrs_rates")]
        if k % 2 == 0:
            now.append(Meas("baro_altitude", t, t, _observe("baro_altitude", s, rng),
                            SIGMA["baro_altitude"]))
        gps_ok = dropout is None or not dropout[0] <= t < dropout[1]
        if k % 4 == 0 and gps_ok:
            for kd in ("gps_position", "gps_velocity"):
                y = _observe(kd, s, rng)
                for queue, d in zip(pending, delays, strict=True):
                    queue.append((t + d, Meas(kd, t, t + d, y, SIGMA[kd])))
        ests = []
        for i, f in enumerate(ekfs):
            ready = [m for ta, m in pending[i] if ta <= t + 1e-9]
            pending[i] = [(ta, m) for ta, m in pending[i] if ta > t + 1e-9]
            ests.append(f.step(t, u, now + ready))
        out.append((t, s.copy(), ests, ekfs[0]))
    return out


def _last_filter(flight) -> ExtendedKalmanFilter:
    return flight[-1][3]


def test_nees_stays_inside_chi_square_bounds(rigid6: ParafoilModel) -> None:
    runs = 8
    flights = [_flight(rigid6, seed, 15.0) for seed in range(runs)]
    nees = np.array([[e[0].nees(s[:12], np.r_[s[12:14], 0.0], s[14:]) for _, s, e, _ in f]
                     for f in flights])
    avg = nees.mean(axis=0)
    lo, hi = scipy.stats.chi2.ppf([0.005, 0.995], runs * 17) / runs  # 99 % two-sided
    inside = np.mean((avg > lo) & (avg < hi))
    assert inside >= 0.9, f"average NEES inside [{lo:.1f}, {hi:.1f}] at {inside:.1%} of steps"
    assert lo < avg.mean() < hi


def test_delayed_gps_replay_equals_a_filter_without_delay(rigid6: ParafoilModel) -> None:
    """Buffer and replay is exact: once a fix has arrived, the rebuilt posterior at its time is
    the posterior of a filter that got the same fix without delay."""
    flight = _flight(rigid6, 3, 6.0, delays=(0.5, 0.0))
    prompt = {round(t / 0.05): e[1] for t, _, e, _ in flight}
    # the delayed filter's buffer holds posteriors rebuilt with every fix valid until t - 0.5
    delayed_filter_records = [r for r in _last_filter(flight)._history]
    checked = 0
    for rec in delayed_filter_records:
        k = round(rec.t / 0.05)
        if rec.t <= flight[-1][0] - 0.5 + 1e-9 and k in prompt:
            np.testing.assert_allclose(rec.s, np.concatenate([
                prompt[k].x, prompt[k].wind[:2], prompt[k].gyro_bias]), rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(rec.P, prompt[k].covariance, rtol=1e-7, atol=1e-12)
            checked += 1
    assert checked >= 10
    # fixes valid at 5.6, 5.8 and 6.0 s have not arrived yet (position and velocity each)
    assert flight[-1][2][0].gps_fused == flight[-1][2][1].gps_fused - 3 * 2


def test_gps_dropout_dead_reckons_with_growing_covariance(rigid6: ParafoilModel) -> None:
    flight = _flight(rigid6, 5, 20.0, delay=0.5, dropout=(6.0, 14.0))
    t = np.array([f[0] for f in flight])
    sig_n = np.array([f[2][0].std[0] for f in flight])
    err_n = np.array([f[2][0].x[0] - f[1][0] for f in flight])
    blind = (t > 6.6) & (t < 14.5)  # GPS valid before 6 s arrives until 6.5 s
    grow = np.diff(sig_n[blind])
    # attitude and barometer updates may take a little off between samples, never over 0.5 s
    assert np.mean(grow > 0) > 0.9, "position sigma must grow without GPS"
    t_b, s_b = t[blind], sig_n[blind]
    half = [s_b[t_b <= t0].max() for t0 in np.arange(7.0, 14.5, 0.5)]
    assert np.all(np.diff(half) > 0), "position sigma must grow without GPS, over 0.5 s"
    assert sig_n[blind][-1] > 2.0 * sig_n[blind][0]
    assert sig_n[t > 19.0].max() < 0.5 * sig_n[blind].max(), "and shrink again after"
    assert np.all(np.abs(err_n) < 4.0 * sig_n), "errors stay inside 4 sigma"


def test_wind_estimate_converges(rigid6: ParafoilModel) -> None:
    flight = _flight(rigid6, 9, 30.0)
    _, s, e, _ = flight[-1]
    est = e[0]
    err = est.wind[:2] - s[12:14]
    assert np.all(np.abs(err) < 3.0 * est.std[12:14])
    assert np.all(est.std[12:14] < 0.3), f"wind sigma {est.std[12:14]} m/s after 30 s"


def test_perfect_navigation_returns_the_truth() -> None:
    nav = PerfectNavigation()
    x = np.arange(12.0)
    est = nav.step(0.1, (0.0, 0.0), [], truth=(x, np.array([1.0, 2.0, 0.0])))
    np.testing.assert_array_equal(est.x, x)
    np.testing.assert_array_equal(est.wind, [1.0, 2.0, 0.0])
    with pytest.raises(SensorError, match="expected truth"):
        nav.step(0.2, (0.0, 0.0), [])


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"dt": 0.0}, r"NavConfig.dt: expected a positive finite number"),
    ({"accel_noise": -1.0}, r"NavConfig.accel_noise: expected a positive"),
    ({"sigma0_wind": float("nan")}, r"NavConfig.sigma0_wind: expected a positive"),
    ({"gate_probability": 1.0}, r"NavConfig.gate_probability: expected a value in"),
], ids=["dt-zero", "accel-negative", "wind-nan", "gate-one"])
def test_config_validation(kwargs: dict, match: str) -> None:
    with pytest.raises(SensorError, match=match):
        NavConfig(**kwargs)


def test_step_validation(rigid6: ParafoilModel) -> None:
    ekf = ExtendedKalmanFilter(rigid6, trim(rigid6, 0.0).x)
    with pytest.raises(SensorError, match=r"t: expected 0.050000 s"):
        ekf.step(0.2, (0.0, 0.0), [])
    with pytest.raises(SensorError, match=r"u: expected 2 finite values"):
        ekf.step(0.05, (np.nan, 0.0), [])
    bad = Meas("lidar", 0.05, 0.05, np.zeros(1), np.ones(1))
    with pytest.raises(SensorError, match=r"measurement kind: expected one of"):
        ekf.step(0.05, (0.0, 0.0), [bad])
    with pytest.raises(SensorError, match=r"x0: expected 12 finite values"):
        ExtendedKalmanFilter(rigid6, np.zeros(5))


def test_wind_estimate_converges_with_the_sensor_suite_on_the_plant(
    rigid6: ParafoilModel,
) -> None:
    """Realistic loop: rigid6 plant at 10 ms, default sensors (GPS 0.5 s late), EKF at 50 ms,
    a steady 3 m/s wind from the west while turning."""
    from mpc_parafoil.simulation.simulate import Simulator
    from mpc_parafoil.world.sensors import SensorSuite

    wind = np.array([0.0, 3.0, 0.0])  # from 270 deg: blowing east
    tp = trim(rigid6, 0.0, 0.3)
    x = tp.x + np.r_[0.0, 0.0, 400.0, np.zeros(9)]
    plant = Simulator(rigid6, dt=0.01)
    suite = SensorSuite.default(seed=4)
    ekf = ExtendedKalmanFilter(rigid6, x, NavConfig())  # no wind knowledge at release
    u = tp.u
    inbox: list = []
    errors = []
    for k in range(1, 4001):  # 40 s
        x = plant.step(x, u, wind)
        t = k * 0.01
        inbox += suite.sample(t, x)
        if k % 5 == 0:
            est = ekf.step(t, u, inbox)
            inbox = []
            errors.append(est.wind[:2] - wind[:2])
    err = np.array(errors)
    assert np.all(np.abs(err[-100:]) < 0.25), f"wind error over the last 5 s: {err[-1]}"
    assert np.all(np.abs(est.x[:3] - x[:3]) < 3.0 * est.std[:3] + 1.0)
    assert est.gps_fused > 300 and est.gps_rejected == 0
