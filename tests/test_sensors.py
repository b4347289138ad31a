"""Sensors: noise statistics, schedules, latency, dropouts, gyro bias walk, determinism, validation.

Statistical tolerances are 4 standard errors of the estimate (each test uses a fixed seed, so the
numbers are reproducible; the bound says how far off a correct implementation could plausibly land):

* sample mean of N draws with std sigma: ``|mean| <= 4 sigma / sqrt(N)``;
* sample std: ``|s / sigma - 1| <= 4 / sqrt(2 N)``;
* sample variance: ``|s^2 / var - 1| <= 4 sqrt(2 / N)``.
"""

from __future__ import annotations

import inspect
import math
import re
from collections import Counter
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from mpc_parafoil.errors import SensorError
from mpc_parafoil.world import sensors
from mpc_parafoil.world.sensors import (
    AHRS,
    GPS,
    MEASUREMENT_KINDS,
    AHRSConfig,
    Baro,
    BaroConfig,
    GPSConfig,
    Measurement,
    SensorSuite,
    measurement_model,
    wrap_angle,
)

DEG = math.pi / 180.0
N_SIGMA = 4.0  # statistical bounds are N_SIGMA standard errors
EXACT = 1e-12  # deterministic floating-point comparisons


def truth(t: float) -> np.ndarray:
    """A smooth, turning flight: heading passes through +-pi at t ~ 10.5 s."""
    return np.array([
        5.0 * t, 2.0 * t, 500.0 - 1.5 * t,
        0.1 * math.sin(t), -0.05 + 0.01 * math.cos(t), 0.3 * t,
        7.0, 0.2, 2.0,
        0.01, 0.02, 0.3,
    ])


def run(suite: SensorSuite, t_final: float, dt: float, state=truth) -> list[tuple[float, object]]:
    """(call time, measurement) for calls at ``i * dt`` with ``i * dt < t_final``."""
    out = []
    for i in range(round(t_final / dt)):
        t = i * dt
        out.extend((t, m) for m in suite.sample(t, state(t)))
    return out


