"""``mpc-parafoil simulate --maneuver doublets|3211|sweep``: an excitation flight and its log.

:func:`extend_simulate` adds ``--maneuver`` (and ``--log-out``, ``--sensors``) to the
``simulate`` parser and wraps its handler: without ``--maneuver`` the simulate command runs as
before; with it, the manoeuvre's commands (:mod:`mpc_parafoil.identification.maneuvers`) are
flown through the actuator, the plant, the wind of ``--wind``/``--wind-speed``/``--turbulence``
and the default sensors, and the flight log is written in the identification format.
"""

from __future__ import annotations

import argparse
import json
import shlex
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["extend_drop", "extend_simulate", "run_maneuver"]

PROG = "mpc-parafoil"

MANEUVER_NAMES = ("doublets", "3211", "sweep")
"""The choices of ``--maneuver``, named here so that building the parser imports no solver (they
are :data:`mpc_parafoil.identification.maneuvers.MANEUVERS`; a test holds the two equal)."""


def extend_simulate(parser: argparse.ArgumentParser) -> None:
    """Add the manoeuvre options to the ``simulate`` parser and wrap its handler."""
    from mpc_parafoil.cli.identify import number

    parser.add_argument("--maneuver", choices=MANEUVER_NAMES, default=None,
                        help="fly an excitation manoeuvre instead of constant inputs and write "
                             "its flight log (docs/identification.md)")
    parser.add_argument("--sensors", choices=("default", "perfect"), default="default",
                        help="with --maneuver: the project's sensor models, or exact values in "
                             "every row (default default)")
    parser.add_argument("--airspeed-sigma", type=number("airspeed noise in m/s", 0.0, True),
                        default=None, metavar="MS",
                        help="with --maneuver: also log the canopy airspeed with this noise, m/s")
    original: Callable[..., int] = parser.get_default("handler")

    def handler(args: argparse.Namespace, argv: Any) -> int:
        if args.maneuver is None:
            return original(args, argv)
        return run_maneuver(args, argv)

    parser.set_defaults(handler=handler)


def extend_drop(parser: argparse.ArgumentParser) -> None:
    """Add ``--flight-log`` to the ``drop`` parser: also write each drop's log in the log format."""
    parser.add_argument("--flight-log", action="store_true",
                        help="also write flight_log_<controller>.csv, the true flight sampled "
                             "through the default sensors, in the identification log format")


def run_maneuver(args: argparse.Namespace, argv: Any) -> int:
    """Fly ``args.maneuver`` and write ``flight_log.csv`` and ``summary.json`` into ``--out``."""
    import numpy as np

    from mpc_parafoil.analysis.trim import trim
    from mpc_parafoil.identification.logfile import write_log
    from mpc_parafoil.identification.maneuvers import Maneuver, maneuver_commands
    from mpc_parafoil.identification.simlog import simulate_log
    from mpc_parafoil.model import build_model
    from mpc_parafoil.model.vehicle import load_vehicle
    from mpc_parafoil.world.sensors import SensorSuite
    from mpc_parafoil.world.wind import ConstantWind, wind_from_spec

    vehicle = load_vehicle(args.vehicle)
    m = Maneuver(args.maneuver)
    parts: list[Any] = []
    if args.wind is not None:
        parts.append(ConstantWind.from_neu(args.wind))
    if args.wind_speed > 0.0 or args.turbulence != "none":
        tp = trim(build_model(vehicle), m.base_s, 0.0)
        parts.append(wind_from_spec(
            speed=args.wind_speed, from_deg=args.wind_from, shear=args.shear,
            turbulence=args.turbulence, seed=args.seed, dt=args.dt, airspeed=tp.airspeed,
            duration=args.duration + args.dt, release_altitude=args.altitude,
            sink_rate=tp.sink_rate))
    wind = None if not parts else (parts[0] if len(parts) == 1 else sum(parts[1:], parts[0]))
    sensors = SensorSuite.default(args.seed) if args.sensors == "default" else None
    log, truth = simulate_log(vehicle, lambda t: maneuver_commands(m, t), args.duration,
                              dt=args.dt, wind=wind, sensors=sensors, altitude=args.altitude,
                              airspeed_sigma=args.airspeed_sigma, seed=args.seed,
                              name="flight_log.csv")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    command = shlex.join([PROG, *argv])
    path = write_log(out / "flight_log.csv", log, comment=command)
    summary = {"maneuver": args.maneuver, "vehicle": vehicle.name, "rows": log.n,
               "duration_s": float(log.t[-1]), "mean_wind_m_s": np.mean(truth["wind"],
                                                                        axis=0).tolist(),
               "sensors": args.sensors, "seed": args.seed, "command": command,
               "outputs": [str(path)]}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{args.maneuver} on {vehicle.name}: {log.n} rows over {log.t[-1]:.1f} s; wrote "
              f"{path}")
    return 0
