"""``mpc-parafoil study``: run a study from its TOML file, or re-fly one of its drops.

``study run FILE --out DIR [--n N] [--workers K] [--executor SPEC] [--controller LABEL]
[--json]``
    Fly every drop of the study not yet in ``DIR`` (a second run resumes an interrupted one),
    with a progress bar on standard error, then write ``drops.csv``, ``timing.csv``,
    ``summary.json``, ``report.md`` and the figures; ``--json`` prints the summary.
``study replay DIR --drop INDEX [--out DIR2] [--json]``
    Re-fly one drop of a study folder from its index alone and write its figures
    (:func:`~mpc_parafoil.plots.flight.plot_drop`), checking that the metrics match
    ``drops.csv``.

:func:`add_parser` adds the subcommand to the program's parser; the handler is :func:`run`.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mpc_parafoil._argtypes import PROG, Parser, UsageError, count, fail
from mpc_parafoil.errors import MpcParafoilError, StudyError
from mpc_parafoil.jsonio import print_json, to_json

__all__ = ["add_parser", "main", "run"]

EXIT_INTERRUPTED = 130


def add_parser(subparsers: Any) -> None:
    """Add ``study`` (with ``run`` and ``replay``) to a program's subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers(...)``; the new parsers are of the same class as the
        program's (so that usage errors are reported the same way).
    """
    study = subparsers.add_parser(
        "study", help="Monte Carlo studies from TOML definitions (run, replay)",
        description="Run a study defined in a TOML file (see studies/ and docs/studies.md), "
                    "or re-fly one of its drops.")
    actions = study.add_subparsers(dest="study_command", metavar="ACTION", required=True)
    run_p = actions.add_parser(
        "run", help="fly a study's drops (resumes an interrupted run) and write its results",
        description="Fly every drop of a study not yet recorded in --out, then write "
                    "drops.csv, timing.csv, summary.json, report.md and the figures.")
    run_p.add_argument("file", type=Path, metavar="STUDY.toml", help="study definition")
    run_p.add_argument("--out", type=Path, default=None, metavar="DIR",
                       help="output folder (one study per folder; re-running resumes; "
                            "default results/<study name>)")
    run_p.add_argument("--n", type=count("drops per cell", 1), default=None, metavar="N",
                       help="drops per controller and cell instead of the file's n")
    run_p.add_argument("--workers", type=count("number of workers", 1),
                       default=os.cpu_count() or 1, metavar="K",
                       help="worker processes of the local pool (default: the CPU count)")
    run_p.add_argument("--executor", default="process", metavar="SPEC",
                       help="process (default: a local process pool), serial (this process) "
                            "or dask://HOST:PORT (a running Dask scheduler; needs the 'dask' "
                            "extra)")
    run_p.add_argument("--controller", action="append", default=None, metavar="LABEL",
                       help="fly only this controller of the study (repeatable)")
    run_p.add_argument("--no-figures", action="store_true", help="skip the figures")
    run_p.add_argument("--json", action="store_true", help="print the summary as JSON")
    run_p.set_defaults(handler=run)
    rep = actions.add_parser(
        "replay", help="re-fly one drop of a study folder and write its figures",
        description="Re-fly one drop from its index (its seed follows from the master seed) "
                    "and write its figures; checks the metrics against drops.csv.")
    rep.add_argument("folder", type=Path, metavar="DIR", help="a folder written by 'study run'")
    rep.add_argument("--drop", type=count("drop index", 0), required=True, metavar="INDEX",
                     help="the drop's index (column 'index' of drops.csv)")
    rep.add_argument("--out", type=Path, default=None, metavar="DIR",
                     help="where to write the figures (default DIR/replay/drop_INDEX)")
    rep.add_argument("--json", action="store_true", help="print the re-flown row as JSON")
    rep.set_defaults(handler=run)


def _run(args: argparse.Namespace, command: str) -> int:
    from mpc_parafoil.montecarlo.executors import open_executor
    from mpc_parafoil.montecarlo.runner import run_study
    from mpc_parafoil.montecarlo.schema import load_study

    study = load_study(args.file)
    if args.out is None:
        args.out = Path("results") / study.name
    if args.n is not None:
        study = study.with_n(args.n)
    if args.controller:
        study = study.with_controllers(list(args.controller))
    try:
        with open_executor(args.executor, args.workers) as executor:
            result = run_study(study, args.out, executor, progress=True, command=command,
                               figures=not args.no_figures)
    except KeyboardInterrupt:
        from mpc_parafoil.montecarlo.journal import Journal

        done = len(Journal(Path(args.out) / "journal.jsonl").rows)
        print(f"{PROG}: interrupted: {done} of {study.n_drops} drops recorded in {args.out}; "
              f"run the same command again to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    if args.json:
        print_json(result.summary)
        return 0
    s = result.summary
    print(f"study {study.name}: {s['drops']} drops ({result.flown} flown now in "
          f"{result.wall_time_s:.1f} s), statuses {s['status_counts']}")
    for c in s.get("cells", []):
        values = ", ".join(f"{k}={v}" for k, v in c["values"].items())
        print(f"  {values or 'all'} | {c['controller']}: n {c['n']}, hit rate "
              f"{c['hit_rate']:.2f}, CEP50 {c['cep50_m']:.3f} m, CEP90 {c['cep90_m']:.3f} m, "
              f"mean solve {c['mean_solve_time_ms']:.3f} ms")
    print(f"  wrote {len(result.outputs)} files to {args.out}")
    _print_answer(s)
    return 0


def _print_answer(summary: dict[str, Any]) -> None:
    """The study's answer last, where a terminal leaves it in sight; warnings on stderr."""
    answer = summary.get("answer")
    if not answer:
        return
    print("answer:")
    for line in answer["lines"]:
        print(f"  {line}")
    choice = summary.get("choice")
    if choice and choice.get("chosen"):
        chosen, metric = choice["chosen"], choice["metric"]
        values = ", ".join(f"{k}={v}" for k, v in chosen["values"].items())
        budget = choice.get("max_mean_solve_time_ms")
        print(f"  [choose] smallest {metric} on the Pareto front"
              f"{f' within {budget:g} ms' if budget is not None else ''}: "
              f"{chosen['controller']} ({values}), {metric} {chosen[metric]:.3f}, mean solve "
              f"{chosen['mean_solve_time_ms']:.3f} ms")
    for warning in answer["warnings"]:
        print(f"{PROG}: warning: {warning}", file=sys.stderr)


