"""The ``mpc-parafoil codegen`` subcommand: generate, build and check a C controller library.

``mpc-parafoil codegen lmpc|nmpc [--vehicle NAME_OR_PATH] [--settings FILE] [--out DIR]
[--build] [--check] [--json]`` writes the library of the heading MPC (``lmpc``) or the NMPC
(``nmpc``) into ``--out`` (default ``solvers/generated/<controller>`` under the current folder,
which ``.gitignore`` keeps out of the repository). ``--build`` runs ``make`` there; ``--check``
builds, runs the seeded rows through C and Python and prints the comparison as JSON (also
written to ``check.json`` in the output folder).

Without ``--settings`` the library is the controller ``mpc-parafoil drop`` flies
(:class:`~mpc_parafoil.flight.drop.DropScenario`'s ``lmpc`` / ``nmpc``: 0.25 s steps over 20). A
``--settings`` TOML file (:mod:`mpc_parafoil.flight.settings_file`, the format of ``drop
--settings``; ``solvers/examples/lmpc.toml`` and ``nmpc.toml`` spell the defaults out) changes
fields of it: those of :class:`~mpc_parafoil.control.lmpc.LinearMPCSettings` or
:class:`~mpc_parafoil.control.nmpc.NMPCSettings`, in an ``[lmpc]`` / ``[nmpc]`` table or at the
top level. ``--verbose`` prints the compiler's warnings (the JSON always lists them under
``warnings``). The ``lmpc`` library solves its QP with DAQP (:mod:`~mpc_parafoil.codegen.lmpc_daqp`)
or, with ``--qp-solver osqp``, embedded OSQP (:mod:`~mpc_parafoil.codegen.lmpc`, the same API).
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any

from mpc_parafoil._argtypes import count, with_remedy
from mpc_parafoil.errors import MpcParafoilError

__all__ = ["add_parser", "load_settings", "run"]

PROG = "mpc-parafoil"
CONTROLLERS = ("lmpc", "nmpc")


def add_parser(subparsers: Any) -> None:
    """Add the ``codegen`` subcommand to ``subparsers`` (the result of ``add_subparsers``).

    Parameters
    ----------
    subparsers : argparse action
        The top-level parser's subcommands.
    """
    from mpc_parafoil.model.vehicle import DEFAULT_VEHICLE

    p = subparsers.add_parser(
        "codegen", help="generate the onboard C library of a controller",
        description="Generate a C99 library of the heading MPC (lmpc) or the NMPC (nmpc) that "
                    "needs only libc and libm and allocates no memory after init; optionally "
                    "build it and check it against the Python controller.")
    p.add_argument("controller", choices=CONTROLLERS, help="which controller")
    p.add_argument("--vehicle", default=DEFAULT_VEHICLE, metavar="NAME_OR_PATH",
                   help=f"built-in vehicle name or TOML path (default {DEFAULT_VEHICLE})")
    p.add_argument("--settings", type=Path, default=None, metavar="FILE",
                   help="TOML file of controller settings, e.g. solvers/examples/lmpc.toml "
                        "(default: the controller 'drop' flies: 0.25 s steps over a 20-step "
                        "horizon)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default solvers/generated/<controller>)")
    p.add_argument("--qp-solver", choices=("osqp", "daqp"), default=None,
                   help="QP solver of the lmpc library: DAQP (default; dense active set, "
                        "exact, docs/codegen.md) or embedded OSQP; the nmpc library follows "
                        "its settings' qp_solver")
    p.add_argument("--build", action="store_true", help="compile with make (gcc -O2)")
    p.add_argument("--check", action="store_true",
                   help="build, run the seeded rows through C and Python, write check.json "
                        "and print it (the report is JSON with or without --json)")
    p.add_argument("--verbose", action="store_true",
                   help="also print the compiler's warnings (with --build or --check; the "
                        "JSON always lists them)")
    p.add_argument("--steps", type=count("number of steps", 1), default=200,
                   metavar="N", help="rows of the check (default 200)")
    p.add_argument("--seed", type=count("seed", 0), default=0, metavar="N",
                   help="seed of the check's rows (default 0)")
    p.add_argument("--no-valgrind", action="store_true",
                   help="skip valgrind memcheck in the check")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(handler=lambda args, argv: run(args))


def load_settings(controller: str, path: Path | None) -> Any:
    """The settings of ``controller``: those ``drop`` flies, with a TOML file's fields.

    Parameters
    ----------
    controller : {"lmpc", "nmpc"}
        Which settings class.
    path : Path, optional
        TOML file (:mod:`mpc_parafoil.flight.settings_file`): the fields in a ``[lmpc]`` /
        ``[nmpc]`` table or at the top level; its other blocks are checked, not used.

    Raises
    ------
    MpcParafoilError
        If the file cannot be read, holds an unknown field or a bad value.
    """
    from mpc_parafoil.flight.drop import DropScenario
    from mpc_parafoil.flight.settings_file import load_settings_file

    if path is None:
        return getattr(DropScenario(), controller)
    blocks = load_settings_file(path, top_level=controller)
    return blocks.get(controller, getattr(DropScenario(), controller))


def _command_line(args: argparse.Namespace, out: Path) -> str:
    parts = [PROG, "codegen", args.controller, "--vehicle", str(args.vehicle), "--out", str(out)]
    if args.settings is not None:
        parts += ["--settings", str(args.settings)]
    if getattr(args, "qp_solver", None) is not None:
        parts += ["--qp-solver", args.qp_solver]
    for flag in ("build", "check", "json", "no_valgrind"):
        if getattr(args, flag, False):
            parts.append("--" + flag.replace("_", "-"))
    if args.check:
        parts += ["--steps", str(args.steps), "--seed", str(args.seed)]
    return shlex.join(parts)


def _work(args: argparse.Namespace) -> dict[str, Any]:
    from mpc_parafoil.analysis.stiffness import warn_fast_modes
    from mpc_parafoil.codegen import common
    from mpc_parafoil.model import build_model
    from mpc_parafoil.model.vehicle import load_vehicle

    qp_solver = getattr(args, "qp_solver", None)
    if qp_solver is not None and args.controller != "lmpc":
        raise common.CodegenError(f"--qp-solver: expected it with lmpc only (the nmpc library "
                                  f"follows its settings' qp_solver), got {qp_solver!r} with "
                                  f"{args.controller}")
    settings = load_settings(args.controller, args.settings)
    out = args.out if args.out is not None else Path("solvers") / "generated" / args.controller
    if out.exists() and not out.is_dir():
        raise common.CodegenError(f"--out: expected a folder, got the existing file {str(out)!r}")
    model = build_model(load_vehicle(args.vehicle), "rigid6")
    warn_fast_modes(model)
    vehicle = str(args.vehicle)
    result: dict[str, Any] = {"controller": args.controller, "vehicle": vehicle,
                              "out": str(out), "command": _command_line(args, out)}
    if args.controller == "lmpc":
        if qp_solver in (None, "daqp"):  # chosen by measurement (docs/codegen.md)
            import mpc_parafoil.codegen.lmpc_daqp as gen
        else:
            import mpc_parafoil.codegen.lmpc as gen  # type: ignore[no-redef]
        from mpc_parafoil.control.lmpc import LinearMPC

        ctrl: Any = LinearMPC(model, settings)
        lib = gen.generate(ctrl, out, vehicle)
    else:
        import mpc_parafoil.codegen.nmpc as gen_n
        from mpc_parafoil.control.nmpc import NonlinearMPC

        ctrl = NonlinearMPC(model, settings)
        lib = gen_n.generate(ctrl, out, vehicle)
    result["header"] = str(lib.header)
    if args.build or args.check:
        warnings = common.build(lib)
        result["static_library"] = str(lib.static_library)
        result["warnings_controller"] = len(warnings["controller"])
        result["warnings_qp_solver"] = len(warnings["qp_solver"])
        result["warnings"] = warnings  # the compiler's lines: the QP solver's are upstream code
    if args.check:
        valgrind = not args.no_valgrind
        if args.controller == "lmpc":
            report = gen.check(lib, ctrl, args.steps, args.seed, valgrind=valgrind)
        else:
            report = gen_n.check(lib, ctrl, args.steps, args.seed, valgrind=valgrind)
        from mpc_parafoil.codegen.onboard import arm_sizes

        try:
            report.update(arm_sizes(lib))
        except common.CodegenError as exc:  # the host check stands; say why there is no M7 size
            report.update({"arm_compiler": None, "arm_text_bytes": None, "arm_ram_bytes": None,
                           "arm_note": f"Cortex-M7 build failed: {' '.join(str(exc).split())}"})
        result = {**report, **result, "vehicle": vehicle, "settings": lib.settings}
        (out / "check.json").write_text(json.dumps(result, indent=2) + "\n")
    return result


def run(args: argparse.Namespace) -> int:
    """Do the ``codegen`` subcommand; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of :func:`add_parser`'s subcommand.

    Returns
    -------
    int
        0 on success; 2 after printing one line ``mpc-parafoil: error: <message>`` on standard
        error for any error the package raises on purpose or an unwritable folder.
    """
    try:
        result = _work(args)
    except (MpcParafoilError, OSError) as exc:
        message = with_remedy(" ".join(str(exc).split()), exc, "codegen")
        print(f"{PROG}: error: {message}", file=sys.stderr)
        return 2
    if getattr(args, "verbose", False):
        for part, lines in result.get("warnings", {}).items():
            for line in lines:
                print(f"{PROG}: {part} warning: {line}", file=sys.stderr)
    if args.json or args.check:
        print(json.dumps(result, indent=2))
    else:
        print(f"wrote pf_{args.controller} to {result['out']} (header {result['header']})")
        if "static_library" in result:
            print(f"built {result['static_library']}")
    return 0
