"""``mpc-parafoil drop``: the JSON keys, the files, the argument errors."""

from __future__ import annotations

import json
import re

import pytest

from mpc_parafoil.cli import main

KEYS = {"controller", "miss_distance_m", "window_lateral_error_m", "window_vertical_error_m",
        "through_window", "mean_solve_time_ms", "max_solve_time_ms", "saturation_fraction",
        "fallback_count"}


def test_drop_json_of_one_controller(tmp_path, capsys) -> None:
    out = tmp_path / "drop"
    assert main(["drop", "--controller", "lmpc", "--json", "--out", str(out)]) == 0
    row = json.loads(capsys.readouterr().out)
    assert KEYS <= set(row)
    assert row["controller"] == "lmpc" and row["through_window"] is True
    assert abs(row["window_lateral_error_m"]) <= 0.5 and abs(row["window_vertical_error_m"]) <= 0.5
    for name in ("drop_3d.png", "drop_top.png", "drop_heading.png", "drop_controls.png",
                 "drop_wind.png", "drop_solver.png", "drop.json"):
        assert (out / name).stat().st_size > 0
    summary = json.loads((out / "drop.json").read_text())
    assert summary["scenario"]["wind_speed_m_s"] == 3.66
    assert summary["plan"]["waypoints"]


def test_drop_of_the_nmpc_through_the_window(tmp_path, capsys) -> None:
    out = tmp_path / "drop"
    assert main(["drop", "--controller", "nmpc", "--json", "--out", str(out)]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["controller"] == "nmpc" and row["through_window"] is True
    # the NMPC commands both brakes: its vertical error is well inside the window
    assert abs(row["window_lateral_error_m"]) <= 0.1, row
    assert abs(row["window_vertical_error_m"]) <= 0.1, row
    assert row["fallback_count"] == 0


@pytest.mark.parametrize(("extra", "match"), [
    (["--controller", "hinf"], r"--controller: invalid choice"),
    (["--wind-speed", "-2"], r"--wind-speed: expected wind speed in m/s >= 0"),
    (["--release-height", "0"], r"--release-height: expected a positive release height"),
    (["--wind-speed", "20"], r"expected a cross-track wind below the horizontal airspeed"),
], ids=["controller", "negative-wind", "zero-height", "too-much-wind"])
def test_drop_argument_errors(tmp_path, capsys, extra: list[str], match: str) -> None:
    code = main(["drop", "--out", str(tmp_path / "x"), *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert re.search(match, err[0]), err[0]


def test_drop_plan_only_prints_the_plan(tmp_path, capsys) -> None:
    out = tmp_path / "drop"
    assert main(["drop", "--plan-only", "--json", "--out", str(out)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert not out.exists()  # nothing flown, nothing written
    assert {"waypoints", "legs", "brake_authority", "turns", "totals"} <= set(doc)
    assert len(doc["brake_authority"]) == len(doc["waypoints"]) - 1
    assert doc["turns"]["turn_rate_deg_s"] <= doc["turns"]["budget"]["controller_rate_deg_s"]
    assert doc["legs"][-1]["kind"] == "final"