def _replay(args: argparse.Namespace, command: str) -> int:
    from mpc_parafoil.montecarlo.journal import format_value
    from mpc_parafoil.montecarlo.schema import load_study
    from mpc_parafoil.montecarlo.tasks import (
        METRIC_COLUMNS,
        fly_drop,
        fly_simulate,
        study_tasks,
    )

    folder: Path = args.folder
    try:
        meta = json.loads((folder / "study.json").read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise StudyError(f"{folder}: expected a folder written by 'study run' (with "
                         f"study.json and study.toml), got {exc}") from exc
    study = load_study(folder / "study.toml").with_n(int(meta["n"]))
    study = study.with_controllers(list(meta["controllers"]))
    if study.fingerprint() != meta["fingerprint"]:
        raise StudyError(f"{folder}: expected study.toml to match study.json's fingerprint, "
                         f"got another definition")
    tasks = study_tasks(study)
    if args.drop >= len(tasks):
        raise StudyError(f"--drop: expected an index in [0, {len(tasks) - 1}], got {args.drop}")
    task = tasks[args.drop]
    out = args.out if args.out is not None else folder / "replay" / f"drop_{args.drop:06d}"
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    if task.scenario is None:
        from mpc_parafoil.plots import plot_trajectory

        row, traj = fly_simulate(task)
        files += plot_trajectory(traj, out)
        keys: Sequence[str] = [k for k in row if k not in ("wall_time_s", "worker")]
    else:
        from mpc_parafoil.plots.flight import plot_drop

        row, result = fly_drop(task)
        if result is not None:
            files += plot_drop({task.label: result.log}, out, target=result.target,
                               path=result.plan.path)
        keys = ("status", *METRIC_COLUMNS)
    from mpc_parafoil.montecarlo.journal import Journal

    recorded = Journal(folder / "journal.jsonl").rows.get(args.drop)
    same = None if recorded is None else all(
        format_value(recorded.get(k)) == format_value(row.get(k)) for k in keys)
    report = {"drop": args.drop, "controller": task.label, "seed": task.seed,
              "values": dict(task.values), "matches_recorded": same, "command": command,
              "row": row, "outputs": [str(p) for p in files]}
    (out / "replay.json").write_text(to_json(report) + "\n",
                                     encoding="utf-8")
    if args.json:
        print_json(report)
        return 0
    state = {None: "not recorded yet", True: "matches", False: "DIFFERS from"}[same]
    print(f"drop {args.drop} ({task.label}, seed {task.seed}, {dict(task.values)}): "
          f"{row['status']}, miss {row.get('miss_distance_m', float('nan')):.3f} m; "
          f"{state} the recorded row")
    print(f"  wrote {len(files) + 1} files to {out}")
    return 0


def run(args: argparse.Namespace, argv: Sequence[str] | None = None) -> int:
    """Carry out ``study run`` or ``study replay``.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed by the parser of :func:`add_parser`.
    argv : sequence of str, optional
        The program's arguments (without its name), recorded as the command line; default
        ``sys.argv[1:]``.

    Returns
    -------
    int
        0 on success; 130 when interrupted (Ctrl-C), after saying how many drops are recorded.
        Package errors (:class:`~mpc_parafoil.errors.StudyError`, ...) propagate
        to the program's entry point, which prints them as one line and exits with 2.
    """
    command = shlex.join([PROG, *(sys.argv[1:] if argv is None else argv)])
    if args.study_command == "replay":
        return _replay(args, command)
    return _run(args, command)


def main(argv: Sequence[str] | None = None) -> int:
    """``mpc-parafoil study ...`` on its own (as the program does once it adds the parser).

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments after the program name, starting with ``study``.

    Returns
    -------
    int
        0 on success; 2 after printing ``mpc-parafoil: error: <message>`` on a bad argument or
        a package error.
    """
    args_list = list(sys.argv[1:] if argv is None else argv)
    parser = Parser(prog=PROG)
    add_parser(parser.add_subparsers(dest="command", metavar="COMMAND", required=True))
    try:
        args = parser.parse_args(args_list)
    except UsageError as exc:
        return fail(str(exc))
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else 0
    try:
        return run(args, args_list)
    except (MpcParafoilError, OSError) as exc:
        return fail(str(exc))