# --------------------------------------------------------------------------- measurement model
@pytest.mark.parametrize(
    ("euler", "body_velocity", "neu_velocity"),
    [
        ((0.0, 0.0, 0.0), (7.0, 0.0, 2.0), (7.0, 0.0, -2.0)),
        ((0.0, 0.0, math.pi / 2), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
        ((0.0, 0.0, math.pi / 2), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0)),
        ((0.0, math.pi / 2, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
        ((math.pi / 2, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0)),
        ((math.pi / 2, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0)),
    ],
    ids=["level-north", "heading-east-fwd", "heading-east-stbd", "nose-up",
         "right-roll-stbd-is-down", "right-roll-z-is-west"],
)
def test_gps_velocity_is_the_body_velocity_rotated_to_neu(euler, body_velocity,
                                                         neu_velocity) -> None:
    x = np.zeros(12)
    x[3:6], x[6:9] = euler, body_velocity
    np.testing.assert_allclose(measurement_model("gps_velocity", x), neu_velocity, atol=EXACT,
                               err_msg=f"euler={euler}")


@pytest.mark.parametrize("kind", MEASUREMENT_KINDS, ids=MEASUREMENT_KINDS)
def test_measurement_model_symbolic_matches_numeric(kind: str) -> None:
    xs = ca.SX.sym("x", 12)
    f = ca.Function("h", [xs], [measurement_model(kind, xs)])
    x = truth(3.7)
    np.testing.assert_allclose(np.asarray(f(x)).ravel(), measurement_model(kind, x), atol=EXACT)


# --------------------------------------------------------------------------- noise statistics
N_STATS = 4000
STATS_DT = 1e-3
STATS_BARO_BIAS = 1.5  # m, to check the bias is applied


def _still(t: float) -> np.ndarray:
    x = truth(0.0)
    x[5] = 3.1  # heading 2.4 deg short of pi: noisy headings wrap
    return x


@pytest.fixture(scope="module")
def noise_samples() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """kind -> (noise samples (N, n), claimed sigma (n,)) from 1 kHz sensors on a fixed state."""
    fast = 1.0 / STATS_DT
    suite = SensorSuite.from_configs(
        GPSConfig(rate_hz=fast), AHRSConfig(rate_hz=fast, gyro_bias_random_walk=0.05 * DEG),
        BaroConfig(rate_hz=fast, bias=STATS_BARO_BIAS), seed=20240611)
    samples: dict[str, list[np.ndarray]] = {k: [] for k in MEASUREMENT_KINDS}
    sigmas: dict[str, np.ndarray] = {}
    x = _still(0.0)
    for i in range(N_STATS + 600):
        for m in suite.sample(i * STATS_DT, x):
            err = m.value - measurement_model(m.kind, x)
            if m.kind == "ahrs_attitude":
                assert -math.pi <= m.value[2] < math.pi, m.value
                err[2] = wrap_angle(err[2])
            elif m.kind == "ahrs_rates":
                err = err - suite.truth_bias()  # zero latency: the bias of this very sample
            elif m.kind == "baro_altitude":
                err = err - STATS_BARO_BIAS
            samples[m.kind].append(err)
            sigmas[m.kind] = m.sigma
    return {k: (np.array(v[:N_STATS]), sigmas[k]) for k, v in samples.items()}


STATS_CASES = [
    ("gps_position", (2.0, 2.0, 3.0)),
    ("gps_velocity", (0.1, 0.1, 0.2)),
    ("ahrs_attitude", (0.1 * DEG, 0.1 * DEG, 0.5 * DEG)),
    ("ahrs_rates", (0.1 * DEG, 0.1 * DEG, 0.1 * DEG)),
    ("baro_altitude", (0.5,)),
]


@pytest.mark.parametrize(("kind", "sigma"), STATS_CASES, ids=[c[0] for c in STATS_CASES])
def test_noise_has_zero_mean_and_the_claimed_std(noise_samples, kind: str, sigma) -> None:
    err, claimed = noise_samples[kind]
    assert err.shape == (N_STATS, len(sigma))
    np.testing.assert_allclose(claimed, sigma, rtol=EXACT, err_msg=f"{kind}: claimed sigma")
    mean, std = err.mean(axis=0), err.std(axis=0, ddof=1)
    bound = N_SIGMA * np.asarray(sigma) / math.sqrt(N_STATS)
    assert np.all(np.abs(mean) <= bound), f"{kind}: mean {mean} beyond +-{bound}"
    np.testing.assert_allclose(std / np.asarray(sigma), 1.0, atol=N_SIGMA / math.sqrt(2 * N_STATS),
                               err_msg=f"{kind}: std {std} vs sigma {sigma}")


def test_noise_is_uncorrelated_between_axes_and_samples(noise_samples) -> None:
    err, sigma = noise_samples["gps_position"]
    z = err / sigma
    bound = N_SIGMA / math.sqrt(N_STATS)
    corr = np.corrcoef(z.T)
    assert np.all(np.abs(corr[np.triu_indices(3, 1)]) <= bound), corr
    lag1 = [np.corrcoef(z[:-1, i], z[1:, i])[0, 1] for i in range(3)]
    assert np.all(np.abs(lag1) <= bound), lag1


# --------------------------------------------------------------------------- timing
@pytest.mark.parametrize("dt", [0.01, 0.003, 0.001], ids=["dt10ms", "dt3ms", "dt1ms"])
def test_rates_are_honoured_over_10_s(dt: float) -> None:
    suite = SensorSuite.default(seed=3)
    got = run(suite, 10.0, dt)
    count = Counter(m.kind for _, m in got)
    assert suite.gps is not None
    pending = Counter(m.kind for m in suite.gps.pending)
    # GPS samples taken at 0, 0.2, ..., 9.8 s: those after 9.5 s are still in the 0.5 s queue
    expected = {"ahrs_attitude": 200, "ahrs_rates": 200, "baro_altitude": 100,
                "gps_position": 48, "gps_velocity": 48}
    assert dict(count) == expected
    assert dict(pending) == {"gps_position": 2, "gps_velocity": 2}
    for kind, rate in (("ahrs_rates", 20.0), ("baro_altitude", 10.0), ("gps_position", 5.0)):
        t_valid = np.array([m.t_valid for _, m in got if m.kind == kind])
        k = np.arange(t_valid.size)
        # each sample is taken at the first call at or after its slot k / rate
        assert np.all(t_valid >= k / rate - 1e-9) and np.all(t_valid < k / rate + dt), kind


def test_a_step_longer_than_the_period_takes_one_sample_per_call() -> None:
    suite = SensorSuite.from_configs(ahrs=AHRSConfig(rate_hz=20.0), seed=0)
    got = run(suite, 1.0, 0.125)  # 8 calls, 20 slots
    assert [m.t_valid for _, m in got if m.kind == "ahrs_rates"] == [i * 0.125 for i in range(8)]


@pytest.mark.parametrize("latency", [0.0, 0.5, 1.234], ids=["zero", "seed-0.5s", "odd"])
def test_gps_delivers_the_truth_at_t_minus_latency_exactly_when_perfect(latency: float) -> None:
    dt = 0.01
    suite = SensorSuite.from_configs(GPSConfig(latency=latency), seed=5, perfect=True)
    got = run(suite, 6.0, dt)
    assert len(got) >= 2 * 20
    for t, m in got:
        assert m.t_available == m.t_valid + latency
        assert -1e-9 <= t - m.t_available < dt, (t, m.t_available)  # first call at or after
        assert round(m.t_valid / dt) * dt == m.t_valid  # t_valid is a call time
        np.testing.assert_array_equal(m.value, measurement_model(m.kind, truth(m.t_valid)),
                                      err_msg=f"{m.kind} at t_valid={m.t_valid}")


def test_noisy_gps_position_is_the_delayed_truth_plus_noise() -> None:
    """Against the truth at t - 0.5 s the error is noise; against the truth at t it is biased."""
    got = [(t, m) for t, m in run(SensorSuite.default(seed=8), 60.0, 0.05)
           if m.kind == "gps_position"]
    delayed = np.array([m.value - truth(t - 0.5)[:3] for t, m in got])
    current = np.array([m.value - truth(t)[:3] for t, m in got])
    bound = N_SIGMA * np.array([2.0, 2.0, 3.0]) / math.sqrt(len(got))
    assert np.all(np.abs(delayed.mean(axis=0)) <= bound), delayed.mean(axis=0)
    # truth moves 2.5 m north in 0.5 s: that offset must show against the current truth
    assert current.mean(axis=0)[0] == pytest.approx(-2.5, abs=bound[0])


def test_perfect_ahrs_and_baro_are_exact_and_heading_is_wrapped() -> None:
    suite = SensorSuite.default(seed=5, perfect=True)
    got = run(suite, 15.0, 0.05)
    wrapped = 0
    for _, m in got:
        x = truth(m.t_valid)
        if m.kind == "ahrs_attitude":
            np.testing.assert_array_equal(m.value[:2], x[3:5])
            assert m.value[2] == pytest.approx(wrap_angle(x[5]), abs=EXACT)
            assert -math.pi <= m.value[2] < math.pi
            wrapped += x[5] >= math.pi
        elif m.kind == "ahrs_rates":
            np.testing.assert_array_equal(m.value, x[9:12])
        elif m.kind == "baro_altitude":
            np.testing.assert_array_equal(m.value, [x[2]])
    assert wrapped > 50  # the test flight's heading did pass pi
    np.testing.assert_array_equal(suite.truth_bias(), np.zeros(3))


def test_dropouts_remove_gps_samples_by_t_valid() -> None:
    windows = ((2.0, 4.0), (6.0, 6.5))
    suite = SensorSuite.from_configs(GPSConfig(dropouts=windows), AHRSConfig(), seed=9)
    got = run(suite, 10.0, 0.01)
    t_gps = sorted({round(m.t_valid, 6) for _, m in got if m.kind.startswith("gps")})
    for a, b in windows:
        assert not [t for t in t_gps if a <= t < b], (a, b)
    expected = [round(0.2 * k, 6) for k in range(48)
                if not any(a <= round(0.2 * k, 6) < b for a, b in windows)]
    assert t_gps == expected  # 1.8 s (delivered at 2.3 s, inside the window), 4.0 s, 6.6 s kept
    assert sum(m.kind == "ahrs_rates" for _, m in got) == 200  # other sensors unaffected


# --------------------------------------------------------------------------- gyro bias
BIAS_SEEDS = 1500
BIAS_TIMES = (0.0, 1.0, 2.0, 4.0, 8.0)


@pytest.mark.parametrize("sigma0", [0.0, 0.01], ids=["no-initial-bias", "initial-bias"])
def test_gyro_bias_variance_grows_linearly_in_time(sigma0: float) -> None:
    q = 0.02  # rad/s/sqrt(s)
    cfg = AHRSConfig(gyro_bias_sigma0=sigma0, gyro_bias_random_walk=q)
    bias = np.empty((BIAS_SEEDS, len(BIAS_TIMES), 3))
    for seed in range(BIAS_SEEDS):
        suite = SensorSuite.from_configs(ahrs=cfg, seed=seed)
        for j, t in enumerate(BIAS_TIMES):
            suite.sample(t, truth(t))
            bias[seed, j] = suite.truth_bias()
    n = BIAS_SEEDS * 3
    var = (bias**2).mean(axis=(0, 2))  # pooled over seeds and axes; zero mean: E b^2 = Var b
    expected = sigma0**2 + q**2 * np.array(BIAS_TIMES)
    tol = N_SIGMA * math.sqrt(2.0 / n)
    if sigma0 == 0.0:
        assert var[0] == 0.0
        np.testing.assert_allclose(var[1:] / expected[1:], 1.0, atol=tol, err_msg="Var b(t)")
    else:
        np.testing.assert_allclose(var / expected, 1.0, atol=tol, err_msg="Var b(t)")
    # independent increments: Var of the increment over [4, 8] s is q^2 * 4, uncorrelated with b(4)
    inc = (bias[:, 4] - bias[:, 3]).ravel()
    assert np.var(inc) / (q**2 * 4.0) == pytest.approx(1.0, abs=tol)
    assert abs(np.corrcoef(inc, bias[:, 3].ravel())[0, 1]) <= N_SIGMA / math.sqrt(n)


def test_constant_gyro_bias_without_random_walk() -> None:
    suite = SensorSuite.from_configs(ahrs=AHRSConfig(gyro_bias_random_walk=0.0), seed=4)
    b0 = suite.truth_bias()
    assert np.all(b0 != 0.0)
    run(suite, 3.0, 0.01)
    np.testing.assert_array_equal(suite.truth_bias(), b0)


# --------------------------------------------------------------------------- determinism
def _values(got) -> list[tuple[str, float, tuple[float, ...]]]:
    return [(m.kind, m.t_valid, tuple(m.value)) for _, m in got]


def test_same_seed_gives_the_same_numbers_after_reset() -> None:
    suite = SensorSuite.default(seed=42)
    first = _values(run(suite, 3.0, 0.01))
    bias = suite.truth_bias()
    suite.reset()
    assert suite.gps is not None and not suite.gps.pending
    assert _values(run(suite, 3.0, 0.01)) == first
    np.testing.assert_array_equal(suite.truth_bias(), bias)
    assert _values(run(SensorSuite.default(seed=42), 3.0, 0.01)) == first


def test_different_seeds_give_different_numbers() -> None:
    a = _values(run(SensorSuite.default(seed=1), 1.0, 0.01))
    b = _values(run(SensorSuite.default(seed=2), 1.0, 0.01))
    assert [(k, t) for k, t, _ in a] == [(k, t) for k, t, _ in b]  # same timing
    assert all(va != vb for (_, _, va), (_, _, vb) in zip(a, b, strict=True))


def test_adding_or_removing_sensors_keeps_the_others_noise() -> None:
    def gps_only(got):
        return [v for v in _values(got) if v[0].startswith("gps")]

    alone = gps_only(run(SensorSuite.from_configs(gps=GPSConfig(), seed=7), 3.0, 0.01))
    with_baro = gps_only(run(SensorSuite.from_configs(gps=GPSConfig(), baro=BaroConfig(), seed=7),
                             3.0, 0.01))
    full = gps_only(run(SensorSuite.default(seed=7), 3.0, 0.01))
    assert alone and alone == with_baro == full
    baro_alone = run(SensorSuite.from_configs(baro=BaroConfig(), seed=7), 3.0, 0.01)
    baro_full = [(t, m) for t, m in run(SensorSuite.default(seed=7), 3.0, 0.01)
                 if m.kind == "baro_altitude"]
    assert _values(baro_alone) == _values(baro_full)


def test_a_seed_sequence_is_copied_not_consumed() -> None:
    seq = np.random.SeedSequence(99)
    a = _values(run(SensorSuite.default(seed=seq), 1.0, 0.01))
    b = _values(run(SensorSuite.default(seed=seq), 1.0, 0.01))
    assert a == b == _values(run(SensorSuite.default(seed=99), 1.0, 0.01))


# --------------------------------------------------------------------------- measurements
def test_measurement_fields() -> None:
    got = run(SensorSuite.default(seed=0), 1.0, 0.01)
    frames = {}
    for _, m in got:
        assert m.kind in MEASUREMENT_KINDS
        assert m.value.shape == m.sigma.shape == ((1,) if m.kind == "baro_altitude" else (3,))
        assert not m.value.flags.writeable
        frames[m.kind] = m.units
    assert frames == {"gps_position": "m", "gps_velocity": "m/s", "ahrs_attitude": "rad",
                      "ahrs_rates": "rad/s", "baro_altitude": "m"}
    for t in sorted({t for t, _ in got}):  # within one call, oldest t_valid first
        times = [m.t_valid for tc, m in got if tc == t]
        assert times == sorted(times), t
    assert any(m.t_valid < t for t, m in got)  # (late GPS readings do arrive with fresh ones)


def test_wrap_angle() -> None:
    a = np.array([-math.pi, 0.3, math.pi, 3 * math.pi / 2, -7.0])
    np.testing.assert_allclose(wrap_angle(a), [-math.pi, 0.3, -math.pi, -math.pi / 2,
                                               -7.0 + 2 * math.pi], atol=EXACT)
    assert wrap_angle(0.3) == 0.3  # bit-identical in range


# --------------------------------------------------------------------------- validation
CONFIG_ERRORS = [
    (lambda: GPSConfig(sigma_position=(2.0, -1.0, 3.0)), r"GPSConfig\.sigma_position.*>= 0",
     "gps-negative-sigma"),
    (lambda: GPSConfig(sigma_position=(2.0, 2.0)), r"GPSConfig\.sigma_position.*3 values",
     "gps-sigma-length"),
    (lambda: GPSConfig(sigma_velocity=(0.1, math.nan, 0.2)), r"GPSConfig\.sigma_velocity",
     "gps-nan-sigma"),
    (lambda: GPSConfig(sigma_velocity="abc"), r"GPSConfig\.sigma_velocity", "gps-sigma-string"),
    (lambda: GPSConfig(rate_hz=0.0), r"GPSConfig\.rate_hz.*> 0 Hz", "gps-zero-rate"),
    (lambda: GPSConfig(rate_hz=-5.0), r"GPSConfig\.rate_hz", "gps-negative-rate"),
    (lambda: GPSConfig(rate_hz=math.inf), r"GPSConfig\.rate_hz", "gps-inf-rate"),
    (lambda: GPSConfig(latency=-0.1), r"GPSConfig\.latency.*>= 0 s", "gps-negative-latency"),
    (lambda: GPSConfig(latency=math.nan), r"GPSConfig\.latency", "gps-nan-latency"),
    (lambda: GPSConfig(dropouts=((5.0, 6.0), (1.0, 2.0))), r"GPSConfig\.dropouts\[1\].*sorted",
     "dropouts-unsorted"),
    (lambda: GPSConfig(dropouts=((1.0, 3.0), (2.0, 4.0))), r"GPSConfig\.dropouts\[1\].*overlapping",
     "dropouts-overlap"),
    (lambda: GPSConfig(dropouts=((3.0, 3.0),)), r"GPSConfig\.dropouts\[0\].*t_start < t_end",
     "dropouts-empty-window"),
    (lambda: GPSConfig(dropouts=((1.0, math.nan),)), r"GPSConfig\.dropouts\[0\].*finite",
     "dropouts-nan"),
    (lambda: GPSConfig(dropouts=(1.0, 2.0)), r"GPSConfig\.dropouts.*pairs", "dropouts-not-pairs"),
    (lambda: AHRSConfig(sigma_attitude=-0.1), r"AHRSConfig\.sigma_attitude",
     "ahrs-negative-attitude-sigma"),
    (lambda: AHRSConfig(sigma_rates=(0.1, 0.1, -0.1)), r"AHRSConfig\.sigma_rates.*rad/s",
     "ahrs-negative-rate-sigma"),
    (lambda: AHRSConfig(rate_hz=0.0), r"AHRSConfig\.rate_hz", "ahrs-zero-rate"),
    (lambda: AHRSConfig(gyro_bias_sigma0=-1e-3), r"AHRSConfig\.gyro_bias_sigma0",
     "ahrs-negative-bias-sigma"),
    (lambda: AHRSConfig(gyro_bias_random_walk=math.nan), r"AHRSConfig\.gyro_bias_random_walk",
     "ahrs-nan-random-walk"),
    (lambda: AHRSConfig(gyro_bias_random_walk=-1.0), r"AHRSConfig\.gyro_bias_random_walk",
     "ahrs-negative-random-walk"),
    (lambda: AHRSConfig(latency=-1.0), r"AHRSConfig\.latency", "ahrs-negative-latency"),
    (lambda: BaroConfig(sigma=-0.5), r"BaroConfig\.sigma.*>= 0 m", "baro-negative-sigma"),
    (lambda: BaroConfig(rate_hz=-1.0), r"BaroConfig\.rate_hz", "baro-negative-rate"),
    (lambda: BaroConfig(bias=math.nan), r"BaroConfig\.bias", "baro-nan-bias"),
    (lambda: BaroConfig(latency=-0.01), r"BaroConfig\.latency", "baro-negative-latency"),
    (lambda: BaroConfig(sigma=True), r"BaroConfig\.sigma", "baro-bool-sigma"),
]

SUITE_ERRORS = [
    (lambda: SensorSuite(), r"at least one sensor", "no-sensors"),
    (lambda: SensorSuite(gps=Baro(BaroConfig(), 0)), r"SensorSuite\.gps.*expected a GPS",
     "wrong-sensor-type"),
    (lambda: GPS(BaroConfig(), 0), r"GPS\.config.*expected a GPSConfig", "wrong-config-type"),
    (lambda: SensorSuite.default(seed=-1), r"SensorSuite\.seed.*int >= 0", "negative-seed"),
    (lambda: SensorSuite.default(seed=1.5), r"SensorSuite\.seed", "float-seed"),
    (lambda: AHRS(AHRSConfig(), seed=True), r"AHRS\.seed", "bool-seed"),
    (lambda: SensorSuite.from_configs(baro=BaroConfig(), seed=0).truth_bias(),
     r"truth_bias.*AHRS", "truth-bias-without-ahrs"),
    (lambda: Measurement("lidar", 0.0, 0.0, [1.0], [1.0], "", "m"), r"Measurement\.kind",
     "measurement-kind"),
    (lambda: Measurement("baro_altitude", 0.0, 0.0, [1.0], [1.0, 2.0], "", "m"),
     r"same shape", "measurement-shapes"),
    (lambda: Measurement("baro_altitude", 1.0, 0.5, [1.0], [1.0], "", "m"),
     r"t_available.*>= t_valid", "measurement-early"),
    (lambda: measurement_model("lidar", np.zeros(12)), r"kind", "model-kind"),
    (lambda: measurement_model("gps_position", ca.SX.sym("x", 9)), r"12 x 1", "model-symbol"),
]


@pytest.mark.parametrize(("build", "match", "case"), CONFIG_ERRORS + SUITE_ERRORS,
                         ids=[c[2] for c in CONFIG_ERRORS + SUITE_ERRORS])
def test_construction_errors(build, match: str, case: str) -> None:
    with pytest.raises(SensorError, match=match):
        build()


def _bad_state(n: int = 12, nan_at: int | None = None) -> np.ndarray:
    x = truth(0.0)[:n] if n <= 12 else np.zeros(n)
    if nan_at is not None:
        x[nan_at] = math.nan
    return x


SAMPLE_ERRORS = [
    ([(0.0, _bad_state(nan_at=4))], r"finite state", "nan-state"),
    ([(0.0, _bad_state(n=9))], r"shape \(12,\), got \(9,\)", "short-state"),
    ([(0.0, np.zeros(13))], r"shape \(12,\)", "long-state"),
    ([(0.0, "twelve")], r"state of 12 numbers", "non-numeric-state"),
    ([(0.1, truth(0.1)), (0.05, truth(0.05))], r"strictly increasing t.*0.05 s after 0.1 s",
     "time-backwards"),
    ([(0.1, truth(0.1)), (0.1, truth(0.1))], r"strictly increasing", "time-repeated"),
    ([(math.nan, truth(0.0))], r"finite time", "nan-time"),
    ([(-0.01, truth(0.0))], r"t >= 0", "negative-time"),
]


@pytest.mark.parametrize("target", ["suite", "sensor"])
@pytest.mark.parametrize(("calls", "match", "case"), SAMPLE_ERRORS,
                         ids=[c[2] for c in SAMPLE_ERRORS])
def test_sample_errors(target: str, calls, match: str, case: str) -> None:
    suite = SensorSuite.default(seed=0)
    obj = suite if target == "suite" else suite.baro
    *good, (t_bad, x_bad) = calls
    for t, x in good:
        obj.sample(t, x)
    with pytest.raises(SensorError, match=match):
        obj.sample(t_bad, x_bad)


def test_reset_restarts_the_clock() -> None:
    suite = SensorSuite.default(seed=0)
    suite.sample(1.0, truth(1.0))
    suite.reset()
    assert suite.sample(0.0, truth(0.0))  # t = 0 accepted again, and AHRS/baro sample at once


def test_column_state_is_accepted() -> None:
    a = SensorSuite.default(seed=0).sample(0.0, truth(0.0).reshape(12, 1))
    b = SensorSuite.default(seed=0).sample(0.0, truth(0.0))
    assert _values([(0.0, m) for m in a]) == _values([(0.0, m) for m in b])


# --------------------------------------------------------------------------- docs
def test_docs_sensors_example_runs() -> None:
    text = (Path(__file__).parents[1] / "docs" / "navigation.md").read_text()
    section = text.split("## Sensors", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert blocks, "no python example under ## Sensors"
    for block in blocks:
        exec(compile(block, "docs/navigation.md", "exec"), {})



def _public_callables() -> list:
    """Public functions and classes of the module, and the public methods of its classes."""
    out = []
    for name in sensors.__all__:
        obj = getattr(sensors, name)
        if inspect.isfunction(obj):
            out.append(obj)
        elif inspect.isclass(obj):
            out.append(obj)
            out.extend(f for n, f in vars(obj).items() if not n.startswith("_")
                       and isinstance(f, classmethod | staticmethod | type(_bad_state)))
    return [getattr(f, "__func__", f) for f in out]


@pytest.mark.parametrize("obj", _public_callables(), ids=lambda o: o.__qualname__)
def test_public_arguments_are_documented(obj) -> None:
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{obj.__qualname__} has no docstring"
    target = obj.__init__ if inspect.isclass(obj) else obj
    documented = {part.strip() for line in doc.splitlines()
                  if (hit := re.match(r"^\s*([A-Za-z_][\w, ]*?)\s+:", line))
                  for part in hit.group(1).split(",")}
    params = [n for n in inspect.signature(target).parameters if n not in ("self", "cls")]
    missing = [n for n in params if n not in documented]
    assert not missing, f"{obj.__qualname__}: arguments not in the docstring: {missing}"
