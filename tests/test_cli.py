"""The ``mpc-parafoil`` command line: every error branch, and the happy paths of each command.

All calls but one go through :func:`mpc_parafoil.cli.parser.main` in-process; one runs
``python -m mpc_parafoil`` in a subprocess to check the module entry point.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mpc_parafoil.analysis.linearize import linearize
from mpc_parafoil.analysis.modes import linear_report
from mpc_parafoil.analysis.polar import glide_polar, turn_performance
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.cli.parser import EXIT_ERROR, EXIT_OK, _join_negative_lists, main
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.model import build_model
from mpc_parafoil.model.vehicle import available_vehicles, load_vehicle, vehicle_path
from mpc_parafoil.plots import (
    FIGURE_NAMES,
    PLAN_FIGURE_NAMES,
    POLAR_FIGURE_NAMES,
    PlotError,
    plot_comparison,
    plot_plan,
    plot_trajectory,
)
from mpc_parafoil.simulation.trajectory import Trajectory

TRIM_KEYS = [
    "airspeed", "alpha_deg", "beta_deg", "theta_deg", "phi_deg", "u", "v", "w", "glide_ratio",
    "sink_rate", "turn_rate_deg_s", "x", "residual",
]
POLAR_KEYS = [
    "vehicle", "formulation", "munk_moment", "glide_polar", "turn_brake", "turn_performance",
    "turn_performance_unavailable", "limits", "command", "outputs",
]
POLAR_LIMIT_KEYS = [
    "glide_ratio", "sink_rate_m_s", "airspeed_m_s", "max_turn_rate_deg_s", "min_turn_radius_m",
]
LINEARIZE_KEYS = [
    "states", "inputs", "A", "B", "eigenvalues", "modes", "axes", "formulation", "vehicle", "x0",
    "u0",
]
ERROR_PREFIX = "mpc-parafoil: error: "


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Run every test in its own folder, with a few malformed input files in it."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad_syntax.toml").write_text("name = \n", encoding="utf-8")
    (tmp_path / "no_sections.toml").write_text('name = "x"\ndescription = "y"\n',
                                               encoding="utf-8")
    text = vehicle_path("warg-2006-seed-inertia").read_text(encoding="utf-8")
    negative, n = re.subn(r"(?m)^mass = [0-9.]+", "mass = -4.0", text)
    assert n == 1, "test setup: expected one 'mass = ' line in warg-2006-seed-inertia.toml"
    (tmp_path / "negative_mass.toml").write_text(negative, encoding="utf-8")
    (tmp_path / "a_file").write_text("not a folder\n", encoding="utf-8")
    return tmp_path


def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {captured.err!r}"
    assert lines[0].startswith(ERROR_PREFIX), lines[0]
    assert captured.out == "", f"expected nothing on stdout, got {captured.out!r}"
    return lines[0][len(ERROR_PREFIX):]


# ------------------------------------------------------------------------------ error branches
ERROR_CASES = [
    # argparse usage errors
    pytest.param([], r"required: COMMAND", id="no-command"),
    pytest.param(["fly"], r"invalid choice: 'fly'", id="unknown-command"),
    pytest.param(["simulate", "--bogus"], r"unrecognized arguments: --bogus", id="unknown-option"),
    pytest.param(["trim", "--formulation", "rigid9"], r"invalid choice: 'rigid9'",
                 id="bad-formulation"),
    pytest.param(["simulate", "--method", "euler"], r"invalid choice: 'euler'", id="bad-method"),
    pytest.param(["simulate", "--wind", "1", "2"], r"--wind: expected 3 arguments",
                 id="wind-two-values"),
    # inputs out of range or not finite
    pytest.param(["simulate", "--brake", "1.5"],
                 r"--brake: expected symmetric brake delta_s in \[0, 1\], got 1.5",
                 id="brake-high"),
    pytest.param(["trim", "--brake", "-0.1"],
                 r"--brake: expected symmetric brake delta_s in \[0, 1\], got -0.1",
                 id="brake-negative"),
    pytest.param(["simulate", "--brake", "nan"], r"--brake: expected a finite number",
                 id="brake-nan"),
    pytest.param(["trim", "--brake", "abc"], r"--brake: expected a number .*got 'abc'",
                 id="brake-text"),
    pytest.param(["trim", "--aileron", "1.01"],
                 r"--aileron: expected asymmetric brake delta_a in \[-1, 1\], got 1.01",
                 id="aileron-high"),
    pytest.param(["simulate", "--aileron", "-2"],
                 r"--aileron: expected asymmetric brake delta_a in \[-1, 1\], got -2",
                 id="aileron-low"),
    pytest.param(["simulate", "--aileron", "inf"], r"--aileron: expected a finite number",
                 id="aileron-inf"),
    pytest.param(["simulate", "--dt", "0"], r"--dt: expected a positive step in s, got 0",
                 id="dt-zero"),
    pytest.param(["simulate", "--dt", "-0.01"], r"--dt: expected a positive step in s",
                 id="dt-negative"),
    pytest.param(["simulate", "--dt", "nan"], r"--dt: expected a finite number", id="dt-nan"),
    pytest.param(["simulate", "--duration", "0"], r"--duration: expected a positive duration",
                 id="duration-zero"),
    pytest.param(["simulate", "--duration", "-5"], r"--duration: expected a positive duration",
                 id="duration-negative"),
    pytest.param(["simulate", "--duration", "NaN"], r"--duration: expected a finite number",
                 id="duration-nan"),
    pytest.param(["simulate", "--altitude", "-10"], r"--altitude: expected a positive release",
                 id="altitude-negative"),
    pytest.param(["simulate", "--u0", "nan"], r"--u0: expected a finite number", id="u0-nan"),
    pytest.param(["simulate", "--wind", "0", "nan", "0"], r"--wind: expected a finite number",
                 id="wind-nan"),
    # errors raised by the library
    pytest.param(["simulate", "--vehicle", "no-such-vehicle"],
                 r"vehicle: expected a built-in vehicle name .*got 'no-such-vehicle'",
                 id="unknown-vehicle-simulate"),
    pytest.param(["trim", "--vehicle", "no-such-vehicle"], r"expected a built-in vehicle name",
                 id="unknown-vehicle-trim"),
    pytest.param(["trim", "--vehicle", "missing.toml"], r"expected an existing vehicle file",
                 id="missing-vehicle-file"),
    pytest.param(["trim", "--vehicle", "bad_syntax.toml"], r"expected valid TOML",
                 id="vehicle-file-bad-toml"),
    pytest.param(["simulate", "--vehicle", "no_sections.toml"],
                 r"\[environment\]: expected this section to be present",
                 id="vehicle-file-missing-section"),
    pytest.param(["trim", "--vehicle", "negative_mass.toml"],
                 r"mass\.mass: expected a positive value in kg, got -4\.0",
                 id="vehicle-file-negative-mass"),
    pytest.param(["trim", "--formulation", "seed6", "--vehicle", "seed-2006-verbatim",
                  "--aileron", "0.3"], r"no steady turn exists", id="trim-error-seed6-turn"),
    pytest.param(["simulate", "--u0", "0", "--w0", "0", "--out", "out"],
                 r"x0: expected a canopy airspeed above 0\.1 m/s", id="simulation-error"),
    pytest.param(["simulate", "--duration", "0.1", "--out", "a_file"],
                 r"--out: expected a folder, got the existing file 'a_file'", id="out-is-a-file"),
    # polar
    pytest.param(["polar", "--brake-steps", "1"],
                 r"--brake-steps: expected number of brake settings >= 2, got 1",
                 id="polar-one-brake"),
    pytest.param(["polar", "--aileron-steps", "2.5"],
                 r"--aileron-steps: expected an integer \(number of aileron settings\), "
                 r"got '2\.5'", id="polar-aileron-steps-not-int"),
    pytest.param(["polar", "--turn-brake", "1.5"],
                 r"--turn-brake: expected symmetric brake delta_s in \[0, 1\], got 1\.5",
                 id="polar-turn-brake-high"),
    pytest.param(["polar", "--brake", "0.3"], r"unrecognized arguments: --brake 0\.3",
                 id="polar-no-brake-option"),
    pytest.param(["polar", "--vehicle", "no-such-vehicle"], r"expected a built-in vehicle name",
                 id="polar-unknown-vehicle"),
    pytest.param(["polar", "--brake-steps", "2", "--aileron-steps", "2", "--out", "a_file"],
                 r"--out: expected a folder, got the existing file 'a_file'",
                 id="polar-out-is-a-file"),
    pytest.param(["polar", "--formulation", "seed6", "--vehicle", "seed-2006-verbatim", "--munk",
                  "--brake-steps", "2", "--aileron-steps", "2"],
                 r"glide_polar of seed-2006-verbatim \(seed6\): expected a steady glide at "
                 r"delta_s = 0", id="polar-trim-error-seed6-munk"),
    # linearize
    pytest.param(["linearize", "--dt", "0"], r"--dt: expected a positive sample time in s, got 0",
                 id="linearize-dt-zero"),
    pytest.param(["linearize", "--dt", "nan"], r"--dt: expected a finite number",
                 id="linearize-dt-nan"),
    pytest.param(["linearize", "--axes", "stability"], r"--axes: invalid choice: 'stability'",
                 id="linearize-bad-axes"),
    pytest.param(["linearize", "--brake", "2"], r"--brake: expected symmetric brake delta_s",
                 id="linearize-brake-high"),
    pytest.param(["linearize", "--formulation", "seed6", "--vehicle", "seed-2006-verbatim",
                  "--aileron", "0.3"], r"no steady turn exists", id="linearize-trim-error"),
    pytest.param(["linearize", "--vehicle", "negative_mass.toml"],
                 r"mass\.mass: expected a positive value in kg", id="linearize-bad-vehicle"),
    # plan
    pytest.param(["plan", "--target", "ground:0,0,0"],
                 r"the following arguments are required: --release", id="plan-no-release"),
    pytest.param(["plan", "--release", "100,0,200"],
                 r"the following arguments are required: --target", id="plan-no-target"),
    pytest.param(["plan", "--release", "100,0", "--target", "ground:0,0,0"],
                 r"--release: expected 3 comma-separated numbers N,E,U \(m\), got 2 in "
                 r"'100,0'", id="plan-release-two-values"),
    pytest.param(["plan", "--release", "100,nan,200", "--target", "ground:0,0,0"],
                 r"--release: expected finite numbers N,E,U \(m\), got 'nan' in '100,nan,200'",
                 id="plan-release-nan"),
    pytest.param(["plan", "--release", "100,x,200", "--target", "ground:0,0,0"],
                 r"--release: expected numbers N,E,U \(m\), got 'x'", id="plan-release-text"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "roof:0,0,0"],
                 r"--target: expected window:N,E,U,NORMAL_DEG or ground:N,E,U, got 'roof:0,0,0'",
                 id="plan-target-kind"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "0,0,0"],
                 r"--target: expected window:N,E,U,NORMAL_DEG or ground:N,E,U", id="plan-no-kind"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "window:0,0,20"],
                 r"--target: expected 4 comma-separated numbers N,E,U \(m\),NORMAL_DEG after "
                 r"'window:', got 3", id="plan-window-three-values"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "window:0,0,20,nan"],
                 r"--target: expected finite numbers .* got 'nan'", id="plan-window-nan-normal"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "ground:0,0,0,5"],
                 r"--target: expected 3 comma-separated numbers N,E,U \(m\) after 'ground:', "
                 r"got 4", id="plan-ground-four-values"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "ground:0,0,0",
                  "--wind-speed", "-1"],
                 r"--wind-speed: expected wind speed in m/s in \[0, inf\], got -1",
                 id="plan-wind-negative"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "ground:0,0,0",
                  "--wind-from", "400"],
                 r"--wind-from: expected wind direction in deg in \[0, 360\], got 400",
                 id="plan-wind-from-range"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "ground:0,0,0",
                  "--heading", "nan"], r"--heading: expected a finite number",
                 id="plan-heading-nan"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "ground:0,0,0",
                  "--margin", "0.6"], r"--margin: expected glide margin in \[0, 0\.49\]",
                 id="plan-margin"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "ground:0,0,0",
                  "--final-length", "0"], r"--final-length: expected a positive final length",
                 id="plan-final-length"),
    pytest.param(["plan", "--release", "3000,0,100", "--target", "ground:0,0,0"],
                 r"^target: expected it within reach, got 3000\.0 m away with 100\.0 m of "
                 r"altitude in the wind \[0\.0, 0\.0, 0\.0\] m/s .*; release at least \d+ m "
                 r"higher or \d+ m closer$",
                 id="plan-unreachable"),
    pytest.param(["plan", "--release=-100,0,200", "--target", "window:0,0,20,0"],
                 r"release_position: expected it outside the facade .*got 100\.0 m inside",
                 id="plan-release-inside-building"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "ground:0,0,0",
                  "--wind-speed", "12"],
                 r"wind: expected a horizontal wind below the fastest horizontal airspeed",
                 id="plan-wind-too-strong"),
    pytest.param(["plan", "--release", "100,0,200", "--target", "ground:0,0,0",
                  "--formulation", "seed6", "--vehicle", "seed-2006-verbatim"],
                 r"no steady turn exists", id="plan-seed6-no-turns"),
    pytest.param(["plan", "--release", "200,0,150", "--target", "ground:0,0,0", "--out",
                  "a_file"], r"--out: expected a folder, got the existing file 'a_file'",
                 id="plan-out-is-a-file"),
]


@pytest.mark.parametrize(("argv", "pattern"), ERROR_CASES)
def test_error_is_one_line_and_exit_2(
    argv: list[str], pattern: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == EXIT_ERROR
    message = _one_error_line(capsys)
    assert re.search(pattern, message), f"expected /{pattern}/ in {message!r}"


def test_main_reads_sys_argv(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(sys, "argv", ["mpc-parafoil", "trim", "--brake", "7"])
    assert main() == EXIT_ERROR
    assert "--brake" in _one_error_line(capsys)


@pytest.mark.parametrize("argv", [["--help"], ["simulate", "--help"], ["plan", "--help"],
                                  ["--version"]],
                         ids=["help", "simulate-help", "plan-help", "version"])
def test_help_and_version_exit_0(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == EXIT_OK
    assert "mpc-parafoil" in capsys.readouterr().out


# ------------------------------------------------------------------------------ trim
@pytest.mark.parametrize(
    ("argv", "turning"),
    [
        pytest.param([], False, id="rigid6-glide"),
        pytest.param(["--brake", "0.4", "--aileron", "0.3"], True, id="rigid6-turn"),
        pytest.param(["--formulation", "seed6", "--vehicle", "seed-2006-verbatim"], False,
                     id="seed6-glide"),
    ],
)
def test_trim_json(argv: list[str], turning: bool, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["trim", "--json", *argv]) == EXIT_OK
    point = json.loads(capsys.readouterr().out)
    assert list(point) == TRIM_KEYS
    assert point["residual"] < 1e-9
    assert len(point["x"]) == 12
    assert (abs(point["turn_rate_deg_s"]) > 1.0) is turning
    if turning:
        assert point["turn_rate_deg_s"] > 0.0, "positive delta_a must turn right"


def test_trim_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["trim", "--brake", "0.2"]) == EXIT_OK
    out = capsys.readouterr().out
    for key in TRIM_KEYS:
        assert re.search(rf"(?m)^\s+{key}\s", out), f"row {key} missing from\n{out}"
    assert "m/s" in out


def test_trim_subprocess(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "mpc_parafoil", "trim", "--json"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    point = json.loads(proc.stdout)
    assert list(point) == TRIM_KEYS
    assert point["residual"] < 1e-9


# ------------------------------------------------------------------------------ simulate
def test_simulate_json_writes_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    argv = ["simulate", "--duration", "5", "--json", "--out", str(out)]
    assert main(argv) == EXIT_OK
    captured = capsys.readouterr()
    assert captured.err == ""
    summary = json.loads(captured.out)
    expected = {"trajectory.csv", "trajectory.npz", "summary.json",
                *(f"{name}.png" for name in FIGURE_NAMES)}
    assert {Path(p).name for p in summary["outputs"]} == expected
    assert {p.name for p in out.iterdir()} == expected
    for name in expected:
        assert (out / name).stat().st_size > 0, name
    assert json.loads((out / "summary.json").read_text(encoding="utf-8")) == summary
    assert summary["status"] == "completed"
    assert summary["duration_s"] == pytest.approx(5.0)
    assert summary["vehicle"] == "warg-2006" and summary["formulation"] == "rigid6"
    assert summary["command"].startswith("mpc-parafoil simulate --duration 5")
    traj = Trajectory.from_npz(out / "trajectory.npz")
    assert len(traj) == summary["samples"] == 501
    np.testing.assert_allclose(Trajectory.from_csv(out / "trajectory.csv").x, traj.x,
                               rtol=0, atol=0, err_msg="CSV and npz must hold the same states")
    assert (out / "fig4_10_position.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("argv", "labels"),
    [
        pytest.param([], ["rigid6 (warg-2006)", "seed6 (seed-2006-verbatim)"], id="from-rigid6"),
        pytest.param(["--formulation", "seed6", "--vehicle", "seed-2006-verbatim"],
                     ["seed6 (seed-2006-verbatim)", "rigid6 (warg-2006)"], id="from-seed6"),
    ],
)
def test_simulate_compare(
    argv: list[str], labels: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "cmp"
    assert main(["simulate", "--duration", "3", "--compare", "--json", "--out", str(out),
                 *argv]) == EXIT_OK
    summary = json.loads(capsys.readouterr().out)
    assert list(summary["compare"]) == labels
    for name in FIGURE_NAMES:
        assert (out / f"compare_{name}.png").is_file(), name
    assert Trajectory.from_npz(out / "compare_trajectory.npz").meta["vehicle"] == (
        labels[1].split("(")[1].rstrip(")")
    )


def test_simulate_readable_summary_with_wind(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "wind"
    argv = ["simulate", "--duration", "2", "--dt", "0.02", "--brake", "0.3", "--aileron", "-0.2",
            "--wind", "-2", "1", "0", "--altitude", "50", "--out", str(out)]
    assert main(argv) == EXIT_OK
    text = capsys.readouterr().out
    assert text.startswith("rigid6 on warg-2006: delta_s = 0.3, delta_a = -0.2")
    assert f"wrote 11 files to {out}" in text
    traj = Trajectory.from_npz(out / "trajectory.npz")
    np.testing.assert_allclose(traj.wind[0], [-2.0, 1.0, 0.0], err_msg="wind not passed on")
    np.testing.assert_allclose(traj.u[0], [0.3, -0.2], err_msg="inputs not passed on")
    assert traj.x[0, 2] == 50.0


# ------------------------------------------------------------------------------ polar
def test_polar_json_writes_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "polar"
    argv = ["polar", "--brake-steps", "3", "--aileron-steps", "5", "--turn-brake", "0.5",
            "--json", "--out", str(out)]
    assert main(argv) == EXIT_OK
    captured = capsys.readouterr()
    assert captured.err == ""
    result = json.loads(captured.out)
    assert list(result) == POLAR_KEYS
    assert list(result["limits"]) == POLAR_LIMIT_KEYS
    expected = {"polar.json", *(f"{name}.png" for name in POLAR_FIGURE_NAMES)}
    assert {Path(p).name for p in result["outputs"]} == expected
    assert {p.name for p in out.iterdir()} == expected
    assert json.loads((out / "polar.json").read_text(encoding="utf-8")) == result
    assert result["command"] == "mpc-parafoil " + " ".join(argv)
    assert (result["vehicle"], result["formulation"]) == ("warg-2006", "rigid6")
    assert [r["delta_s"] for r in result["glide_polar"]] == [0.0, 0.5, 1.0]
    assert [r["delta_a"] for r in result["turn_performance"]] == [-1.0, -0.5, 0.0, 0.5, 1.0]
    assert result["turn_brake"] == 0.5 and result["turn_performance_unavailable"] is None
    limits = result["limits"]
    glides = [r["glide_ratio"] for r in result["glide_polar"]]
    assert limits["glide_ratio"] == [min(glides), max(glides)]
    rates = [r["turn_rate_deg_s"] for r in result["turn_performance"]]
    assert rates[-1] == pytest.approx(-rates[0]) and rates[-1] > 10.0
    assert limits["max_turn_rate_deg_s"] == pytest.approx(rates[-1])
    assert result["turn_performance"][2]["turn_radius_m"] is None  # straight glide: no radius
    assert all(r["residual"] < 1e-9 for r in result["glide_polar"] + result["turn_performance"])


def test_polar_seed6_reports_turns_unavailable(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "seed"
    argv = ["polar", "--formulation", "seed6", "--vehicle", "seed-2006-verbatim",
            "--brake-steps", "2", "--aileron-steps", "3", "--out", str(out)]
    assert main([*argv, "--json"]) == EXIT_OK
    result = json.loads(capsys.readouterr().out)
    assert result["turn_performance"] is None
    assert re.search(r"no steady turn exists", result["turn_performance_unavailable"])
    assert result["limits"]["max_turn_rate_deg_s"] is None
    assert {p.name for p in out.iterdir()} == {"polar.json", "polar_speed.png",
                                               "polar_brake.png"}
    assert main(argv) == EXIT_OK
    text = capsys.readouterr().out
    assert "steady turns of seed-2006-verbatim (seed6) at delta_s = 0: unavailable" in text
    assert re.search(r"(?m)^\s+delta_s\s+airspeed\s+horizontal\s+sink\s+glide", text)


def test_polar_tables(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "tables"
    assert main(["polar", "--brake-steps", "2", "--aileron-steps", "3", "--out",
                 str(out)]) == EXIT_OK
    text = capsys.readouterr().out
    assert text.startswith("glide polar of warg-2006 (rigid6), 2 brake settings")
    assert re.search(r"(?m)^\s+delta_a\s+turn rate\s+bank\s+radius\s+sideslip", text)
    # docs/model.md, steady turns: 22.34 deg/s and 24.9 m at delta_s = 0, delta_a = 1
    assert re.search(r"max turn rate 22\.3\d* deg/s, min turn radius 24\.8[5-9]\d* m", text)
    assert f"wrote 4 files to {out}" in text


# ------------------------------------------------------------------------------ linearize
def _spectral_radius(matrix: list[list[float]]) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(np.array(matrix)))))


@pytest.mark.parametrize(
    ("argv", "n_states"),
    [
        pytest.param([], 9, id="body"),
        pytest.param(["--axes", "wind", "--brake", "0.4", "--aileron", "0.3"], 9,
                     id="wind-turn"),
        pytest.param(["--keep-navigation"], 12, id="navigation"),
        pytest.param(["--formulation", "seed6", "--vehicle", "seed-2006-verbatim"], 9,
                     id="seed6"),
    ],
)
def test_linearize_json(argv: list[str], n_states: int,
                        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["linearize", "--json", *argv]) == EXIT_OK
    report = json.loads(capsys.readouterr().out)
    assert list(report) == LINEARIZE_KEYS
    assert len(report["states"]) == n_states and report["inputs"] == ["delta_s", "delta_a"]
    assert np.shape(report["A"]) == (n_states, n_states)
    assert np.shape(report["B"]) == (n_states, 2)
    assert np.shape(report["eigenvalues"]) == (n_states, 2), "one [re, im] pair per eigenvalue"
    names = [m["name"] for m in report["modes"]]
    if "--keep-navigation" not in argv:
        assert names.count("heading integrator") == 1, names


def test_linearize_json_is_linear_report(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["linearize", "--json", "--brake", "0.2", "--aileron", "-0.4", "--axes", "wind"]
    assert main(argv) == EXIT_OK
    printed = json.loads(capsys.readouterr().out)
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    expected = linear_report(linearize(model, trim(model, 0.2, -0.4), "wind"))
    assert printed == json.loads(json.dumps(expected))
    assert [m["name"] for m in printed["modes"]].count("heading integrator") == 1


def test_linearize_dt_adds_discrete_matrices(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["linearize", "--json", "--dt", "0.1", "--aileron", "0.5"]) == EXIT_OK
    report = json.loads(capsys.readouterr().out)
    assert list(report) == [*LINEARIZE_KEYS, "Ad", "Bd", "dt"]
    assert report["dt"] == 0.1
    assert np.shape(report["Ad"]) == (9, 9) and np.shape(report["Bd"]) == (9, 2)
    assert _spectral_radius(report["Ad"]) <= 1.0 + 1e-9
    continuous = np.array(report["eigenvalues"])
    np.testing.assert_allclose(
        np.sort(np.abs(np.linalg.eigvals(np.array(report["Ad"])))),
        np.sort(np.exp(continuous[:, 0] * 0.1)), rtol=1e-9,
        err_msg="|eig(Ad)| = exp(Re(lambda) dt) for a zero-order hold")


def test_linearize_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["linearize", "--dt", "0.05"]) == EXIT_OK
    text = capsys.readouterr().out
    assert text.startswith("linearization of warg-2006 (rigid6) at delta_s = 0, delta_a = 0: "
                           "body axes, 9 states")
    assert re.search(r"(?m)^\s+mode\s+eigenvalue\s+frequency\s+damping\s+time constant\s+"
                     r"top states$", text)
    for name in ("heading integrator", "phugoid", "roll pendulum", "pitch pendulum"):
        assert re.search(rf"(?m)^  {name}\s", text), f"mode {name} missing from\n{text}"
    assert re.search(r"\+/- [0-9.]+j", text), "complex pairs shown as re +/- im j"
    assert "zero-order-hold discretization, dt = 0.05 s" in text
    assert re.search(r"(?m)^  Ad\s+phi\s+theta\s+psi", text)
    assert re.search(r"(?m)^  Bd\s+delta_s\s+delta_a$", text)


# ------------------------------------------------------------------------------ plan
PLAN_KEYS = [
    "vehicle", "formulation", "munk_moment", "target", "wind_m_s", "release", "waypoints", "legs",
    "required_glide_ratios", "segments", "brake_authority", "turns", "totals", "time_s",
    "window_crossing", "command", "outputs",
]


def test_plan_window_json_writes_outputs(tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "plan"
    argv = ["plan", "--release", "250,150,180", "--heading", "170", "--target",
            "window:0,0,20,20", "--wind-speed", "2.24", "--wind-from", "333", "--json", "--out",
            str(out)]
    assert main(argv) == EXIT_OK
    captured = capsys.readouterr()
    assert captured.err == ""
    doc = json.loads(captured.out)
    assert list(doc) == PLAN_KEYS
    expected = {"plan.json", *(f"{name}.png" for name in PLAN_FIGURE_NAMES)}
    assert {Path(p).name for p in doc["outputs"]} == expected
    assert {p.name for p in out.iterdir()} == expected
    assert json.loads((out / "plan.json").read_text(encoding="utf-8")) == doc
    for name in PLAN_FIGURE_NAMES:
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert doc["command"] == "mpc-parafoil " + " ".join(argv)
    assert doc["target"]["kind"] == "window" and doc["target"]["normal_deg"] == 20.0
    a = math.radians(333.0)
    np.testing.assert_allclose(doc["wind_m_s"], [-2.24 * math.cos(a), -2.24 * math.sin(a), 0.0],
                               err_msg="--wind-from is where the wind blows from")
    assert doc["waypoints"][0] == [250.0, 150.0, 180.0]
    crossing = doc["window_crossing"]
    assert crossing["inside"] and abs(crossing["lateral_m"]) < 1e-9
    assert abs(crossing["vertical_m"]) < 1e-9
    assert [s["kind"] for s in doc["segments"]][-2:] == ["final", "final"]
    assert doc["totals"]["drop_m"] == pytest.approx(180.0 - doc["waypoints"][-1][2])
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    env = GlideEnvelope.from_polar(glide_polar(model), turn_performance(model))
    PathDatabase(np.array(doc["waypoints"])).validate(env, doc["wind_m_s"],
                                                      doc["totals"]["margin"])


def test_plan_ground_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ground"
    argv = ["plan", "--release", "150,-100,280", "--heading", "115", "--target", "ground:0,0,0",
            "--margin", "0.04", "--final-length", "80", "--out", str(out)]
    assert main(argv) == EXIT_OK
    text = capsys.readouterr().out
    assert text.startswith("plan for warg-2006 (rigid6): ground target at [0, 0, 0] m; release "
                           "at [150, -100, 280] m heading 115 deg; wind 0 m/s from 270 deg")
    assert re.search(r"(?m)^\s+wp\s+north\s+east\s+up\s+next leg\s+track\s+glide$", text)
    doc = json.loads((out / "plan.json").read_text(encoding="utf-8"))
    rows = re.findall(r"(?m)^\s+(\d+)\s+-?[0-9.]+\s+-?[0-9.]+\s+-?[0-9.]+\s+(\S+)", text)
    assert [int(i) for i, _ in rows] == list(range(len(doc["waypoints"])))
    assert {kind for _, kind in rows} == {"approach", "energy", "final", "-"}
    assert doc["totals"]["margin"] == 0.04
    assert doc["legs"][-1]["length_m"] == pytest.approx(80.0)
    assert "window_crossing" not in doc
    assert f"wrote 3 files to {out}" in text


def test_negative_first_coordinate_needs_no_equals_sign(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    """``--release -125,217,200`` is read as ``--release=-125,217,200``; the result is the same."""
    common = ["--heading", "300", "--target", "ground:0,0,0", "--wind-speed", "3",
              "--wind-from", "300", "--json"]
    assert main(["plan", "--release", "-125,217,200", *common, "--out", str(tmp_path / "a")]) \
        == EXIT_OK
    spaced = json.loads(capsys.readouterr().out)
    assert main(["plan", "--release=-125,217,200", *common, "--out", str(tmp_path / "b")]) \
        == EXIT_OK
    joined = json.loads(capsys.readouterr().out)
    for key in ("release", "waypoints", "legs", "segments", "totals"):
        assert spaced[key] == joined[key], key
    assert _join_negative_lists(["--release", "-1,2,3", "--wind", "-1", "0", "0"]) == \
        ["--release=-1,2,3", "--wind", "-1", "0", "0"]
    assert _join_negative_lists(["--", "-1,2"]) == ["--", "-1,2"]


# ------------------------------------------------------------------------------ vehicles
def test_vehicles_lists_builtins(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["vehicles"]) == EXIT_OK
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == available_vehicles()
    assert {"warg-2006", "seed-2006-verbatim", "snowflake"} <= set(available_vehicles())


def test_vehicles_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["vehicles", "--json"]) == EXIT_OK
    listing = json.loads(capsys.readouterr().out)
    assert list(listing) == available_vehicles()
    assert all(isinstance(d, str) and d for d in listing.values())


# ------------------------------------------------------------------------------ plots API
def _tiny_trajectory(n: int = 3) -> Trajectory:
    x = np.zeros((n, 12))
    x[:, 2] = np.linspace(10.0, 9.0, n)
    air = np.column_stack([np.full(n, 9.0), np.full(n, 0.1), np.zeros(n)])
    return Trajectory(t=np.linspace(0.0, 1.0, n), x=x, u=np.zeros((n, 2)), wind=np.zeros((n, 3)),
                      air=air, meta={"vehicle": "v", "formulation": "f"})


@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        pytest.param(lambda: plot_comparison({}, "figs"), r"expected at least one Trajectory",
                     id="no-trajectories"),
        pytest.param(lambda: plot_comparison({"a": "not a trajectory"}, "figs"),  # type: ignore[dict-item]
                     r"expected a Trajectory, got str", id="not-a-trajectory"),
        pytest.param(lambda: plot_trajectory(_tiny_trajectory(1), "figs"),
                     r"expected at least 2 samples, got 1", id="one-sample"),
        pytest.param(lambda: plot_trajectory(_tiny_trajectory(), "figs", prefix="a/b"),
                     r"prefix: expected a file-name fragment", id="prefix-with-separator"),
        pytest.param(lambda: plot_trajectory(_tiny_trajectory(), "a_file"),
                     r"out_dir: expected a folder", id="out-dir-is-a-file"),
        pytest.param(lambda: plot_plan("a plan", "figs"),  # type: ignore[arg-type]
                     r"plan: expected a Plan, got str", id="plan-not-a-plan"),
    ],
)
def test_plot_errors(call: object, pattern: str) -> None:
    with pytest.raises(PlotError, match=pattern):
        call()  # type: ignore[operator]


def test_plot_trajectory_prefix_and_title(tmp_path: Path) -> None:
    paths = plot_trajectory(_tiny_trajectory(), tmp_path / "figs", prefix="p_", title="T")
    assert [p.name for p in paths] == [f"p_{name}.png" for name in FIGURE_NAMES]
    assert all(p.is_file() for p in paths)
