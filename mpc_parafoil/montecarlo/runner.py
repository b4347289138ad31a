"""Run a study: fly the missing drops on an executor, record each as it lands, then summarise.

:func:`run_study` writes into its output folder:

* ``study.toml`` (a copy of the definition) and ``study.json`` (its fingerprint, ``n`` and
  controllers): a folder holds one study, and a second run with the same definition resumes it;
* ``journal.jsonl``: one line per finished drop, durable before the next is taken
  (:mod:`~mpc_parafoil.montecarlo.journal`);
* ``drops.csv``: one row per drop, every input and deterministic metric, sorted by drop index
  (byte-identical for any executor, worker count or interruption); ``timing.csv``: wall time
  and solve times per drop (these vary from run to run, so they are kept apart);
* ``summary.json``, ``report.md`` and the figures (:mod:`~mpc_parafoil.montecarlo.summary`,
  :mod:`~mpc_parafoil.montecarlo.report`, :mod:`~mpc_parafoil.montecarlo.plots`).
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from concurrent.futures import Executor, Future, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mpc_parafoil.errors import StudyError
from mpc_parafoil.montecarlo.executors import SerialExecutor
from mpc_parafoil.montecarlo.journal import Journal, write_csv
from mpc_parafoil.montecarlo.schema import Study, load_study
from mpc_parafoil.montecarlo.tasks import (
    ID_COLUMNS,
    METRIC_COLUMNS,
    TIMING_COLUMNS,
    DropTask,
    input_columns,
    run_task,
    study_tasks,
    task_inputs,
)

__all__ = ["StudyResult", "open_study_folder", "run_study", "write_outputs"]

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class StudyResult:
    """What :func:`run_study` produced.

    Attributes
    ----------
    study : Study
    out : Path
        The output folder.
    rows : list of dict
        One per drop, by index (inputs, metrics and timing).
    flown : int
        Drops flown by this call (the others came from the journal).
    wall_time_s : float
        Wall time of this call, s.
    summary : dict
        The contents of ``summary.json``.
    outputs : list of Path
        Files written.
    """

    study: Study
    out: Path
    rows: list[dict[str, Any]]
    flown: int
    wall_time_s: float
    summary: dict[str, Any] = field(default_factory=dict)
    outputs: list[Path] = field(default_factory=list)


def open_study_folder(study: Study, out: Path) -> Journal:
    """Create (or re-open) a study's output folder and its journal.

    Parameters
    ----------
    study : Study
    out : Path

    Returns
    -------
    Journal

    Raises
    ------
    StudyError
        If ``out`` is a file, or holds another study (another definition, ``n`` or controller
        set) whose drops would mix with these.
    """
    if out.exists() and not out.is_dir():
        raise StudyError(f"--out: expected a folder, got the existing file {str(out)!r}")
    out.mkdir(parents=True, exist_ok=True)
    meta = {"name": study.name, "fingerprint": study.fingerprint(), "n": study.n,
            "controllers": list(study.labels), "drops": study.n_drops}
    meta_path = out / "study.json"
    if meta_path.exists():
        old = json.loads(meta_path.read_text(encoding="utf-8"))
        if old.get("fingerprint") != meta["fingerprint"]:
            raise StudyError(f"--out {out}: expected a new folder or one holding this study, "
                             f"got one holding study {old.get('name')!r} with n = "
                             f"{old.get('n')}, controllers {old.get('controllers')} (another "
                             f"definition); choose another --out")
    else:
        meta_path.write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    source = Path(study.path)
    copy = out / "study.toml"
    if source.resolve() != copy.resolve():
        shutil.copyfile(source, copy)
    return Journal(out / "journal.jsonl")


def _columns(study: Study, rows: list[dict[str, Any]]) -> list[str]:
    head = [*ID_COLUMNS, *input_columns(study)]
    known = list(METRIC_COLUMNS) if study.kind == "drops" else []
    seen = set(head) | set(known) | set(TIMING_COLUMNS)
    extra: list[str] = []
    for row in rows:
        for key in row:
            if key not in seen and key not in extra:
                extra.append(key)
    if study.kind == "drops":
        extra.sort()
    return head + known + extra


def _full_row(task: DropTask, row: dict[str, Any], kinds: list[str]) -> dict[str, Any]:
    return {**task_inputs(task, kinds), **row}


def write_outputs(study: Study, out: Path, rows: list[dict[str, Any]]) -> list[Path]:
    """Write ``drops.csv`` and ``timing.csv`` from the rows (sorted by index).

    Parameters
    ----------
    study : Study
    out : Path
    rows : list of dict
        Full rows (inputs, metrics, timing).

    Returns
    -------
    list of Path
    """
    rows = sorted(rows, key=lambda r: int(r["index"]))
    drops = write_csv(out / "drops.csv", _columns(study, rows), rows)
    timing = write_csv(out / "timing.csv", ["index", "controller", "status", *TIMING_COLUMNS],
                       rows)
    return [drops, timing]


def _fly(study: Study, journal: Journal, tasks: list[DropTask], todo: list[DropTask],
         kinds: list[str], executor: Executor | None, progress: bool | Progress) -> None:
    """Fly the drops ``todo`` of :func:`run_study` on ``executor``, each journalled as it
    ends; the progress bar or callback counts them among ``tasks``."""
    bar: Any = None
    if progress is True:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), unit="drop",
                   desc=study.name, dynamic_ncols=True)
    pool = executor if executor is not None else SerialExecutor()
    futures: dict[Future[dict[str, Any]], DropTask] = {}

    def record(fut: Future[dict[str, Any]], task: DropTask) -> None:
        journal.append(_full_row(task, fut.result(), kinds))
        if bar is not None:
            bar.update(1)
        elif callable(progress):
            progress(len(journal.rows), len(tasks))

    try:
        if isinstance(pool, SerialExecutor):
            # it flies each drop when submitted: journal it before the next one starts
            for t in todo:
                record(pool.submit(run_task, t), t)
        else:
            futures = {pool.submit(run_task, t): t for t in todo}
            for fut in as_completed(futures):
                record(fut, futures[fut])
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise
    finally:
        if bar is not None:
            bar.close()


def _write_all(study: Study, out_dir: Path, rows: list[dict[str, Any]], flown: int,
               wall: float, command: str, figures: bool
               ) -> tuple[dict[str, Any], list[Path]]:
    """:func:`run_study`'s outputs from the journalled rows: the tables, the summary
    (with the command, the wall time and the drops flown now), figures, the report."""
    from mpc_parafoil.montecarlo.report import write_report
    from mpc_parafoil.montecarlo.summary import summarize

    outputs = write_outputs(study, out_dir, rows)
    summary = summarize(study, rows)
    summary["command"] = command
    summary["wall_time_s"] = wall
    summary["flown_now"] = flown
    summary["drops_per_minute"] = 60.0 * flown / wall if wall > 0 and flown else None
    if figures:
        from mpc_parafoil.montecarlo.plots import plot_study

        outputs += plot_study(study, rows, summary, out_dir)
    outputs += write_report(study, summary, out_dir, outputs)
    return summary, outputs


def run_study(
    study: Study | str | Path,
    out: str | Path,
    executor: Executor | None = None,
    *,
    progress: bool | Progress = False,
    command: str = "",
    figures: bool = True,
) -> StudyResult:
    """Fly every drop of a study not yet in ``out``'s journal, then write all outputs.

    Parameters
    ----------
    study : Study, str or Path
        The study, or its TOML file.
    out : str or Path
        Output folder (created; resumed when it already holds this study).
    executor : concurrent.futures.Executor, optional
        Where the drops are flown (default: in this process, one after the other). The caller
        owns it (shuts it down).
    progress : bool or callable
        ``True``: a tqdm bar on standard error (drops done, rate, time left); a callable is
        called as ``progress(done, total)`` after each drop.
    command : str
        The command line, recorded in ``summary.json`` and ``report.md``.
    figures : bool
        Write the figures (``False`` saves time in tests).

    Returns
    -------
    StudyResult

    Raises
    ------
    StudyError
        If the folder holds another study (see :func:`open_study_folder`).
    """
    if not isinstance(study, Study):
        study = load_study(study)
    out_dir = Path(out)
    journal = open_study_folder(study, out_dir)
    tasks = study_tasks(study)
    kinds = sorted({c.kind for c in study.controllers})
    todo = [t for t in tasks if t.index not in journal.rows]
    t0 = time.perf_counter()
    _fly(study, journal, tasks, todo, kinds, executor, progress)
    wall = time.perf_counter() - t0
    rows = journal.sorted_rows()
    summary, outputs = _write_all(study, out_dir, rows, len(todo), wall, command, figures)
    return StudyResult(study=study, out=out_dir, rows=rows, flown=len(todo), wall_time_s=wall,
                       summary=summary, outputs=outputs)
