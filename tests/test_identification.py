"""System identification: recovery of known coefficients, intervals, refusals, round trips."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mpc_parafoil.errors import IdentificationError, VehicleError
from mpc_parafoil.identification import (
    IdentifySettings,
    Maneuver,
    identify,
    maneuver_commands,
    read_log,
    resolve_parameters,
    simulate_log,
    write_log,
)
from mpc_parafoil.identification.lateral import (
    fit_lateral,
    lateral_linear_model,
    lateral_mpc,
    simulate_rate,
)
from mpc_parafoil.identification.logfile import FlightLogData
from mpc_parafoil.identification.parametric import CHANNELS, ParametricModel
from mpc_parafoil.identification.params import apply_parameters, parameter_names
from mpc_parafoil.identification.vehicle_toml import write_vehicle_toml
from mpc_parafoil.model import build_model
from mpc_parafoil.model.vehicle import Vehicle, load_vehicle
from mpc_parafoil.simulation.simulate import release_state, simulate
from mpc_parafoil.world.sensors import SensorSuite

NAMES = ["CD0", "CL_ds", "Cn_r", "Cn_da"]
FACTORS = np.array([1.25, 0.78, 1.3, 0.75])  # the truth differs from the base by 22-30 %
VM = IdentifySettings(compile=False)


@pytest.fixture(scope="module")
def base() -> Vehicle:
    return load_vehicle("snowflake")


@pytest.fixture(scope="module")
def truth(base: Vehicle) -> tuple[Vehicle, np.ndarray]:
    ps = resolve_parameters(NAMES, base)
    values = np.array([p.value(base) for p in ps]) * FACTORS
    return apply_parameters(base, ps, values), values


def _log(vehicle: Vehicle, duration: float, sensors: SensorSuite | None, wind=None,
         maneuver: Maneuver | None = None) -> FlightLogData:
    m = maneuver or Maneuver("doublets", pulse_s=1.5)
    log, _ = simulate_log(vehicle, lambda t: maneuver_commands(m, t), duration, dt=0.02,
                          wind=wind, sensors=sensors)
    return log


@pytest.fixture(scope="module")
def clean_fit(base, truth):
    log = _log(truth[0], 24.0, None, wind=np.array([1.5, -1.0, 0.0]))
    return log, identify([log], base, NAMES, VM)


# ------------------------------------------------------------------ the parametric model
def test_parametric_dynamics_equal_build_model_of_the_moved_vehicle(base: Vehicle) -> None:
    names = ["CL0", "CD_alpha2", "CY_beta", "Cm_q", "Cn_r", "mass.mass"]
    ps = resolve_parameters(names, base)
    pm = ParametricModel(base, ps)
    rng = np.random.default_rng(7)
    for _ in range(3):
        theta = pm.theta0 * rng.uniform(0.6, 1.4, len(ps)) + rng.normal(0, 0.02, len(ps))
        theta[2] = -abs(theta[2])  # CY_beta <= 0 (schema)
        moved = build_model(apply_parameters(base, ps, theta))
        x = release_state(100.0) + rng.normal(0, 0.1, 12)
        u, w = rng.uniform([0, -1], [1, 1]), rng.normal(0, 2, 3)
        np.testing.assert_allclose(np.asarray(pm.dynamics(x, u, w, theta)).ravel(),
                                   moved.xdot(x, u, w), rtol=1e-10, atol=1e-10,
                                   err_msg="affine-in-theta dynamics against build_model")


# ------------------------------------------------------------------ parameters
def test_unknown_parameter_refused_with_the_valid_names(base: Vehicle) -> None:
    with pytest.raises(IdentificationError, match=r"'CD_0'.*expected one of CL0, CL_alpha"):
        resolve_parameters(["CD0", "CD_0"], base)
    with pytest.raises(IdentificationError, match="once"):
        resolve_parameters(["CD0", "aero.CD0"], base)
    with pytest.raises(IdentificationError, match="non-empty"):
        resolve_parameters([], base)


@pytest.mark.parametrize(("name", "bad"), [("CY_beta", 0.01), ("mass.mass", 0.0),
                                           ("actuator.time_constant", -0.01)],
                         ids=["CY_beta", "mass", "time_constant"])
def test_bounds_are_those_of_the_vehicle_schema(base: Vehicle, name: str, bad: float) -> None:
    (p,) = resolve_parameters([name], base)
    assert not p.inside(bad)
    with pytest.raises(IdentificationError, match=name):
        apply_parameters(base, [p], [bad])
    import dataclasses
    section = getattr(base, p.section)
    with pytest.raises(VehicleError):  # the schema itself refuses the same value
        dataclasses.replace(section, **{p.field: bad})


def test_every_numeric_aero_field_is_estimable(base: Vehicle) -> None:
    names = parameter_names()
    assert "convention" not in names and {"CD0", "Cn_da", "mass.mass"} <= set(names)
    assert len(resolve_parameters(names, base)) == len(names)


# ------------------------------------------------------------------ log format
def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "bad.csv"
    p.write_text(text, encoding="utf-8")
    return p


HEADER = "t,pN,pE,pU,vN,vE,vU,phi,theta,psi,p,q,r,delta_s,delta_a"
ROW = "{t},1,2,100,7,0,-2,0,0,0,0,0,0,0.2,0"


@pytest.mark.parametrize(("text", "match"), [
    (f"{HEADER}\n{ROW.format(t=0)}\n{ROW.format(t=0.02)}\n{ROW.format(t=0.01)}\n",
     r"line 4 \(row 3\), column 't': expected a time after 0.02"),
    (f"{HEADER}\n{ROW.format(t=0)}\n" + ROW.format(t=0.01).replace(",100,", ",nan,") + "\n",
     r"line 3 \(row 2\), column 'pU': expected a finite number, got 'nan'"),
    (f"{HEADER}\n{ROW.format(t=0)}\n" + ROW.format(t=0.01).replace(",7,", ",inf,") + "\n",
     r"row 2\), column 'vN': expected a finite"),
    (f"{HEADER}\n{ROW.format(t=0)}\n" + ROW.format(t=0.01).replace(",7,", ",abc,") + "\n",
     r"row 2\), column 'vN': expected a number"),
    (f"{HEADER},wind\n{ROW.format(t=0)},1\n", r"column 'wind': expected one of t, pN"),
    (HEADER.replace(",vU", "") + "\n", r"expected a column 'vU'"),
    (f"{HEADER}\n{ROW.format(t=0)}\n{ROW.format(t=0.01)},5\n",
     r"line 3 \(row 2\): expected 15 cells, got 16"),
    (f"{HEADER}\n{ROW.format(t=0)}\n" + ROW.format(t=0.01)[:-2] + ",\n",
     r"column 'delta_a': expected a value in every row"),
], ids=["time-order", "nan", "inf", "text", "unknown-column", "missing-column", "cells",
        "no-command"])
def test_malformed_logs_are_refused_naming_row_and_column(tmp_path, text, match) -> None:
    with pytest.raises(IdentificationError, match=match):
        read_log(_write(tmp_path, text))


def test_log_round_trip_keeps_missing_samples(tmp_path: Path, base: Vehicle) -> None:
    log = _log(base, 3.0, SensorSuite.default(3))
    back = read_log(write_log(tmp_path / "a.csv", log, comment="made by a test"))
    np.testing.assert_array_equal(np.isnan(back.y), np.isnan(log.y))
    np.testing.assert_array_equal(back.y[np.isfinite(log.y)], log.y[np.isfinite(log.y)])
    np.testing.assert_array_equal(back.commands, log.commands)
    # GPS at 5 Hz, AHRS at 20 Hz on 50 Hz rows: most cells empty, as the sensors' rates say
    assert np.isfinite(back.channel("pN")).mean() == pytest.approx(0.1, abs=0.02)
    assert np.isfinite(back.channel("r")).mean() == pytest.approx(0.4, abs=0.05)


# ------------------------------------------------------------------ recovery
def test_noise_free_log_recovers_the_truth(clean_fit, truth) -> None:
    _, res = clean_fit
    got = np.array([e.value for e in res.estimates])
    np.testing.assert_allclose(got, truth[1], rtol=1e-6, err_msg="noise-free estimates")
    np.testing.assert_allclose(res.wind[0], [1.5, -1.0, 0.0], atol=1e-6)
    assert res.status == "converged"


def test_noisy_log_within_ten_percent_and_three_sigma(base, truth) -> None:
    log = _log(truth[0], 40.0, SensorSuite.default(11), wind=np.array([2.0, 1.0, 0.0]))
    res = identify([log], base, NAMES, VM)
    for e, want in zip(res.estimates, truth[1], strict=True):
        assert abs(e.value - want) <= 0.10 * abs(want), (e.name, e.value, want)
        assert abs(e.value - want) <= 3.0 * e.std_corrected, (e.name, e.value, want, e.std)
        assert abs(e.initial - want) > 0.19 * abs(want)  # it did move from the base


def test_parameter_the_log_does_not_excite_is_flagged(base, truth) -> None:
    # no symmetric brake at all: CL_ds multiplies zero throughout
    m = Maneuver("doublets", base_s=0.0, amp_s=0.0, pulse_s=1.5)
    log = _log(truth[0], 16.0, SensorSuite.default(5), maneuver=m)
    res = identify([log], base, ["CD0", "CL_ds"], VM)
    assert any(w.startswith("CL_ds: not excited") for w in res.warnings), res.warnings
    assert not any(w.startswith("CD0: not excited") for w in res.warnings), res.warnings
    assert res.estimate("CL_ds").value == pytest.approx(base.aero.CL_ds, rel=1e-6)


@pytest.mark.slow
def test_intervals_cover_the_spread_over_seeds(base, truth) -> None:
    """Over seeds, the errors divided by their standard deviations behave like N(0, 1)."""
    names = ["CD0", "Cn_da"]
    wanted = truth[1][[0, 3]]
    plant = apply_parameters(base, resolve_parameters(names, base), wanted)  # only these differ
    z = []
    for seed in range(8):
        log = _log(plant, 30.0, SensorSuite.default(100 + seed), wind=np.array([1.0, -2.0, 0.0]))
        res = identify([log], base, names, VM)
        for e, want in zip(res.estimates, wanted, strict=True):
            z.append((e.value - want) / e.std_corrected)
    z = np.abs(np.array(z))
    assert np.mean(z <= 2.0) >= 0.75, z  # 95 % expected; 12 of 16 at least
    assert np.all(z <= 4.0), z


# ------------------------------------------------------------------ vehicle file
def test_written_toml_round_trips_and_flies(tmp_path: Path, clean_fit) -> None:
    _, res = clean_fit
    path = write_vehicle_toml(tmp_path / "identified.toml", res, ["a.csv"])
    text = path.read_text()
    assert "CD0 = " in text and "# identified from a.csv: 1-sigma" in text
    v = load_vehicle(path)
    assert v.name == "identified"
    for e in res.estimates:
        assert getattr(v.aero, e.name) == e.value
    assert v.mass == res.vehicle.mass and v.canopy == res.vehicle.canopy
    traj = simulate(build_model(v), release_state(50.0), controls=(0.2, 0.3), t_final=5.0)
    assert traj.status == "completed"


# ------------------------------------------------------------------ reduced lateral model
def test_lateral_fit_recovers_gain_lag_and_delay() -> None:
    t = np.arange(0.0, 40.0, 0.02)
    da = maneuver_commands(Maneuver("3211"), t)[:, 1]
    r = simulate_rate(t, da, 0.31, 0.8, 0.24, 0.004, 0.0)
    y = np.full((t.size, len(CHANNELS)), np.nan)
    y[:, CHANNELS.index("r")] = r
    y[:, CHANNELS.index("airspeed")] = 7.0
    fit = fit_lateral([FlightLogData(t=t, y=y, commands=np.column_stack([0 * t, da]))])
    assert fit.delay == pytest.approx(0.24, abs=1e-9)
    assert (fit.gain, fit.time_constant, fit.offset) == pytest.approx((0.31, 0.8, 0.004),
                                                                      rel=1e-6)
    lin = lateral_linear_model(fit)
    # steady yaw rate per unit delta_a of the 4-state model = the fitted gain
    A, B = lin.A, lin.B
    keep = [0, 2, 3]
    steady = np.linalg.solve(A[np.ix_(keep, keep)], -B[keep])
    assert steady[-1, 0] == pytest.approx(0.31, rel=1e-12)
    mpc = lateral_mpc(fit, build_model(load_vehicle("snowflake")))
    np.testing.assert_allclose(mpc.lateral.A, A)


# ------------------------------------------------------------------ command line
def test_cli_refuses_bad_parameters_and_logs(tmp_path: Path, capsys) -> None:
    from mpc_parafoil.cli.parser import main

    good = tmp_path / "ok.csv"
    good.write_text(f"{HEADER}\n{ROW.format(t=0)}\n{ROW.format(t=0.01)}\n", encoding="utf-8")
    assert main(["identify", "--log", str(good), "--vehicle", "snowflake", "--params",
                 "CD0,Cx"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("mpc-parafoil: error: parameter 'Cx': expected one of")
    bad = _write(tmp_path, f"{HEADER}\n{ROW.format(t=0)}\n{ROW.format(t=0)}\n")
    assert main(["identify", "--log", str(bad), "--vehicle", "snowflake", "--params",
                 "CD0"]) == 2
    assert "row 2), column 't'" in capsys.readouterr().err


def test_simulate_maneuver_writes_a_readable_log(tmp_path: Path) -> None:
    from mpc_parafoil.cli.parser import main

    assert main(["simulate", "--vehicle", "snowflake", "--maneuver", "sweep", "--duration",
                 "4", "--dt", "0.02", "--out", str(tmp_path)]) == 0
    log = read_log(tmp_path / "flight_log.csv")
    assert log.n == 201 and np.ptp(log.commands[:, 1]) > 0.1
    assert np.all((log.commands[:, 0] >= 0) & (log.commands[:, 0] <= 1))


@pytest.mark.parametrize("kind", ["doublets", "3211", "sweep"])
def test_maneuvers_stay_in_the_input_box_and_excite_both_axes(kind: str) -> None:
    t = np.arange(0.0, 60.0, 0.01)
    u = maneuver_commands(Maneuver(kind), t)
    assert np.all((u[:, 0] >= 0) & (u[:, 0] <= 1) & (np.abs(u[:, 1]) <= 1))
    assert np.ptp(u[:, 0]) > 0.3 and np.ptp(u[:, 1]) > 0.5


def test_drop_logs_are_written_in_the_log_format(tmp_path: Path, base: Vehicle) -> None:
    from types import SimpleNamespace

    from mpc_parafoil.identification.simlog import write_drop_logs

    traj = simulate(build_model(base), release_state(80.0), controls=(0.1, 0.2), t_final=3.0)
    fake = SimpleNamespace(log=SimpleNamespace(t=traj.t, x=traj.x, u_cmd=traj.u))
    (path,) = write_drop_logs({"lmpc": fake}, tmp_path, seed=1)
    log = read_log(path)
    np.testing.assert_array_equal(log.commands, traj.u)
    gps = np.isfinite(log.channel("pN"))
    # GPS noise of the default sensors (2 m horizontal) around the true track
    err = log.channel("pN")[gps] - traj.x[gps, 0]
    assert 0.5 < np.std(err) < 4.0


def test_cli_identify_json_and_vehicle_file(tmp_path: Path, base, capsys) -> None:
    import json

    from mpc_parafoil.cli.parser import main

    want = 0.75 * base.aero.Cn_da  # only Cn_da differs from the base
    plant = apply_parameters(base, resolve_parameters(["Cn_da"], base), [want])
    fit = write_log(tmp_path / "fit.csv", _log(plant, 12.0, None))
    val = write_log(tmp_path / "val.csv", _log(plant, 8.0, None, maneuver=Maneuver("3211")))
    out = tmp_path / "id.toml"
    assert main(["identify", "--log", str(fit), "--validate", str(val), "--vehicle",
                 "snowflake", "--params", "Cn_da", "--wind", "none", "--no-compile",
                 "--out", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) >= {"estimates", "wind", "correlation", "fit", "validation", "iterations",
                        "status"}
    est = doc["estimates"]["Cn_da"]
    assert est["value"] == pytest.approx(want, rel=1e-6)
    assert est["initial"] == base.aero.Cn_da and est["std"] > 0.0
    assert doc["fit"]["samples"] > 0 and doc["status"] == "converged"
    assert set(doc["fit"]["rms"]) >= {"pN", "psi", "r"} and len(doc["wind"]) == 3
    # the identified vehicle re-flies the validation log (noise free) to within centimetres
    assert doc["validation"]["val.csv"]["position_error_rms_m"] < 0.05
    assert load_vehicle(out).aero.Cn_da == est["value"]


def test_segment_sensitivities_match_central_differences(base: Vehicle) -> None:
    from mpc_parafoil.identification.shooting import SegmentRunner

    pm = ParametricModel(base, resolve_parameters(["CD0", "Cn_r", "actuator.time_constant"],
                                                  base))
    runner = SegmentRunner(pm, compile=False)
    L = 60
    z0 = np.r_[release_state(100.0), 0.2, 0.0] + np.r_[np.zeros(6), 0.1, 0.2, 0.1, 0.05, 0.0,
                                                      0.1, 0.0, 0.0]
    t = 0.01 * np.arange(L)
    cmd = np.column_stack([0.2 + 0.2 * (t > 0.2), 0.4 * (t > 0.1)])
    dt, wind = np.full(L, 0.01), np.array([1.0, -0.5, 0.2])
    out = runner.run(z0, cmd, dt, pm.theta0, wind, True)
    args = np.r_[z0, pm.theta0, wind]
    for j in (2, 5, 6, 11, 13, 14, 15, 16, 17, 19):  # states, parameters, wind
        h = 1e-6 * max(1.0, abs(args[j]))
        plus, minus = args.copy(), args.copy()
        plus[j] += h
        minus[j] -= h

        def y(a: np.ndarray) -> np.ndarray:
            return runner.run(a[:14], cmd, dt, a[14:17], a[17:], False).y

        fd = (y(plus) - y(minus)) / (2 * h)
        np.testing.assert_allclose(out.dy[:, :, j], fd, rtol=1e-5, atol=1e-6,
                                   err_msg=f"d y / d argument {j}")


def test_two_logs_share_the_coefficients_and_keep_their_own_winds(base, truth) -> None:
    winds = (np.array([2.0, 0.0, 0.0]), np.array([-1.0, 1.5, 0.0]))
    names = ["CD0", "Cn_da"]
    plant = apply_parameters(base, resolve_parameters(names, base), truth[1][[0, 3]])
    logs = [_log(plant, 8.0, None, wind=w, maneuver=Maneuver(k))
            for w, k in zip(winds, ("doublets", "3211"), strict=True)]
    res = identify(logs, base, names, VM)
    np.testing.assert_allclose([e.value for e in res.estimates], truth[1][[0, 3]], rtol=1e-6)
    np.testing.assert_allclose(res.wind, np.array(winds), atol=1e-6)


def test_cli_choices_are_the_library_s() -> None:
    """The parser names its choices itself (no solver import at start-up): they must agree."""
    from mpc_parafoil.cli.identify import WIND_CHOICES
    from mpc_parafoil.cli.maneuver import MANEUVER_NAMES
    from mpc_parafoil.identification.identify import WIND_MODELS
    from mpc_parafoil.identification.maneuvers import MANEUVERS

    assert tuple(WIND_MODELS) == WIND_CHOICES and tuple(MANEUVERS) == MANEUVER_NAMES


@pytest.mark.slow
def test_light_turbulence_keeps_the_yaw_coefficients_within_ten_percent(base, truth) -> None:
    """60 s of doublets in light Dryden turbulence, default sensors, a segment wind: the yaw
    coefficients within the issue's 10 %, every estimate inside 3 corrected standard
    deviations (the drag and brake-lift ones are not within 10 %: docs/identification.md)."""
    from mpc_parafoil.world.wind import wind_from_spec

    wind = wind_from_spec(speed=3.0, from_deg=250.0, turbulence="light", seed=2, dt=0.02,
                          airspeed=7.0, duration=61.0, release_altitude=250.0, sink_rate=2.0)
    log, _ = simulate_log(truth[0], lambda t: maneuver_commands(Maneuver("doublets"), t), 60.0,
                          dt=0.02, wind=wind, sensors=SensorSuite.default(2), altitude=250.0)
    res = identify([log], base, NAMES, IdentifySettings(wind="segment"))
    assert res.status == "converged"
    for e, want in zip(res.estimates, truth[1], strict=True):
        assert abs(e.value - want) <= 3.0 * e.std_corrected, (e.name, e.value, want)
        assert e.std_corrected > e.std  # the gust response is not white
        if e.name in ("Cn_r", "Cn_da"):
            assert abs(e.value - want) <= 0.10 * abs(want), (e.name, e.value, want)
