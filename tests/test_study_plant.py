"""The ``plant`` key of a study: validation, pairing of seeds across plants, a tiny study flown
against the ``ninedof`` plant, and a ``simulate`` study of a ``ninedof`` model."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from mpc_parafoil.errors import StudyError
from mpc_parafoil.montecarlo.runner import StudyResult, run_study
from mpc_parafoil.montecarlo.schema import PLANTS, load_study
from mpc_parafoil.montecarlo.tasks import DropTask, fly_drop, study_tasks

STUDIES = Path(__file__).resolve().parents[1] / "studies"

# One flown window drop per plant: 30 m up, 65 m out (the shortest reach of the runner's tests).
TINY = """
[study]
name = "tiny_plant"
seed = 7
n = 1

[scenario]
release_height = 30.0
release_distance = 65.0
dispersion = 2.0

[[controllers]]
label = "mpc"
kind = "lmpc"
settings = { dt = 0.5, horizon = 6 }

[grid]
plant = ["rigid6", "ninedof"]

[sample]
wind_from_rel_deg = [-90.0, 90.0]
"""

PAIRED = """
[study]
name = "paired"
seed = 11
n = 3

[scenario]
release_height = 30.0

[[controllers]]
label = "mpc"
kind = "lmpc"

[[controllers]]
label = "pp"
kind = "pp"

[grid]
wind_speed = [0.0, 3.66]
plant = ["rigid6", "ninedof"]

