"""Command line: ``mpc-parafoil`` (also ``python -m mpc_parafoil``).

Subcommands
-----------
``simulate``
    Open-loop glide from the seed's release state with constant inputs; writes the trajectory
    (CSV and npz), the seed's figures 4.10-4.15, a ground track and ``summary.json``.
``trim``
    Steady glide or steady turn of a vehicle in one formulation.
``polar``
    Glide polar over symmetric brake and steady turns over asymmetric brake; writes the
    tables as ``polar.json`` and the figures of :func:`~mpc_parafoil.plots.plot_polar`.
``linearize``
    Exact linear model about a trim point: modes (eigenvalue, frequency, damping, time
    constant, participating states), optionally the zero-order-hold discretization.
``plan``
    Path from a release point to a window or a ground target in a constant wind
    (:func:`~mpc_parafoil.guidance.planner.plan`); prints the waypoints, writes ``plan.json``
    and the figures of :func:`~mpc_parafoil.plots.plot_plan`.
``vehicles``
    The built-in vehicles.
``codegen``
    C99 library of the linear MPC or the NMPC for an onboard computer, optionally built and
    checked against Python (:mod:`mpc_parafoil.codegen`).
``study``
    ``run`` a TOML study of seeded drops (resumable, process pool or Dask) and ``replay`` one
    of its drops (:mod:`mpc_parafoil.montecarlo`).

This module only parses arguments and prints; the work is done by
:func:`~mpc_parafoil.simulation.simulate.simulate`, :func:`~mpc_parafoil.analysis.trim.trim`,
:mod:`mpc_parafoil.analysis.polar`, :mod:`mpc_parafoil.analysis.linearize`,
:mod:`mpc_parafoil.analysis.modes`, :mod:`mpc_parafoil.guidance.planner` and
:mod:`mpc_parafoil.plots`. Every error the package raises on purpose, and every bad argument, ends
in one line ``mpc-parafoil: error: <message>`` on standard error and exit code 2.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mpc_parafoil import __version__
from mpc_parafoil._argtypes import (
    EXIT_BROKEN_PIPE,
    EXIT_ERROR,
    EXIT_OK,
    PROG,
    SEED_VEHICLE,
    Parser,
    UsageError,
    count,
    fail,
    with_remedy,
)
from mpc_parafoil.cli import identify, maneuver
from mpc_parafoil.codegen import command as codegen_command
from mpc_parafoil.errors import MpcParafoilError
from mpc_parafoil.guidance.targets import GroundTarget, Target, WindowTarget
from mpc_parafoil.model.vehicle import DEFAULT_VEHICLE
from mpc_parafoil.montecarlo import command as study_command

__all__ = ["EXIT_ERROR", "EXIT_OK", "PROG", "build_parser", "main"]

FORMULATIONS = ("rigid6", "seed6", "ninedof")
"""The choices of ``--formulation``: :data:`mpc_parafoil.model.FORMULATIONS`, spelled here so
that the parser is built without CasADi (a test holds the two equal)."""


# ---------------------------------------------------------------------------- argument types
def _number(what: str, low: float | None = None, high: float | None = None,
            *, positive: bool = False) -> Callable[[str], float]:
    """An argparse ``type`` accepting a finite float, optionally positive or in ``[low, high]``.

    ``what`` names the quantity with its unit, as it reads in "expected a positive <what>".
    """

    def convert(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected a number ({what}), got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(
                f"expected a finite number ({what}), got {text!r}")
        if positive and not value > 0.0:
            raise argparse.ArgumentTypeError(f"expected a positive {what}, got {value:g}")
        if low is not None and high is not None and not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"expected {what} in [{low:g}, {high:g}], got {value:g}")
        if low is not None and high is None and not value >= low:
            raise argparse.ArgumentTypeError(f"expected {what} >= {low:g}, got {value:g}")
        return value

    convert.__name__ = what  # argparse names the type in some messages
    return convert


_BRAKE = _number("symmetric brake delta_s", 0.0, 1.0)
_AILERON = _number("asymmetric brake delta_a", -1.0, 1.0)


def _numbers(text: str, count: int, what: str) -> list[float]:
    """``count`` comma-separated finite numbers, else ``ArgumentTypeError`` naming ``what``."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != count:
        raise argparse.ArgumentTypeError(
            f"expected {count} comma-separated numbers {what}, got {len(parts)} in {text!r}")
    values = []
    for part in parts:
        try:
            value = float(part)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected numbers {what}, got {part!r} in {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(
                f"expected finite numbers {what}, got {part!r} in {text!r}")
        values.append(value)
    return values


def _position(text: str) -> list[float]:
    """An argparse ``type``: ``N,E,U`` in m."""
    return _numbers(text, 3, "N,E,U (m)")


_position.__name__ = "N,E,U"


def _target(text: str) -> Target:
    """An argparse ``type``: ``window:N,E,U,NORMAL_DEG`` or ``ground:N,E,U``."""
    kind, sep, rest = text.partition(":")
    kind = kind.strip().lower()
    if not sep or kind not in ("window", "ground"):
        raise argparse.ArgumentTypeError(
            f"expected window:N,E,U,NORMAL_DEG or ground:N,E,U, got {text!r}")
    try:
        if kind == "window":
            n, e, u, normal = _numbers(rest, 4, "N,E,U (m),NORMAL_DEG after 'window:'")
            return WindowTarget(np.array([n, e, u]), normal)
        return GroundTarget(np.array(_numbers(rest, 3, "N,E,U (m) after 'ground:'")))
    except MpcParafoilError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


_target.__name__ = "target"


# ---------------------------------------------------------------------------- parser
def _command(name: str) -> Callable[[argparse.Namespace, list[str]], int]:
    """The handler ``mpc_parafoil.cli.commands.<name>``, imported only when the command runs, so
    that ``--help``, ``--version`` and refused arguments need neither plots nor solvers."""

    def handler(args: argparse.Namespace, argv: list[str]) -> int:
        from mpc_parafoil.cli import commands

        code: int = getattr(commands, name)(args, argv)
        return code

    handler.__name__ = name
    return handler


def _add_model_arguments(parser: argparse.ArgumentParser, *, inputs: bool = True) -> None:
    parser.add_argument("--vehicle", default=DEFAULT_VEHICLE, metavar="NAME_OR_PATH",
                        help=f"built-in vehicle name or path to a vehicle TOML file "
                             f"(default {DEFAULT_VEHICLE}; see '{PROG} vehicles')")
    parser.add_argument("--formulation", choices=FORMULATIONS, default="rigid6",
                        help="rigid6: corrected rigid body; seed6: the 2006 report's equations "
                             "(default rigid6)")
    parser.add_argument("--munk", action="store_true",
                        help="keep the steady apparent-mass (Munk) moment")
    if inputs:
        parser.add_argument("--brake", type=_BRAKE, default=0.0, metavar="DS",
                            help="symmetric brake delta_s in [0, 1] (default 0)")
        parser.add_argument("--aileron", type=_AILERON, default=0.0, metavar="DA",
                            help="asymmetric brake delta_a in [-1, 1], positive turns right "
                                 "(default 0)")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object instead of a readable summary")


def _add_simulate(sub: Any) -> None:
    """Add ``simulate`` (open-loop glide) to the subparsers ``sub``."""
    sim = sub.add_parser("simulate", help="open-loop glide with constant inputs; writes a "
                                          "trajectory, figures and a summary",
                         description="Open-loop glide from the seed's release state (level, no "
                                     "rates, body velocities u0, w0) with constant inputs.")
    _add_model_arguments(sim)
    sim.add_argument("--duration", type=_number("duration in s", positive=True), default=60.0,
                     metavar="S", help="longest flight time, s; the run stops earlier on "
                                       "reaching the ground (default 60)")
    sim.add_argument("--dt", type=_number("step in s", positive=True), default=0.01, metavar="S",
                     help="integration and sample step, s (default 0.01)")
    sim.add_argument("--altitude", type=_number("release altitude in m", positive=True),
                     default=200.0, metavar="M",
                     help="release altitude above ground, m (default 200)")
    sim.add_argument("--u0", type=_number("velocity in m/s"), default=7.0, metavar="U",
                     help="release forward body velocity relative to the air, m/s (default 7, "
                          "as the seed)")
    sim.add_argument("--w0", type=_number("velocity in m/s"), default=2.0, metavar="W",
                     help="release downward body velocity relative to the air, m/s (default "
                          "2, as the seed)")
    sim.add_argument("--wind", type=_number("wind component in m/s"), nargs=3, default=None,
                     metavar=("N", "E", "U"),
                     help="constant wind, north east up components in m/s, added to the "
                          "wind below (default none)")
    sim.add_argument("--wind-speed", type=_number("wind speed in m/s", low=0.0), default=0.0,
                     metavar="MS", help="mean wind speed, m/s (at 20 ft with --shear; "
                                        "default 0)")
    sim.add_argument("--wind-from", type=_number("wind direction in deg", low=0.0, high=360.0),
                     default=270.0, metavar="DEG",
                     help="direction the wind blows from, deg clockwise from north (default "
                          "270, a west wind)")
    sim.add_argument("--shear", choices=("none", "log", "power"), default="none",
                     help="altitude shear of the mean wind (default none)")
    sim.add_argument("--turbulence", choices=("none", "light", "moderate", "severe"),
                     default="none", help="MIL-F-8785C Dryden turbulence level (default none)")
    sim.add_argument("--seed", type=count("seed", 0), default=0, metavar="N",
                     help="seed of the turbulence (default 0); the same seed gives the same "
                          "wind")
    sim.add_argument("--method", choices=("rk4", "cvodes"), default="rk4",
                     help="fixed-step RK4 or the adaptive CVODES reference (default rk4)")
    sim.add_argument("--compile", action="store_true",
                     help="compile the RK4 steps to native code (needs a C compiler)")
    sim.add_argument("--compare", action="store_true",
                     help=f"also fly the other formulation (seed6 on {SEED_VEHICLE} beside "
                          f"rigid6, or rigid6 on {DEFAULT_VEHICLE} beside seed6) and write "
                          "overlay figures")
    sim.add_argument("--out", type=Path, default=Path("results/simulate"), metavar="DIR",
                     help="output folder (default results/simulate)")
    sim.set_defaults(handler=_command("cmd_simulate"))
    maneuver.extend_simulate(sim)


def _add_trim(sub: Any) -> None:
    """Add ``trim`` (steady glide or turn) to the subparsers ``sub``."""
    trm = sub.add_parser("trim", help="steady glide or steady turn",
                         description="Steady glide (delta_a = 0) or steady turn in still air.")
    _add_model_arguments(trm)
    trm.set_defaults(handler=_command("cmd_trim"))


def _add_polar(sub: Any) -> None:
    """Add ``polar`` (glide polar and turn envelope) to the subparsers ``sub``."""
    pol = sub.add_parser("polar", help="glide polar and steady-turn envelope; writes tables "
                                       "and figures",
                         description="Straight glides over symmetric brake 0..1 and steady "
                                     "turns over asymmetric brake -1..1, trimmed by "
                                     "continuation.",
                         allow_abbrev=False)  # --brake must not pass for --brake-steps
    _add_model_arguments(pol, inputs=False)
    pol.add_argument("--brake-steps", type=count("number of brake settings", 2), default=11,
                     metavar="N", help="symmetric brake settings, evenly over [0, 1] "
                                       "(default 11)")
    pol.add_argument("--aileron-steps", type=count("number of aileron settings", 2),
                     default=21, metavar="N",
                     help="asymmetric brake settings, evenly over [-1, 1] (default 21)")
    pol.add_argument("--turn-brake", type=_BRAKE, default=0.0, metavar="DS",
                     help="symmetric brake held in the turns, in [0, 1] (default 0)")
    pol.add_argument("--out", type=Path, default=Path("results/polar"), metavar="DIR",
                     help="output folder (default results/polar)")
    pol.set_defaults(handler=_command("cmd_polar"))


def _add_linearize(sub: Any) -> None:
    """Add ``linearize`` (linear model and modes) to the subparsers ``sub``."""
    lin = sub.add_parser("linearize", help="linear model and modes about a trim point",
                         description="Exact linearization about the steady glide or turn at "
                                     "--brake, --aileron, with its modal analysis.")
    _add_model_arguments(lin)
    lin.add_argument("--axes", choices=("body", "wind"), default="body",
                     help="body: phi theta psi u v w p q r; wind: VT beta alpha phi theta psi "
                          "Ps Q Rs (default body)")
    lin.add_argument("--keep-navigation", action="store_true",
                     help="keep the positions pN, pE, pU as the first three states")
    lin.add_argument("--dt", type=_number("sample time in s", positive=True), default=None,
                     metavar="S", help="also give the zero-order-hold discretization Ad, Bd "
                                       "at this sample time, s")
    lin.set_defaults(handler=_command("cmd_linearize"))


def _add_plan(sub: Any) -> None:
    """Add ``plan`` (path to a window or ground target) to the subparsers ``sub``."""
    pln = sub.add_parser("plan", help="path from a release point to a window or a ground "
                                      "target; writes plan.json and figures",
                         description="Plan a feasible path database Gamma(h) from a release "
                                     "point to a window (crossed from outside against its "
                                     "normal) or a ground target in a constant wind, within "
                                     "the vehicle's glide polar and turn performance.")
    _add_model_arguments(pln, inputs=False)
    pln.add_argument("--release", type=_position, required=True, metavar="N,E,U",
                     help="release point north, east, up in m (up above the ground datum)")
    pln.add_argument("--heading", type=_number("heading in deg"), default=0.0, metavar="DEG",
                     help="heading at release, deg clockwise from north (default 0)")
    pln.add_argument("--target", type=_target, required=True, metavar="SPEC",
                     help="window:N,E,U,NORMAL_DEG (window centre in m and the facade's "
                          "outward normal, deg clockwise from north; the window is 1 m x 1 m) "
                          "or ground:N,E,U")
    pln.add_argument("--wind-speed", type=_number("wind speed in m/s", 0.0, math.inf),
                     default=0.0, metavar="MS", help="constant wind speed, m/s (default 0)")
    pln.add_argument("--wind-from", type=_number("wind direction in deg", 0.0, 360.0),
                     default=270.0, metavar="DEG",
                     help="direction the wind blows from, deg clockwise from north (default "
                          "270, a west wind)")
    pln.add_argument("--margin", type=_number("glide margin", 0.0, 0.49), default=None,
                     metavar="M",
                     help="fraction by which each segment's glide range is shrunk at both "
                          "ends (default: the planner's, PlannerSettings.margin)")
    pln.add_argument("--final-length", type=_number("final length in m", positive=True),
                     default=None, metavar="M",
                     help="length of the straight final approach, m (default: the "
                          "planner's, PlannerSettings.final_length)")
    pln.add_argument("--out", type=Path, default=Path("results/plan"), metavar="DIR",
                     help="output folder (default results/plan)")
    pln.set_defaults(handler=_command("cmd_plan"))


def _add_drop(sub: Any) -> None:
    """Add ``drop`` (guided drop) to the subparsers ``sub``."""
    drp = sub.add_parser("drop", help="guided drop through a window (or onto a ground point) "
                                      "with the linear MPC, pole placement and/or the NMPC",
                         description="Plan and fly a guided drop: by default the default "
                                     "vehicle released 60 m above and 120 m before a 1 m x 1 m "
                                     "window in a 3.66 m/s (12 ft/s) crosswind, with the "
                                     "three controllers side by side.")
    drp.add_argument("--vehicle", default=DEFAULT_VEHICLE, metavar="NAME_OR_PATH",
                     help=f"built-in vehicle name or TOML path (default {DEFAULT_VEHICLE})")
    drp.add_argument("--controller", choices=("lmpc", "pp", "nmpc", "both", "all"),
                     default="all",
                     help="linear MPC, pole placement, nonlinear MPC, both linear laws "
                          "(lmpc and pp) or all three (default all)")
    drp.add_argument("--target", choices=("window", "ground"), default="window",
                     help="a window in a facade facing south, or the ground point below it "
                          "(default window)")
    drp.add_argument("--wind-speed", type=_number("wind speed in m/s", low=0.0), default=3.66,
                     metavar="MS", help="mean wind, m/s (default 3.66 = 12 ft/s)")
    drp.add_argument("--wind-from", type=_number("wind direction in deg", low=0.0, high=360.0),
                     default=None, metavar="DEG",
                     help="direction the wind blows from, deg (default: a crosswind from the "
                          "left of the approach)")
    drp.add_argument("--turbulence", choices=("none", "light", "moderate", "severe"),
                     default="none", help="Dryden turbulence level (default none)")
    drp.add_argument("--sensors", choices=("perfect", "realistic"), default="perfect",
                     help="perfect navigation, or GPS/AHRS/baro with the EKF (default perfect)")
    drp.add_argument("--seed", type=count("seed", 0), default=0, metavar="N",
                     help="seed of turbulence, sensor noise and release dispersion (default 0)")
    drp.add_argument("--dispersion", type=_number("dispersion in m", low=0.0), default=0.0,
                     metavar="M", help="release position dispersion, m 1-sigma (default 0)")
    drp.add_argument("--release-height", type=_number("release height in m", positive=True),
                     default=60.0, metavar="M",
                     help="release altitude above the window centre, m (default 60)")
    drp.add_argument("--release-distance", type=_number("release distance in m", positive=True),
                     default=120.0, metavar="M",
                     help="horizontal distance of the release from the window, m (default 120)")
    drp.add_argument("--settings", type=Path, default=None, metavar="FILE",
                     help="TOML file of settings: [lmpc], [pp], [nmpc], [planner] tables whose "
                          "fields replace the defaults (as 'codegen --settings' and a study's "
                          "settings; e.g. solvers/examples/lmpc.toml)")
    drp.add_argument("--horizon", type=count("horizon in steps", 1), default=None, metavar="N",
                     help="prediction horizon of the MPCs, steps (default 20; overrides "
                          "--settings)")
    drp.add_argument("--dt", type=_number("MPC step in s", positive=True), default=None,
                     metavar="S", help="sample time of the MPCs, s (default 0.25; overrides "
                                       "--settings)")
    drp.add_argument("--json", action="store_true", help="print one JSON object")
    drp.add_argument("--plan-only", action="store_true",
                     help="plan the scenario and print the plan (waypoints, legs, brake "
                          "authority, turn radii) without flying it")
    drp.add_argument("--out", type=Path, default=Path("results/drop"), metavar="DIR",
                     help="output folder (default results/drop)")
    drp.set_defaults(handler=_command("cmd_drop"))
    maneuver.extend_drop(drp)


def _add_vehicles(sub: Any) -> None:
    """Add ``vehicles`` (the built-in vehicles) to the subparsers ``sub``."""
    veh = sub.add_parser("vehicles", help="list the built-in vehicles",
                         description="List the built-in vehicles with their descriptions.")
    veh.add_argument("--json", action="store_true", help="print a JSON object name -> "
                                                         "description")
    veh.set_defaults(handler=_command("cmd_vehicles"))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``mpc-parafoil`` (errors raise instead of exiting).

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = Parser(prog=PROG, description="Model-predictive-control toolkit for guided "
                                            "ram-air parafoils.")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    _add_simulate(sub)
    _add_trim(sub)
    _add_polar(sub)
    _add_linearize(sub)
    _add_plan(sub)
    _add_drop(sub)
    _add_vehicles(sub)
    codegen_command.add_parser(sub)
    study_command.add_parser(sub)
    identify.add_parser(sub)
    return parser


# ---------------------------------------------------------------------------- entry point
def _silence_stdout() -> None:
    """Point stdout at the null device so that the interpreter's final flush does not fail."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout without a file descriptor (captured in-process)
        pass


_NEGATIVE_LIST = re.compile(r"-\d[\d.eE+-]*(,[-+\d.eE]+)+")


def _join_negative_lists(args: list[str]) -> list[str]:
    """``--opt -125,217,200`` as ``--opt=-125,217,200``: argparse takes a value that starts
    with ``-`` and is not a plain number for an option, so comma lists such as a release
    position with a negative first coordinate are joined to their option first."""
    out: list[str] = []
    for arg in args:
        prev = out[-1] if out else ""
        if (_NEGATIVE_LIST.fullmatch(arg) and prev.startswith("--") and "=" not in prev
                and prev != "--"):
            out[-1] = f"{prev}={arg}"
        else:
            out.append(arg)
    return out


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: Any = None, line: str | None = None) -> None:
    """Print a warning as one line ``mpc-parafoil: warning: <message>`` on standard error."""
    print(f"{PROG}: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run ``mpc-parafoil`` with ``argv`` (default ``sys.argv[1:]``).

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name.

    Returns
    -------
    int
        0 on success; 2 on a bad argument or any error the package raises on purpose, after
        printing one line ``mpc-parafoil: error: <message>`` to standard error; 1 when standard
        output was closed before everything was printed.
    """
    args_list = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    try:
        args = parser.parse_args(_join_negative_lists(args_list))
    except UsageError as exc:
        return fail(str(exc))
    except SystemExit as exc:  # --help and --version
        return exc.code if isinstance(exc.code, int) else EXIT_OK
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            code: int = args.handler(args, args_list)
    except MpcParafoilError as exc:
        return fail(with_remedy(" ".join(str(exc).split()), exc, args.command))
    except BrokenPipeError:  # stdout closed early (``| head``): stop quietly
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except OSError as exc:  # an output folder or file that cannot be written
        return fail(with_remedy(" ".join(str(exc).split()), exc, args.command))
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
