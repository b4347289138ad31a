"""Filter-error identification: the gust model, the filter's innovations, recovery, refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpc_parafoil.errors import IdentificationError
from mpc_parafoil.identification import (
    IdentifySettings,
    Maneuver,
    identify,
    maneuver_commands,
    resolve_parameters,
    simulate_log,
)
from mpc_parafoil.identification.filter_error import FilterProblem, filter_pass, whiteness
from mpc_parafoil.identification.filter_model import gust_model
from mpc_parafoil.identification.parametric import CHANNELS, ParametricModel
from mpc_parafoil.identification.params import apply_parameters
from mpc_parafoil.model.vehicle import Vehicle, load_vehicle
from mpc_parafoil.world.sensors import SensorSuite
from mpc_parafoil.world.turbulence import LEVELS
from mpc_parafoil.world.wind import wind_from_spec

NAMES = ["CD0", "CL_ds", "Cn_r", "Cn_da"]
FACTORS = np.array([1.25, 0.78, 1.3, 0.75])  # as tests/test_identification.py
FT = 0.3048


@pytest.fixture(scope="module")
def base() -> Vehicle:
    return load_vehicle("snowflake")


@pytest.fixture(scope="module")
def truth(base: Vehicle) -> tuple[Vehicle, np.ndarray]:
    ps = resolve_parameters(NAMES, base)
    values = np.array([p.value(base) for p in ps]) * FACTORS
    return apply_parameters(base, ps, values), values


def _turbulent_log(vehicle: Vehicle, seed: int, duration: float, dt: float):
    wind = wind_from_spec(speed=3.0, from_deg=250.0, turbulence="light", seed=seed, dt=dt,
                          airspeed=7.0, duration=duration + 1.0, release_altitude=250.0,
                          sink_rate=2.0)
    log, _ = simulate_log(vehicle, lambda t: maneuver_commands(Maneuver("doublets"), t),
                          duration, dt=dt, wind=wind, sensors=SensorSuite.default(seed),
                          altitude=250.0)
    return log


def test_gust_model_is_the_mil_f_8785c_dryden_turbulence() -> None:
    """Horizontal: decay exp(-V dt / L_u) and a stationary variance sigma_u^2; vertical: the
    autocorrelation of the two-state filter is the Dryden one, sigma_w^2 (1 - tau / (2 T))
    exp(-tau / T), T = L_w / V; sigma and L from the MIL-F-8785C low-altitude formulas written
    out here (h in ft)."""
    dt, V = 0.01, 7.0
    t = np.arange(0.0, 120.0, dt)
    gm = gust_model(t, np.full(t.size, 200.0), LEVELS["light"], V)
    hf = 200.0 / FT
    d = 0.177 + 0.000823 * hf
    sigma_w = 0.1 * 15.0 * 0.514444
    sigma_u = sigma_w / d**0.4
    L_u, L_w = hf / d**1.2 * FT, 200.0
    np.testing.assert_allclose(gm.a[0, :2], np.exp(-V * dt / L_u), rtol=1e-9, err_msg="decay")
    np.testing.assert_allclose(gm.a[5, 0] ** 2 * sigma_u**2 + gm.q[5, 0], sigma_u**2,
                               rtol=1e-5, err_msg="horizontal variance kept")
    Phi = gm.a[0, 2:].reshape(2, 2)
    c = np.ones(2)
    np.testing.assert_allclose(c @ gm.P0[2:, 2:] @ c, sigma_w**2, rtol=1e-5)
    T = L_w / V
    P, M = gm.P0[2:, 2:].copy(), np.eye(2)
    for k in range(1, int(2 * T / dt) + 1):
        M = Phi @ M
        P = Phi @ P @ Phi.T + np.diag(gm.q[k - 1, 2:])
        tau = k * dt
        if k % int(T / (2 * dt)) == 0:  # tau = T/2, T, 3T/2, 2T
            want = sigma_w**2 * (1.0 - tau / (2.0 * T)) * np.exp(-tau / T)
            got = c @ M @ gm.P0[2:, 2:] @ c
            assert abs(got - want) <= 0.01 * sigma_w**2, (tau, got, want)
    np.testing.assert_allclose(c @ P @ c, sigma_w**2, rtol=0.01, err_msg="vertical stationary")


def test_innovations_at_the_truth_are_white_with_unit_variance(base, truth) -> None:
    """The filter at the true coefficients, the sensors' noise and the log's own turbulence
    settings: normalized innovations of unit variance (within 30 %, 50 % for the roll rate: the
    first-order gust has less high-frequency content than the Dryden cross-wind filter) on the
    attitude, rate and velocity channels, and lag correlations that sum to little on the
    attitude and yaw rate (1 + 2 sum rho < 2.5; measured 0.6-1.1); the
    output-error residuals of the same log are far from white (tests/test_identification.py
    and docs/identification.md: autocorrelation factor 17-19 on theta)."""
    log = _turbulent_log(truth[0], 2, 30.0, 0.02)
    model = ParametricModel(base, resolve_parameters(NAMES, base))
    pr = FilterProblem.build([log], model, LEVELS["light"], 7.0, compile=False)
    sens = SensorSuite.default(0)
    R = np.array([*sens.gps.config.sigma_position, *sens.gps.config.sigma_velocity,
                  *sens.ahrs.config.sigma_attitude, *sens.ahrs.config.sigma_rates, 0.3]) ** 2
    fp = filter_pass(pr, truth[1], R)
    z = np.vstack(fp.normalized)
    for c in ("vN", "vE", "phi", "theta", "psi", "p", "q", "r"):
        j = CHANNELS.index(c)
        var = float(np.nanmean(z[:, j] ** 2))
        assert 0.7 < var < (1.5 if c == "p" else 1.3), (c, var)
    white = whiteness(fp.normalized)
    for c in ("phi", "theta", "psi", "r"):
        assert white[CHANNELS.index(c)] < 2.5, (c, white[CHANNELS.index(c)])
    # the base vehicle's innovations are larger: the likelihood tells the two apart
    assert filter_pass(pr, model.theta0, R).nll > fp.nll + 100.0


@pytest.mark.parametrize(("field", "value", "match"), [
    ("method", "least-squares", "method: expected one of output-error, filter-error"),
    ("turbulence", "extreme", "turbulence: expected one of light, moderate, severe"),
    ("turbulence_airspeed", -1.0, "turbulence_airspeed: expected a positive speed"),
    ("turbulence_airspeed", math.nan, "turbulence_airspeed: expected a positive speed"),
], ids=["method", "level", "negative-airspeed", "nan-airspeed"])
def test_bad_settings_refused(field: str, value: object, match: str) -> None:
    with pytest.raises(IdentificationError, match=match):
        IdentifySettings(**{field: value})  # type: ignore[arg-type]


def test_cli_refuses_a_bad_method_in_one_line(tmp_path, capsys) -> None:
    from mpc_parafoil.cli.parser import main

    log = tmp_path / "x.csv"
    log.write_text("t,pN\n0,0\n", encoding="utf-8")
    assert main(["identify", "--log", str(log), "--params", "CD0", "--method", "magic"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("mpc-parafoil: error:") and "magic" in err
    assert err.count("\n") == 1


def test_cli_choices_are_the_library_s() -> None:
    from mpc_parafoil.cli.identify import METHOD_CHOICES, TURBULENCE_CHOICES
    from mpc_parafoil.identification.identify import METHODS, TURBULENCE_LEVELS

    assert METHODS == METHOD_CHOICES and TURBULENCE_LEVELS == TURBULENCE_CHOICES


def test_filter_error_in_still_air_keeps_the_json_schema(base) -> None:
    """Still air, default sensors, 12 s of doublets, one coefficient (Cn_da, 25 % off): the
    filter error recovers it within 3 % and 3 standard deviations (the gust states then only
    widen the filter's covariance); the JSON object keeps every output-error key."""
    ps = resolve_parameters(["Cn_da"], base)
    want = 0.75 * base.aero.Cn_da
    plant = apply_parameters(base, ps, [want])
    log, _ = simulate_log(plant, lambda t: maneuver_commands(Maneuver("doublets", pulse_s=1.5),
                                                            t), 12.0, dt=0.02,
                          wind=np.array([1.5, -1.0, 0.0]), sensors=SensorSuite.default(4))
    res = identify([log], base, ["Cn_da"], IdentifySettings(method="filter-error",
                                                            compile=False))
    e = res.estimate("Cn_da")
    assert res.status == "converged"
    assert abs(e.value - want) <= min(0.03 * abs(want), 3.0 * e.std), (e.value, want, e.std)
    doc = res.to_json()
    assert set(doc) >= {"estimates", "wind", "wind_per_log", "gyro_bias_per_log", "correlation",
                        "condition_number", "fit", "iterations", "status", "warnings",
                        "solve_time_s"}
    assert set(doc["estimates"]["Cn_da"]) >= {"value", "std", "initial", "std_corrected"}
    assert doc["method"] == "filter-error" and len(doc["wind"]) == 3
    assert set(doc["innovation_whiteness"]) >= {"pN", "theta", "r"}


@pytest.mark.slow
def test_filter_error_recovers_a_turbulent_log_output_error_misses(base, truth) -> None:
    """60 s of doublets at 50 Hz in light Dryden turbulence (seed 6), default sensors: output
    error (wind="segment") puts CD0 at +49.6 % and 3.7 corrected standard deviations off
    (measured, docs/identification.md); filter error has every coefficient within 10 % of the
    truth and inside 3 standard deviations (measured -0.5, 0.0, +0.3, -0.0 %, all within 0.2
    standard deviations)."""
    log = _turbulent_log(truth[0], 6, 60.0, 0.02)
    res = identify([log], base, NAMES, IdentifySettings(method="filter-error",
                                                        turbulence_airspeed=7.0))
    assert res.status == "converged"
    for e, want in zip(res.estimates, truth[1], strict=True):
        assert abs(e.value - want) <= 0.10 * abs(want), (e.name, e.value, want)
        assert abs(e.value - want) <= 3.0 * e.std, (e.name, e.value, want, e.std)
