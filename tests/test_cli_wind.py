"""``mpc-parafoil simulate`` with wind: mean wind, shear, turbulence, seeds, the wind plot."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from mpc_parafoil.cli.parser import main
from mpc_parafoil.simulation.trajectory import Trajectory

BASE = ["simulate", "--duration", "6", "--json"]


def _run(tmp_path, name: str, *extra: str, capsys) -> tuple[dict, Trajectory]:
    out = tmp_path / name
    code = main([*BASE, "--out", str(out), *extra])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    return summary, Trajectory.from_npz(out / "trajectory.npz")


def test_turbulence_is_reproducible_by_seed(tmp_path, capsys) -> None:
    args = ("--wind-speed", "3", "--wind-from", "270", "--shear", "log",
            "--turbulence", "light")
    s1, a = _run(tmp_path, "a", *args, "--seed", "7", capsys=capsys)
    _, b = _run(tmp_path, "b", *args, "--seed", "7", capsys=capsys)
    _, c = _run(tmp_path, "c", *args, "--seed", "8", capsys=capsys)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.wind, b.wind)
    assert np.max(np.abs(a.wind - c.wind)) > 0.05
    assert any(p.endswith("wind.png") for p in s1["outputs"])
    assert s1["wind"]["turbulence"] == "light" and s1["wind"]["seed"] == 7


def test_mean_wind_from_the_west_blows_east_and_the_release_moves_with_the_air(
    tmp_path, capsys
) -> None:
    _, calm = _run(tmp_path, "calm", capsys=capsys)
    summary, windy = _run(tmp_path, "w", "--wind-speed", "2", "--wind-from", "270",
                          capsys=capsys)
    np.testing.assert_allclose(windy.wind[:, :2], np.tile([0.0, 2.0], (len(windy), 1)),
                               atol=1e-12)
    # released with the air: same air data as in calm air, shifted by wind x time
    np.testing.assert_allclose(windy.air, calm.air, atol=1e-6)
    np.testing.assert_allclose(windy.x[:, 1] - calm.x[:, 1], 2.0 * calm.t, atol=1e-5)
    assert summary["mean_wind_m_s"][1] == pytest.approx(2.0)


@pytest.mark.parametrize(("extra", "match"), [
    (["--wind-speed", "-1"], r"--wind-speed: expected wind speed in m/s >= 0"),
    (["--wind-from", "400"], r"--wind-from: expected wind direction in deg in \[0, 360\]"),
    (["--turbulence", "storm"], r"--turbulence: invalid choice"),
    (["--shear", "cubic"], r"--shear: invalid choice"),
    (["--seed", "-3"], r"--seed: expected seed >= 0"),
    (["--turbulence", "light", "--altitude", "500"], r"release_altitude: expected"),
], ids=["negative-speed", "direction-out-of-range", "unknown-level", "unknown-shear",
        "negative-seed", "above-low-altitude-model"])
def test_wind_argument_errors(tmp_path, capsys, extra: list[str], match: str) -> None:
    code = main(["simulate", "--duration", "2", "--out", str(tmp_path / "x"), *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert err[0].startswith("mpc-parafoil: error:")
    assert re.search(match, err[0]), err[0]
