"""Study definitions: loading the shipped studies, every validation branch, seeds, statistics."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mpc_parafoil.errors import StudyError
from mpc_parafoil.montecarlo.journal import Journal, format_value
from mpc_parafoil.montecarlo.schema import load_study
from mpc_parafoil.montecarlo.stats import (
    bootstrap_quantile,
    paired_quantile_difference,
    wilson_interval,
)
from mpc_parafoil.montecarlo.tasks import cell_values, study_tasks

STUDIES = Path(__file__).resolve().parents[1] / "studies"

BASE = """
[study]
name = "t"
seed = 7
n = 2

[scenario]
release_height = 30.0

[[controllers]]
label = "mpc"
kind = "lmpc"
settings = { dt = 0.5, horizon = 6 }

[[controllers]]
label = "pp"
kind = "pp"

[grid]
wind_speed = [0.0, 3.66]
"lmpc.horizon_s" = [3.0, 6.0]

[sample]
wind_from_rel_deg = [-90.0, 90.0]
turbulence = ["none", "light"]
"""


def _write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ---------------------------------------------------------------------------- shipped studies
@pytest.mark.parametrize(("name", "cells", "drops", "labels"), [
    ("crosswind", 10, 200, ("lmpc", "pp")),
    ("horizon_tuning", 27, 216, ("lmpc",)),
    ("seed_replication", 2, 4, ("seed6", "rigid6")),
], ids=["crosswind", "horizon_tuning", "seed_replication"])
def test_shipped_studies_load(name: str, cells: int, drops: int, labels: tuple[str, ...]) -> None:
    study = load_study(STUDIES / f"{name}.toml")
    assert study.n_cells == cells
    assert study.n_drops == drops
    assert study.labels == labels
    assert len(study_tasks(study)) == drops


def test_tuning_grid_maps_to_settings() -> None:
    """horizon_s / dt steps and q_heading = ratio * r_input, over the 27 cells."""
    tasks = study_tasks(load_study(STUDIES / "horizon_tuning.toml"))
    seen = {(t.scenario.lmpc.dt, t.scenario.lmpc.horizon, t.scenario.lmpc.q_heading)
            for t in tasks if t.scenario is not None}
    assert len(seen) == 27
    assert (0.25, 48, 5.0) in seen  # 12 s at 0.25 s, ratio 500 x r_input 0.01
    assert (1.0, 3, 0.2) in seen    # 3 s at 1 s, ratio 20 x 0.01
    # controller-only axes: every cell flies the same 8 seeds (common random numbers)
    assert len({t.seed for t in tasks}) == 8


def test_crosswind_pairs_controllers_and_draws_factors() -> None:
    tasks = study_tasks(load_study(STUDIES / "crosswind.toml"))
    by_key = {(t.cell, t.label, t.replicate): t for t in tasks}
    for cell in range(10):
        for rep in range(10):
            a, b = by_key[(cell, "lmpc", rep)], by_key[(cell, "pp", rep)]
            assert a.seed == b.seed
            assert a.values == b.values
    assert tasks[0].index == 0 and tasks[-1].index == 199
    assert {dict(t.values)["turbulence"] for t in tasks} == {"none", "light", "moderate"}


# ---------------------------------------------------------------------------- seeds and cells
def test_seeds_follow_the_master_seed_and_position(tmp_path: Path) -> None:
    study = load_study(_write(tmp_path, BASE))
    tasks = study_tasks(study)
    assert study.n_cells == 4 and len(tasks) == 16
    assert cell_values(study, 0) == {"wind_speed": 0.0, "lmpc.horizon_s": 3.0}
    assert cell_values(study, 3) == {"wind_speed": 3.66, "lmpc.horizon_s": 6.0}
    # index = (cell * controllers + controller) * n + replicate
    t = tasks[(3 * 2 + 1) * 2 + 1]
    assert (t.cell, t.label, t.replicate) == (3, "pp", 1)
    # cell 3 is world cell 1 (only wind_speed changes the world); its replicate 1:
    rng = np.random.default_rng(np.random.SeedSequence(7, spawn_key=(1, 1)))
    assert t.seed == int(rng.integers(0, 2**31 - 1))
    assert t.scenario is not None and t.scenario.seed == t.seed
    assert tasks[0].seed == 1821892126  # SeedSequence(7, spawn_key=(0, 0)), first draw
    # --n changes nothing about the first replicates
    fewer = study_tasks(study.with_n(1))
    assert [x.seed for x in fewer if x.cell == 3] == [tasks[12].seed, tasks[14].seed]


def test_derived_keys(tmp_path: Path) -> None:
    tasks = study_tasks(load_study(_write(tmp_path, BASE)))
    mpc = [t for t in tasks if t.label == "mpc"]
    assert {t.scenario.lmpc.horizon for t in mpc if t.scenario} == {6, 12}  # 3 s, 6 s at 0.5 s
    for t in tasks:
        assert t.scenario is not None
        rel = dict(t.values)["wind_from_rel_deg"]
        # facade normal 180 deg: the approach flies north, so -90 (left) is a west wind
        assert t.scenario.wind_from_deg == {-90.0: 270.0, 90.0: 90.0}[rel]


# ---------------------------------------------------------------------------- validation
BAD = [
    ("kind = \"lmpc\"", "kind = \"mpc9\"", r"controllers\[0\]\.kind: expected one of \['lmpc', "
     r"'pp'"),
    ("[scenario]", "[scenario]\nvehicle = \"no-such\"",
     r"\[scenario\] vehicle: expected a built-in vehicle, one of \[.*'warg-2006'"),
    ("[scenario]", "[scenario]\nwind_sped = 1.0",
     r"\[scenario\] unknown key 'wind_sped': expected one of \[.*'wind_speed'"),
    ("[grid]", "[gird]", r"\[top level\] unknown key 'gird': expected one of \[.*'grid'"),
    ("horizon = 6 }", "horizon = 6, q_head = 1.0 }",
     r"controllers\[0\]\.settings unknown key 'q_head': expected a field of LinearMPCSettings"),
    ("turbulence = [\"none\", \"light\"]", "turbulence = [\"none\", \"strong\"]",
     r"\[sample\] turbulence: expected one of \['none', 'light', 'moderate', 'severe'\], "
     r"got 'strong'"),
    ("wind_speed = [0.0, 3.66]", "wind_speed = [0.0, -1.0]",
     r"cell \{'wind_speed': -1.0.*wind_speed: expected a finite value >= 0, got -1.0"),
    ("[3.0, 6.0]", "[3.0, 6.25]", r"lmpc\.horizon_s: expected a whole number .* of steps of "
     r"dt = 0.5 s, got 6.25 s"),
    ("release_height = 30.0", "release_height = 30.0\nwind_speed = 2.0",
     r"keys \['wind_speed'\]: expected each key in only one of"),
    ("\"lmpc.horizon_s\"", "\"nmpcx.horizon\"", r"key 'nmpcx.horizon': expected a prefix in "
     r"\['lmpc', 'planner', 'pp'\]"),
    ("n = 2", "n = 0", r"\[study\] seed / n: expected seed >= 0 and n in \[1, 1000000\]"),
    ("n = 2", "n = 1000001", r"\[study\] seed / n: expected seed >= 0 and n in \[1, 1000000\]"),
    ("wind_speed = [0.0, 3.66]", "wind_speed = \"fast\"",
     r"\[grid\] wind_speed: expected a non-empty array of values, got 'fast'"),
    ("wind_speed = [0.0, 3.66]", "wind_speed = [0.0, true]",
     r"\[grid\] wind_speed: expected a finite number, got True"),
    ("[sample]", "[choose]\nmetric = \"speed\"\n[sample]",
     r"\[choose\] metric: expected one of \['cep50_m'"),
    ("label = \"pp\"", "label = \"mpc\"", r"controllers\[1\]\.label: expected a label used once"),
]


@pytest.mark.parametrize(("old", "new", "match"), BAD,
                         ids=[m[0:40] for _, _, m in BAD])
def test_bad_study_names_file_key_and_allowed(tmp_path: Path, old: str, new: str,
                                              match: str) -> None:
    assert old in BASE
    path = _write(tmp_path, BASE.replace(old, new, 1), "bad_study.toml")
    with pytest.raises(StudyError, match=match) as info:
        load_study(path)
    assert str(path) in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(("text", "match"), [
    ("[study\nname = 1", r"expected valid TOML"),
    ("[study]\nkind = \"replay\"", r"\[study\] kind: expected one of \['drops', 'simulate'\]"),
    ("[study]\nkind = \"simulate\"\n[[models]]\nformulation = \"tendof\"",
     r"models\[0\]\.formulation: expected one of \[.*'seed6'.*\], got 'tendof'"),
    ("[study]\nkind = \"simulate\"\n[[models]]\nformulation = \"seed6\"\n[[cases]]\n"
     "duration = 5.0\ninputs = [[0.0, 2.0, 0.0]]", r"cases\[0\]\.inputs: expected"),
    ("[study]\n[[controllers]]\nkind = \"lmpc\"\n[scenario]\nseed = 3",
     r"\[scenario\] unknown key 'seed'"),
], ids=["toml", "kind", "formulation", "inputs", "seed-by-hand"])
def test_bad_files(tmp_path: Path, text: str, match: str) -> None:
    with pytest.raises(StudyError, match=match):
        load_study(_write(tmp_path, text))


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(StudyError, match=r"nope\.toml: expected a readable study file"):
        load_study(tmp_path / "nope.toml")


def test_with_controllers_rejects_unknown(tmp_path: Path) -> None:
    study = load_study(_write(tmp_path, BASE))
    assert study.with_controllers(["pp"]).labels == ("pp",)
    assert study.with_controllers(["pp"]).fingerprint() != study.fingerprint()
    with pytest.raises(StudyError, match=r"controller 'nmpc': expected one of \['mpc', 'pp'\]"):
        study.with_controllers(["nmpc"])


# ---------------------------------------------------------------------------- statistics
@pytest.mark.parametrize(("hits", "n", "low", "high"), [
    (8, 10, 0.4901624715, 0.9433178486),
    (0, 10, 0.0, 0.2775327999),
    (1, 1, 0.2065493144, 1.0),
    (10, 10, 0.7224672001, 1.0),
    (50, 100, 0.4038315304, 0.5961684696),
], ids=["8of10", "0of10", "1of1", "10of10", "50of100"])
def test_wilson_interval(hits: int, n: int, low: float, high: float) -> None:
    assert_allclose(wilson_interval(hits, n), (low, high), atol=1e-9,
                    err_msg=f"Wilson {hits}/{n}")


def test_wilson_rejects_bad_counts() -> None:
    with pytest.raises(StudyError, match=r"expected 0 <= hits <= n, got hits = 3, n = 2"):
        wilson_interval(3, 2)
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_bootstrap_is_seeded() -> None:
    x = np.arange(1.0, 11.0)
    assert bootstrap_quantile(x, 0.5, seed=0) == (5.5, 3.0, 8.0)
    est, lo, hi = bootstrap_quantile(x, 0.9, seed=0)
    assert_allclose((est, lo, hi), (9.1, 6.2, 10.0), atol=1e-12)
    assert bootstrap_quantile(x, 0.9, seed=0) == (est, lo, hi)
    diff, dlo, dhi = paired_quantile_difference(x, x + 1.0, 0.5, seed=3)
    assert_allclose((diff, dlo, dhi), (-1.0, -1.0, -1.0), atol=1e-12)


# ---------------------------------------------------------------------------- journal
def test_journal_drops_a_cut_line_and_formats(tmp_path: Path) -> None:
    path = tmp_path / "journal.jsonl"
    journal = Journal(path)
    journal.append({"index": 1, "x": 0.1 + 0.2, "m": float("nan")})
    journal.append({"index": 0, "x": -0.0, "m": 2})
    with path.open("a", encoding="utf-8") as fh:
        fh.write('{"index": 2, "x"')  # an interruption mid-line
    again = Journal(path)
    assert sorted(again.rows) == [0, 1]
    assert math.isnan(again.rows[1]["m"])
    assert path.read_text(encoding="utf-8").endswith("}\n")
    assert [format_value(v) for v in (0.1 + 0.2, -0.0, float("nan"), True, 3, None, "a")] == \
        ["0.3", "0", "", "true", "3", "", "a"]


def test_nmpc_settings_table(tmp_path: Path) -> None:
    from mpc_parafoil.flight import drop

    if "nmpc" not in drop.CONTROLLERS:
        pytest.skip("no nmpc controller in this checkout")
    text = BASE.replace('label = "pp"\nkind = "pp"', 'label = "nmpc"\nkind = "nmpc"\n'
                        'settings = { horizon = 12, solver = "sqp" }')
    tasks = study_tasks(load_study(_write(tmp_path, text)))
    nmpc = [t.scenario.nmpc for t in tasks if t.label == "nmpc" and t.scenario is not None]
    assert len(nmpc) == 8 and {(s.horizon, s.solver) for s in nmpc} == {(12, "sqp")}
    bad = text.replace('solver = "sqp"', 'solver = "newton"')
    with pytest.raises(StudyError, match=r"controllers\[1\]\.settings\.solver: expected one of "
                                         r"\['rti', 'sqp', 'ipopt'\], got 'newton'"):
        load_study(_write(tmp_path, bad, "bad.toml"))
