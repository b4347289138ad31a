"""Settings files: the shipped examples are exactly the controllers ``drop`` flies, ``codegen``
defaults to them, and a file's fields replace the defaults (validated, integers as floats)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from mpc_parafoil.codegen.command import load_settings
from mpc_parafoil.errors import SettingsError
from mpc_parafoil.flight.drop import DropScenario
from mpc_parafoil.flight.settings_file import load_settings_file

EXAMPLES = Path(__file__).resolve().parents[1] / "solvers" / "examples"


@pytest.mark.parametrize("name", ["lmpc", "nmpc"])
def test_examples_are_the_drops_controllers(name: str) -> None:
    blocks = load_settings_file(EXAMPLES / f"{name}.toml")
    assert list(blocks) == [name]
    assert blocks[name] == getattr(DropScenario(), name)
    assert load_settings(name, EXAMPLES / f"{name}.toml") == getattr(DropScenario(), name)


def test_example_lmpc_spells_every_field() -> None:
    """Every field of the MPC's settings is in the example, so that it documents them all."""
    import tomllib
    from dataclasses import fields

    table = tomllib.loads((EXAMPLES / "lmpc.toml").read_text())["lmpc"]
    assert set(table) == {f.name for f in fields(DropScenario().lmpc)}


@pytest.mark.parametrize("name", ["lmpc", "nmpc"])
def test_codegen_defaults_to_the_drops_controllers(name: str) -> None:
    settings = load_settings(name, None)
    assert settings == getattr(DropScenario(), name)
    assert (settings.dt, settings.horizon) == (0.25, 20)


def test_fields_replace_the_defaults(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text("[lmpc]\nhorizon = 8\ndt = 1\n[pp]\nbandwidth = 2\n")
    blocks = load_settings_file(path)
    assert blocks["lmpc"] == replace(DropScenario().lmpc, horizon=8, dt=1.0)
    assert isinstance(blocks["lmpc"].dt, float)
    assert blocks["pole_placement"] == replace(DropScenario().pole_placement, bandwidth=2.0)
    # codegen reads its own table and also fields at the top level
    assert load_settings("lmpc", path).horizon == 8
    top = tmp_path / "top.toml"
    top.write_text("horizon = 8\n")
    assert load_settings("lmpc", top) == replace(DropScenario().lmpc, horizon=8)


@pytest.mark.parametrize(("content", "match"), [
    ("[lmpc]\nhorizon = 0\n", r"--settings .*: \[lmpc\] .*horizon"),
    ("[nmpc]\nsolver = 'magic'\n", r"--settings .*: \[nmpc\] .*solver"),
    ("[planner]\nmargin = 'wide'\n", r"--settings .*: \[planner\] .*margin"),
    ("[lmpc\n", r"--settings .*: expected a readable TOML file"),
], ids=["bad-horizon", "bad-solver", "bad-type", "bad-toml"])
def test_bad_values_name_the_file_and_table(tmp_path: Path, content: str, match: str) -> None:
    path = tmp_path / "s.toml"
    path.write_text(content)
    with pytest.raises(SettingsError, match=match):
        load_settings_file(path)
