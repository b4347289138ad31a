"""The study runner: outputs, identical drops.csv across executors and interruptions, replay,
the ``study`` command line, and a ``simulate`` study."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from study_helpers import TINY

from mpc_parafoil.errors import StudyError
from mpc_parafoil.montecarlo.command import main
from mpc_parafoil.montecarlo.executors import open_executor
from mpc_parafoil.montecarlo.runner import StudyResult, run_study
from mpc_parafoil.montecarlo.schema import load_study

SIMULATE = """
[study]
name = "sim"
kind = "simulate"

[simulate]
altitude = 200.0
dt = 0.01

[[models]]
label = "seed6"
vehicle = "seed-2006-verbatim"
formulation = "seed6"

[[models]]
label = "rigid6"
formulation = "rigid6"

[[cases]]
name = "no_control"
duration = 1.0
figures = ["4.9"]

[[cases]]
name = "braking"
duration = 1.0
inputs = [[0.0, 1.0, 0.0]]
"""


@pytest.fixture(scope="module")
def reference(tiny_reference: StudyResult) -> StudyResult:
    """The tiny study flown serially in this process, with figures (tests/conftest.py)."""
    return tiny_reference


def test_reference_outputs(reference: StudyResult) -> None:
    out = reference.out
    s = reference.summary
    assert s["status_counts"] == {"guidance_error": 2, "ok": 2}
    assert reference.flown == 4
    for name in ("drops.csv", "timing.csv", "summary.json", "report.md", "journal.jsonl",
                 "study.toml", "study.json", "miss_scatter.png", "cep_hit_rate.png",
                 "control_effort.png", "solve_time.png"):
        assert (out / name).is_file(), name
    lines = (out / "drops.csv").read_text(encoding="utf-8").splitlines()
    assert len(lines) == 5
    assert lines[0].startswith("index,cell,controller,kind,replicate,seed,status,error,")
    assert "mean_solve_time_ms" not in lines[0]  # wall-clock numbers live in timing.csv
    assert [line.split(",")[0] for line in lines[1:]] == ["0", "1", "2", "3"]
    rows = {r["index"]: r for r in reference.rows}
    assert rows[0]["seed"] == rows[1]["seed"] == 1821892126  # both controllers, same seed
    assert rows[2]["status"] == rows[3]["status"] == "guidance_error"
    assert "expected it within reach" in rows[2]["error"]
    # per controller and cell: the statistics of the one flown drop
    for cell in s["cells"]:
        if cell["cell"] == 1:
            assert (cell["n"], cell["n_guidance_error"]) == (0, 1)
            assert cell["cep50_m"] is None or math.isnan(cell["cep50_m"])
            continue
        row = rows[0 if cell["controller"] == "mpc" else 1]
        assert cell["n"] == 1
        assert_allclose([cell["cep50_m"], cell["cep90_m"]], [row["miss_distance_m"]] * 2,
                        rtol=0, atol=1e-12)
        assert cell["hit_rate"] == float(row["through_window"])
        assert_allclose(cell["hit_rate_ci95"], [0.2065493144, 1.0] if row["through_window"]
                        else [0.0, 0.7934506856], atol=1e-9)
        assert cell["mean_solve_time_ms"] == row["mean_solve_time_ms"]
    assert s["comparisons"][0]["pairs"] == 1 and s["comparisons"][0]["winner"] is None
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "test serial" in report and "## Who wins where" in report
    assert json.loads((out / "summary.json").read_text())["command"] == "test serial"


def test_process_pool_gives_identical_drops_csv(reference: StudyResult, tiny_file: Path,
                                                tmp_path: Path) -> None:
    with open_executor("process", 2) as pool:
        result = run_study(tiny_file, tmp_path / "pool", pool, figures=False)
    assert result.flown == 4
    assert (tmp_path / "pool" / "drops.csv").read_bytes() == \
        (reference.out / "drops.csv").read_bytes()


def test_dask_cluster_gives_identical_drops_csv(reference: StudyResult, tiny_file: Path,
                                                tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        address = cluster.scheduler_address.removeprefix("tcp://")
        with open_executor(f"dask://{address}") as executor:  # as --executor dask://HOST:PORT
            result = run_study(tiny_file, tmp_path / "dask", executor, figures=False)
    assert result.flown == 4
    assert (tmp_path / "dask" / "drops.csv").read_bytes() == \
        (reference.out / "drops.csv").read_bytes()


def test_interrupted_study_resumes(reference: StudyResult, tiny_file: Path,
                                   tmp_path: Path) -> None:
    """A journal cut after two drops (and mid-line) resumes with the two missing drops."""
    out = tmp_path / "resumed"
    out.mkdir()
    shutil.copy(reference.out / "study.json", out / "study.json")
    lines = (reference.out / "journal.jsonl").read_text(encoding="utf-8").splitlines()
    cut = [line for line in lines if json.loads(line)["index"] in (0, 3)]
    (out / "journal.jsonl").write_text("\n".join(cut) + "\n" + lines[1][:50],
                                       encoding="utf-8")
    result = run_study(tiny_file, out, figures=False)
    assert result.flown == 2
    assert (out / "drops.csv").read_bytes() == (reference.out / "drops.csv").read_bytes()
    # nothing left: a third run flies nothing and rewrites the same file
    again = run_study(tiny_file, out, figures=False)
    assert again.flown == 0
    assert (out / "drops.csv").read_bytes() == (reference.out / "drops.csv").read_bytes()


def test_folder_of_another_study_is_refused(reference: StudyResult, tiny_file: Path) -> None:
    with pytest.raises(StudyError, match=r"holding study 'tiny' with n = 1, controllers "
                                         r"\['mpc', 'pp'\].*choose another --out"):
        run_study(load_study(tiny_file).with_n(2), reference.out)


def test_replay_reflies_one_drop(reference: StudyResult, capsys: pytest.CaptureFixture[str],
                                 tmp_path: Path) -> None:
    out = tmp_path / "replay"
    code = main(["study", "replay", str(reference.out), "--drop", "1", "--out", str(out),
                 "--json"])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert report["matches_recorded"] is True
    assert report["controller"] == "pp" and report["seed"] == 1821892126
    assert report["row"]["miss_distance_m"] == reference.rows[1]["miss_distance_m"]
    assert sorted(p.name for p in out.glob("*.png")) == [
        "drop_3d.png", "drop_controls.png", "drop_heading.png", "drop_solver.png",
        "drop_top.png", "drop_wind.png"]
    assert main(["study", "replay", str(reference.out), "--drop", "4"]) == 2
    assert "--drop: expected an index in [0, 3], got 4" in capsys.readouterr().err


def test_cli_json_summary(reference: StudyResult, tiny_file: Path,
                          capsys: pytest.CaptureFixture[str]) -> None:
    """Re-running into a finished folder flies nothing and prints the same statistics."""
    code = main(["study", "run", str(tiny_file), "--out", str(reference.out), "--executor",
                 "serial", "--no-figures", "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["flown_now"] == 0
    assert summary["command"].startswith("mpc-parafoil study run ")
    assert "--json" in summary["command"]
    for cell, ref in zip(summary["cells"], reference.summary["cells"], strict=True):
        for key in ("n", "cep50_m", "cep90_m", "hit_rate", "mean_solve_time_ms"):
            assert key in cell
            a, b = cell[key], ref[key]
            assert (a is None and (b is None or math.isnan(b))) or a == b, key


@pytest.mark.parametrize(("args", "match"), [
    (["--n", "0"], r"argument --n: expected drops per cell >= 1, got 0"),
    (["--executor", "mpi://x"], r"--executor: expected 'process', 'serial' or dask://HOST:PORT"),
    (["--controller", "nmpc"], r"controller 'nmpc': expected one of \['mpc', 'pp'\]"),
], ids=["n", "executor", "controller"])
def test_cli_errors(tiny_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                    args: list[str], match: str) -> None:
    code = main(["study", "run", str(tiny_file), "--out", str(tmp_path / "o"), *args])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("mpc-parafoil: error: ") and err.count("\n") == 1
    assert __import__("re").search(match, err), err


def test_cli_bad_study_fails_before_any_drop(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.replace('kind = "pp"', 'kind = "bang-bang"'), encoding="utf-8")
    code = main(["study", "run", str(bad), "--out", str(tmp_path / "never")])
    err = capsys.readouterr().err
    assert code == 2
    assert f"{bad}: controllers[1].kind: expected one of ['lmpc', 'pp'" in err
    assert "got 'bang-bang'" in err
    assert not (tmp_path / "never").exists()


def test_simulate_study(tmp_path: Path) -> None:
    path = tmp_path / "sim.toml"
    path.write_text(SIMULATE, encoding="utf-8")
    result = run_study(path, tmp_path / "out", figures=False)  # the overlays are plots.py's
    rows = result.rows
    assert [(r["cell"], r["controller"]) for r in rows] == [
        (0, "seed6"), (0, "rigid6"), (1, "seed6"), (1, "rigid6")]
    assert_allclose([r["duration_s"] for r in rows], 1.0, atol=1e-9)
    assert [r["inputs"] for r in rows] == ["", "", "0.0 1.0 0.0", "0.0 1.0 0.0"]
    names = {p.name for p in result.outputs}
    assert {"drops.csv", "timing.csv", "summary.json", "report.md"} <= names
    flights = result.summary["flights"]
    assert len(flights) == 4 and all(f["end"] == "completed" for f in flights)
    assert np.isfinite([f["final_airspeed_m_s"] for f in flights]).all()


@pytest.mark.slow  # flies two drops
def test_cli_out_defaults_to_results_and_the_answer_is_printed(
        tiny_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    import json

    monkeypatch.chdir(tmp_path)
    code = main(["study", "run", str(tiny_file), "--controller", "pp", "--executor", "serial",
                 "--no-figures"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    summary = json.loads((tmp_path / "results" / "tiny" / "summary.json").read_text())
    assert summary["answer"]["best"]["controller"] == "pp"
    out = captured.out.splitlines()
    assert "answer:" in out
    assert any(line.startswith("  best: pp") for line in out)
    # the other cell was refused by the planner: nothing to compare the best with
    assert summary["answer"]["runner_up"] is None and not summary["answer"]["warnings"]
