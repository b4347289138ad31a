"""Determinism of studies: the same seeded study gives a byte-identical ``drops.csv`` when flown
twice in a row in one process, and after a real ``mpc-parafoil study run`` process is killed
(SIGKILL) mid-run and the same command is run again. (Serial against a pool of two workers,
a Dask cluster and a hand-cut journal: tests/test_study_runner.py.)"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from mpc_parafoil.montecarlo.runner import run_study

DROPS = 4  # the tiny study (tests/study_helpers.py): drops 0 and 1 flown, 2 and 3 refused


def test_twice_in_a_row_in_one_process(tiny_reference: Any, tiny_file: Path,
                                       tmp_path: Path) -> None:
    """Nothing a first study leaves in the process (cached models, solver state) changes a
    second one."""
    again = run_study(tiny_file, tmp_path / "again", figures=False)
    assert again.flown == DROPS
    assert (tmp_path / "again" / "drops.csv").read_bytes() == \
        (tiny_reference.out / "drops.csv").read_bytes()


def _complete_lines(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


@pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL")
def test_killed_study_resumes_to_the_same_drops_csv(tiny_reference: Any, tiny_file: Path,
                                                    tmp_path: Path) -> None:
    out = tmp_path / "killed"
    command = [sys.executable, "-m", "mpc_parafoil", "study", "run", str(tiny_file), "--out",
               str(out), "--executor", "serial", "--no-figures"]
    journal = out / "journal.jsonl"
    with (tmp_path / "first.err").open("wb") as err:
        proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=err)
        try:
            deadline = time.monotonic() + 240.0
            while _complete_lines(journal) == 0 and proc.poll() is None:
                assert time.monotonic() < deadline, "no drop was journaled in 240 s"
                time.sleep(0.01)
            os.kill(proc.pid, signal.SIGKILL)  # mid-run: drop 1 takes seconds to fly
        finally:
            proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, (tmp_path / "first.err").read_text()
    done = _complete_lines(journal)
    assert 1 <= done < DROPS, f"{done} drops journaled before the kill"
    assert not (out / "drops.csv").exists()  # written only at the end
    resumed = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    flown = re.search(r"\((\d+) flown now", resumed.stdout)
    assert flown is not None and int(flown.group(1)) == DROPS - done, resumed.stdout
    assert _complete_lines(journal) == DROPS
    assert (out / "drops.csv").read_bytes() == (tiny_reference.out / "drops.csv").read_bytes()