[sample]
wind_from_rel_deg = [-90.0, 0.0, 90.0]
turbulence = ["none", "light"]
release_offset = { uniform = [-5.0, 5.0] }
"""


def _write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ---------------------------------------------------------------------------- schema
@pytest.mark.parametrize(("text", "plants"), [
    (TINY.replace('[grid]\nplant = ["rigid6", "ninedof"]\n', "")
     .replace("[scenario]\n", "[scenario]\nplant = 'ninedof'\n"), {"ninedof"}),
    (TINY, {"rigid6", "ninedof"}),
    (TINY.replace('[grid]\nplant = ["rigid6", "ninedof"]\n', ""), {"rigid6"}),
], ids=["scenario", "grid", "default"])
def test_plant_key_is_accepted(tmp_path: Path, text: str, plants: set[str]) -> None:
    study = load_study(_write(tmp_path, text))
    tasks = study_tasks(study)
    assert {t.plant for t in tasks} == plants
    assert len(tasks) == len(plants)


def test_plant_defaults_to_rigid6() -> None:
    study = load_study(STUDIES / "crosswind.toml")
    assert {t.plant for t in study_tasks(study.with_n(1))} == {"rigid6"}
    assert study.n_drops == 200


@pytest.mark.parametrize(("old", "new", "match"), [
    ('plant = ["rigid6", "ninedof"]', 'plant = ["rigid6", "nine"]',
     r"\[grid\] plant: expected one of \['rigid6', 'ninedof'\], got 'nine'"),
    ('plant = ["rigid6", "ninedof"]', 'plant = ["rigid6", 9]',
     r"\[grid\] plant: expected one of \['rigid6', 'ninedof'\], got 9"),
    ('plant = ["rigid6", "ninedof"]', 'plant = ["rigid6", "rigid6"]',
     r"\[grid\] plant: expected distinct values"),
    ("[scenario]\n", "[scenario]\nplant = 'ninedof'\n",
     r"keys \['plant'\]: expected each key in only one of"),
    ("[scenario]\n", "[scenario]\nplant = 'six'\n",
     r"\[scenario\] plant: expected one of \['rigid6', 'ninedof'\], got 'six'"),
    ("[sample]\n", '[sample]\nplant = ["rigid6", "ninedof"]\n',
     r"\[sample\] plant: expected it in \[scenario\] or \[grid\]"),
    ('plant = ["rigid6", "ninedof"]', 'plants = ["rigid6", "ninedof"]',
     r"unknown key 'plants': expected one of \[.*'plant'.*\]"),
], ids=["unknown-name", "not-a-string", "twice-in-grid", "two-tables", "bad-scenario",
        "in-sample", "misspelt"])
def test_bad_plant_names_file_key_and_allowed(tmp_path: Path, old: str, new: str,
                                              match: str) -> None:
    assert old in TINY
    path = _write(tmp_path, TINY.replace(old, new, 1), "bad.toml")
    with pytest.raises(StudyError, match=match) as info:
        load_study(path)
    assert str(info.value).startswith(f"{path}: ")


def test_drop_task_rejects_an_unknown_plant() -> None:
    with pytest.raises(StudyError, match=r"DropTask.plant: expected one of \['rigid6', "
                                         r"'ninedof'\], got 'seed6'"):
        DropTask(index=0, cell=0, label="mpc", kind="lmpc", replicate=0, seed=0, plant="seed6")
    assert PLANTS == ("rigid6", "ninedof")


# ---------------------------------------------------------------------------- seeds
def test_plants_fly_the_same_seeds_and_draws(tmp_path: Path) -> None:
    study = load_study(_write(tmp_path, PAIRED))
    tasks = study_tasks(study)
    assert len(tasks) == 2 * 2 * 2 * 3
    by_key: dict[tuple[float, str, str, int], DropTask] = {}
    for t in tasks:
        values = dict(t.values)
        assert values["plant"] == t.plant
        by_key[(values["wind_speed"], t.plant, t.label, t.replicate)] = t
    for (wind, plant, label, rep), t in by_key.items():
        if plant != "rigid6":
            continue
        other = by_key[(wind, "ninedof", label, rep)]
        assert other.seed == t.seed, (wind, label, rep)
        drawn = {k: v for k, v in t.values if k != "plant"}
        assert {k: v for k, v in other.values if k != "plant"} == drawn
        assert other.scenario == t.scenario  # the plant is not a scenario field
    # the world still changes with the wind speed, and replicates differ
    seeds = {(w, r): t.seed for (w, _, _, r), t in by_key.items()}
    assert len(set(seeds.values())) == len(seeds) == 2 * 3


def test_shipped_crosswind_ninedof_study() -> None:
    study = load_study(STUDIES / "crosswind_ninedof.toml")
    assert study.labels == ("lmpc", "pp")
    assert study.n_cells == 6 and study.n_drops == 72
    tasks = study_tasks(study)
    assert {t.plant for t in tasks} == {"rigid6", "ninedof"}
    half = len(tasks) // 2  # plant is the first (slowest) grid axis
    for a, b in zip(tasks[:half], tasks[half:], strict=True):
        assert (a.plant, b.plant) == ("rigid6", "ninedof")
        assert (a.label, a.replicate, a.seed, a.scenario) == (b.label, b.replicate, b.seed,
                                                               b.scenario)
    assert all(t.scenario is not None and t.scenario.sensors == "perfect"
               and t.scenario.target == "window" for t in tasks)


# ---------------------------------------------------------------------------- flying
@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> StudyResult:
    """The tiny study flown serially: one drop on each plant, same seed."""
    path = tmp_path_factory.mktemp("plant") / "tiny.toml"
    path.write_text(TINY, encoding="utf-8")
    return run_study(path, path.parent / "out", figures=False)


def test_tiny_study_flies_the_ninedof_plant(tiny: StudyResult) -> None:
    rows = tiny.rows
    assert [(r["index"], r["plant"], r["status"]) for r in rows] == [
        (0, "rigid6", "ok"), (1, "ninedof", "ok")]
    assert rows[0]["seed"] == rows[1]["seed"]
    assert rows[0]["wind_from_rel_deg"] == rows[1]["wind_from_rel_deg"]
    for r in rows:
        assert np.isfinite(r["miss_distance_m"]) and r["miss_distance_m"] < 5.0, r
    # the two plants fly different dynamics from the same release
    assert rows[0]["miss_distance_m"] != rows[1]["miss_distance_m"]
    with (tiny.out / "drops.csv").open(encoding="utf-8", newline="") as fh:
        table = list(csv.DictReader(fh))
    assert [r["plant"] for r in table] == ["rigid6", "ninedof"]
    by_plant = tiny.summary["by_factor"]["plant"]
    assert set(by_plant) == {"rigid6", "ninedof"}
    assert [by_plant[p]["mpc"]["n"] for p in ("rigid6", "ninedof")] == [1, 1]


def test_fly_drop_integrates_the_two_body_plant(tiny: StudyResult) -> None:
    task = study_tasks(tiny.study)[1]
    assert task.plant == "ninedof"
    row, result = fly_drop(task)
    assert result is not None and result.log.plant_x is not None
    assert result.log.plant_x.shape[1] == 18 and result.log.x.shape[1] == 12
    recorded = tiny.rows[1]
    assert row["miss_distance_m"] == recorded["miss_distance_m"]  # deterministic replay


def test_simulate_study_of_a_ninedof_model(tmp_path: Path) -> None:
    text = """
[study]
name = "sim9"
kind = "simulate"

[[models]]
label = "ninedof"
formulation = "ninedof"

[[cases]]
name = "glide"
duration = 0.5
"""
    result = run_study(_write(tmp_path, text), tmp_path / "out", figures=False)
    (row,) = result.rows
    assert row["status"] == "ok" and row["end"] == "completed"
