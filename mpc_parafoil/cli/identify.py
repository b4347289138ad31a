"""The ``mpc-parafoil identify`` subcommand: vehicle coefficients from flight logs.

``mpc-parafoil identify --log FILE [--log FILE ...] --vehicle NAME_OR_PATH --params P1,P2,...
[--validate FILE ...] [--method output-error|filter-error] [--wind constant|segment|none]
[--segment S] [--turbulence light|moderate|severe] [--turbulence-airspeed V] [--out vehicle.toml]
[--figures DIR] [--lateral] [--json]``; see ``docs/identification.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shlex
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mpc_parafoil._argtypes import count

__all__ = ["add_parser", "number", "run"]

PROG = "mpc-parafoil"


def number(what: str, low: float = 0.0, inclusive: bool = False) -> Callable[[str], float]:
    """An argparse ``type`` accepting a finite number above ``low`` (or equal to it with
    ``inclusive``); ``what`` names it in the messages."""

    def convert(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number ({what}), got "
                                             f"{text[:40]!r}") from None
        if not (math.isfinite(value) and (value >= low if inclusive else value > low)):
            sign = ">=" if inclusive else ">"
            raise argparse.ArgumentTypeError(f"expected {what} {sign} {low:g}, got "
                                             f"{text[:40]!r}")
        return value

    convert.__name__ = what
    return convert


WIND_CHOICES = ("constant", "segment", "none")
"""The choices of ``--wind``, named here so that building the parser imports no solver (they are
:data:`mpc_parafoil.identification.identify.WIND_MODELS`; a test holds the two equal)."""
METHOD_CHOICES = ("output-error", "filter-error")
"""The choices of ``--method`` (:data:`mpc_parafoil.identification.identify.METHODS`)."""
TURBULENCE_CHOICES = ("light", "moderate", "severe")
"""The choices of ``--turbulence``
(:data:`mpc_parafoil.identification.identify.TURBULENCE_LEVELS`)."""


def add_parser(subparsers: Any) -> None:
    """Add the ``identify`` subcommand to ``subparsers`` (the result of ``add_subparsers``).

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The top-level parser's subcommands.
    """
    from mpc_parafoil.model.vehicle import DEFAULT_VEHICLE

    p = subparsers.add_parser(
        "identify", help="estimate vehicle coefficients from flight logs",
        description="Output-error identification of vehicle coefficients from CSV flight logs "
                    "(multiple shooting, Gauss-Newton), with standard deviations, correlations "
                    "and warnings for parameters the logs do not excite.")
    p.add_argument("--log", action="append", required=True, type=Path, metavar="FILE",
                   help="flight log to fit (CSV, docs/identification.md); repeat for several")
    p.add_argument("--vehicle", default=DEFAULT_VEHICLE, metavar="NAME_OR_PATH",
                   help=f"base vehicle: initial guess and every other value (default "
                        f"{DEFAULT_VEHICLE})")
    p.add_argument("--params", required=True, metavar="P1,P2,...",
                   help="parameters to estimate: [aero] fields, mass.mass, "
                        "actuator.time_constant")
    p.add_argument("--validate", action="append", default=[], type=Path, metavar="FILE",
                   help="log to re-simulate with the estimates (not fitted); repeatable")
    p.add_argument("--method", choices=METHOD_CHOICES, default="output-error",
                   help="output error by multiple shooting (default), or filter error: the "
                        "innovations' likelihood of an extended Kalman filter with the "
                        "turbulence as process noise (for logs flown in turbulence)")
    p.add_argument("--turbulence", choices=TURBULENCE_CHOICES, default="light",
                   help="MIL-F-8785C level of the filter-error gust model (default light)")
    p.add_argument("--turbulence-airspeed", type=number("airspeed in m/s"), default=None,
                   metavar="V", help="airspeed of the gust model's time constants L/V, m/s "
                                     "(default: each log's first-row ground speed)")
    p.add_argument("--wind", choices=WIND_CHOICES, default="constant",
                   help="wind model: constant horizontal per log (default), constant 3-D per "
                        "segment (turbulent air), or none")
    p.add_argument("--segment", type=number("segment length in s"), default=5.0, metavar="S",
                   help="shooting segment length, s (default 5)")
    p.add_argument("--max-iterations", type=count("iterations", 1), default=30, metavar="N",
                   help="Gauss-Newton iterations at most (default 30)")
    p.add_argument("--out", type=Path, default=None, metavar="TOML",
                   help="write the identified vehicle file here")
    p.add_argument("--figures", type=Path, default=None, metavar="DIR",
                   help="write measured-against-model figures into this folder")
    p.add_argument("--lateral", action="store_true",
                   help="also fit the reduced lateral model (gain, time constant, delay)")
    p.add_argument("--no-compile", action="store_true",
                   help="run the model in CasADi's virtual machine instead of compiled C")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=run)


def _validation(result: Any, logs: list[Any], settings: Any) -> dict[str, Any]:
    from mpc_parafoil.identification.identify import identify, resimulate
    from mpc_parafoil.identification.parametric import CHANNELS

    out: dict[str, Any] = {}
    # a validation log's wind: an output-error fit of the wind alone (whatever the method)
    settings = dataclasses.replace(settings, method="output-error")
    for log in logs:
        wind = identify([log], result.vehicle, (), settings).wind[0]
        y = resimulate(result.vehicle, log, wind)
        err = y - log.y
        pos = np.sqrt(np.sum(err[:, :3] ** 2, axis=1))  # NaN where no GPS fix
        entry = {"position_error_rms_m": float(np.sqrt(np.nanmean(pos**2))),
                 "position_error_final_m": float(pos[np.isfinite(pos)][-1]),
                 "wind": wind.tolist(),
                 "rms": {c: float(np.sqrt(np.nanmean(err[:, j] ** 2)))
                         for j, c in enumerate(CHANNELS) if np.isfinite(err[:, j]).any()},
                 "duration_s": float(log.t[-1] - log.t[0])}
        out[log.name] = {"entry": entry, "y": y}
    return out


def _fitted(result: Any, logs: list[Any]) -> list[Any]:
    """Per fit log, the fitted outputs: the shooting segments' (output error) or the filter's
    one-step predictions (filter error)."""
    if result.method == "filter-error":  # predicted at the measured rows: joined for the plot
        out = []
        for log, y in zip(logs, result.trace["predicted"], strict=True):
            y = y.copy()
            for j in range(y.shape[1]):
                ok = np.isfinite(y[:, j])
                if ok.sum() >= 2:
                    y[:, j] = np.interp(log.t, log.t[ok], y[ok, j])
            out.append(y)
        return out
    ev, problem = result.trace["evaluation"], result.trace["problem"]
    out = []
    for i, log in enumerate(logs):
        y = np.full_like(log.y, np.nan)
        for seg, ys in zip(problem.segments, ev.y, strict=True):
            if seg.log == i:
                y[seg.start + 1:seg.stop + 1] = ys
        out.append(y)
    return out


def run(args: argparse.Namespace, argv: list[str]) -> int:
    """Run ``identify`` (see the module)."""
    from mpc_parafoil.identification.figures import plot_fit
    from mpc_parafoil.identification.identify import IdentifySettings, identify
    from mpc_parafoil.identification.lateral import fit_lateral
    from mpc_parafoil.identification.logfile import read_log
    from mpc_parafoil.identification.params import resolve_parameters
    from mpc_parafoil.identification.vehicle_toml import write_vehicle_toml
    from mpc_parafoil.model.vehicle import load_vehicle

    vehicle = load_vehicle(args.vehicle)
    params = resolve_parameters([s for s in args.params.split(",") if s.strip()], vehicle)
    logs = [read_log(p) for p in args.log]
    vlogs = [read_log(p) for p in args.validate]
    settings = IdentifySettings(segment_s=args.segment, wind=args.wind,
                                max_iterations=args.max_iterations, compile=not args.no_compile,
                                method=args.method, turbulence=args.turbulence,
                                turbulence_airspeed=args.turbulence_airspeed)
    result = identify(logs, vehicle, params, settings)
    summary = result.to_json()
    val = _validation(result, vlogs, settings)
    summary["validation"] = {k: v["entry"] for k, v in val.items()}
    if args.lateral:
        fit = fit_lateral(logs)
        summary["lateral"] = {"gain_rad_s": fit.gain, "time_constant_s": fit.time_constant,
                              "delay_s": fit.delay, "offset_rad_s": fit.offset,
                              "rms_rad_s": fit.rms, "airspeed_m_s": fit.airspeed}
    command = shlex.join([PROG, *argv])
    summary["command"] = command
    outputs = []
    if args.out is not None:
        outputs.append(str(write_vehicle_toml(args.out, result, [lg.name for lg in logs],
                                              command=command)))
    if args.figures is not None:
        args.figures.mkdir(parents=True, exist_ok=True)
        for i, (log, y) in enumerate(zip(logs, _fitted(result, logs), strict=True)):
            how = (f"multiple shooting, {settings.wind} wind" if args.method == "output-error"
                   else "filter error: one-step predictions")
            outputs.append(str(plot_fit(log, y, args.figures / f"fit_{i}.png",
                                        f"fit: {log.name} ({how})")))
        for i, log in enumerate(vlogs):
            outputs.append(str(plot_fit(log, val[log.name]["y"],
                                        args.figures / f"validation_{i}.png",
                                        f"validation: {log.name} (open-loop re-simulation)")))
    summary["outputs"] = outputs
    if args.json:
        print(json.dumps(summary, allow_nan=True))
        return 0
    print(f"identified {len(params)} parameters from {', '.join(lg.name for lg in logs)}: "
          f"{result.status} after {result.iterations} iterations, {result.samples} samples, "
          f"{result.solve_time:.1f} s")
    for e in result.estimates:
        print(f"  {e.name:<24} {e.value:>12.6g} +- {e.std:.3g} (corrected {e.std_corrected:.3g})"
              f" {e.unit}   initial {e.initial:.6g}")
    print(f"  wind {np.round(result.wind, 3).tolist()} m/s NEU; condition number "
          f"{result.condition_number:.3g}")
    for w in result.warnings:
        print(f"  warning: {w}")
    for name, v in summary["validation"].items():
        print(f"  validation {name}: position error rms {v['position_error_rms_m']:.2f} m, "
              f"final {v['position_error_final_m']:.2f} m over {v['duration_s']:.0f} s")
    if "lateral" in summary:
        lat = summary["lateral"]
        print(f"  lateral: r = {lat['gain_rad_s']:.4g} rad/s per delta_a, T = "
              f"{lat['time_constant_s']:.3g} s, delay {lat['delay_s']:.3g} s")
    for o in outputs:
        print(f"  wrote {o}")
    return 0
