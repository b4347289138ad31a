"""``mpc-parafoil drop``: the JSON keys, the files, the argument errors."""

from __future__ import annotations

import json
import re

import pytest

from mpc_parafoil.cli.parser import main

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
    replans = summary["results"][0]["replans"]  # each attempt with its reason
    assert isinstance(replans, list)
    assert sum(e["success"] for e in replans) == summary["results"][0]["replan_count"]
    assert all(e["reason"] and e["time_s"] >= 0.0 for e in replans)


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


def test_drop_settings_file_and_shortcuts_are_flown_and_recorded(tmp_path, capsys) -> None:
    """``--settings`` replaces the named fields of the drop's controllers, ``--dt`` then sets
    both MPCs' step; drop.json records every field flown."""
    from dataclasses import asdict

    from mpc_parafoil.flight.drop import DropScenario

    settings = tmp_path / "tuned.toml"
    settings.write_text("[lmpc]\nhorizon = 12\nr_rate = 0.1\n[planner]\nmargin = 0.1\n")
    out = tmp_path / "drop"
    assert main(["drop", "--controller", "lmpc", "--settings", str(settings), "--dt", "0.5",
                 "--json", "--out", str(out)]) == 0
    capsys.readouterr()
    summary = json.loads((out / "drop.json").read_text())
    default = DropScenario()
    expected_lmpc = {**asdict(default.lmpc), "horizon": 12, "r_rate": 0.1, "dt": 0.5}
    assert summary["settings"]["lmpc"] == expected_lmpc
    assert summary["settings"]["nmpc"] == {**asdict(default.nmpc), "dt": 0.5}
    assert summary["settings"]["planner"] == {**asdict(default.planner), "margin": 0.1}
    # JSON has no tuples: compare through a JSON round trip
    assert summary["settings"]["pole_placement"] == json.loads(
        json.dumps(asdict(default.pole_placement)))
    assert summary["settings_file"] == str(settings)


@pytest.mark.parametrize(("content", "extra", "match"), [
    (None, [], r"--settings .*none\.toml: expected a readable TOML file"),
    ("[lqr]\nq = 1\n", [], r"--settings .*: expected tables among \['lmpc', 'nmpc', 'planner', "
                           r"'pp'\], got \[lqr\]"),
    ("[lmpc]\nhorizonn = 3\n", [], r"\[lmpc\] expected fields of LinearMPCSettings .* got "
                                   r"horizonn"),
    ("horizon = 3\n", [], r"expected tables .* got top-level keys horizon"),
    (None, ["--horizon", "0"], r"--horizon: expected horizon in steps >= 1, got 0"),
    (None, ["--dt", "-1"], r"--dt: expected a positive MPC step in s"),
], ids=["missing-file", "unknown-table", "unknown-field", "top-level", "zero-horizon",
        "negative-dt"])
def test_drop_settings_errors_name_the_option(tmp_path, capsys, content: str | None,
                                              extra: list[str], match: str) -> None:
    path = tmp_path / "none.toml"
    if content is not None:
        path.write_text(content)
    argv = ["drop", "--out", str(tmp_path / "x"), *extra]
    if content is not None or not extra:
        argv += ["--settings", str(path)]
    code = main(argv)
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
