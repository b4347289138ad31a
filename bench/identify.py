"""Benchmark: identification of CD0, CL_ds, Cn_r, Cn_da from a 60 s log at 100 Hz; prints JSON.

The truth is ``snowflake`` with those four coefficients moved by +25, -22, +30 and -25 %; the
log is a doublet flight through the project's default sensors (``SensorSuite.default``) in light
Dryden turbulence over a 3 m/s wind (``wind_from_spec``), seeded, released at 250 m (300 m for logs
over 90 s, so that the flight lasts: the low-altitude Dryden model ends at 304.8 m, which caps
``--duration`` near 130 s; fly more logs with ``--logs N``: N flights of ``--duration`` each, in
N realisations of the turbulence, fitted together). Timed:
:func:`identify` from the log in memory to the result, twice in one process: ``wall_s`` on the
compile cache as given (``--cache``; the default, a fresh folder, makes it cold: C generated and
compiled), then ``wall_s_warm`` with the libraries of the first run on disk (the C is generated
and hashed again, the compilation skipped). ``--wind segment`` (default) or ``constant``. Then a
40 s 3211 validation flight in another realisation of the turbulence is re-simulated open loop
with the identified, the base and the true vehicle (position errors: what the turbulence alone
leaves is the truth's).

``--method filter-error`` fits by the innovations' likelihood of the extended Kalman filter
(light turbulence in its gust model; ``--wind`` and ``--segment`` do not apply) instead of output
error; ``whiteness`` is then each channel's ``1 + 2 sum rho_k`` (10 lags) of the normalized
innovations, and the intervals are the plain ones (``std_corrected`` equals ``std``); its gust
model takes the logs' turbulence settings (light, ``V`` = 7 m/s).

    python bench/identify.py [--seed N] [--duration S] [--wind segment|constant] [--no-compile]
                             [--no-warm] [--cache DIR] [--method output-error|filter-error]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from typing import Any

# One BLAS thread: the Gauss-Newton matrices have a few dozen columns, and on a shared, loaded
# machine OpenBLAS's thread pool makes their products ~60x slower (measured: 0.87 s against
# 0.015 s for a 9000 x 55 Gram matrix). Set before numpy is imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np


def _validation(seed: int, vehicle: Any, base: Any, res: Any) -> dict[str, Any]:
    """A 3211 flight of 40 s in another realisation of the same turbulence and wind,
    re-simulated open loop from its first row with the estimated mean wind: position errors of
    the identified, the base and the true vehicle."""
    from mpc_parafoil.identification import Maneuver, maneuver_commands, resimulate, simulate_log
    from mpc_parafoil.world.sensors import SensorSuite
    from mpc_parafoil.world.wind import wind_from_spec

    vwind = wind_from_spec(speed=3.0, from_deg=250.0, turbulence="light", seed=seed + 100,
                           dt=0.01, airspeed=7.0, duration=41.0, release_altitude=250.0,
                           sink_rate=2.0)
    vlog, _ = simulate_log(vehicle, lambda t: maneuver_commands(Maneuver("3211"), t), 40.0,
                           dt=0.01, wind=vwind, sensors=SensorSuite.default(seed + 100),
                           altitude=250.0)
    out: dict[str, Any] = {}
    for label, v in (("identified", res.vehicle), ("base", base), ("truth", vehicle)):
        err = resimulate(v, vlog, res.wind[0])[:, :3] - vlog.y[:, :3]
        pos = np.sqrt(np.sum(err**2, axis=1))
        pos = pos[np.isfinite(pos)]
        out[f"validation_{label}"] = {"position_error_rms_m": float(np.sqrt(np.mean(pos**2))),
                                      "position_error_final_m": float(pos[-1])}
    return out


def _fit_logs(vehicle: Any, seed: int, n: int, duration: float, maneuver: Any) -> list[Any]:
    """The fit logs: ``n`` flights of the manoeuvre in light turbulence over a 3 m/s wind,
    log ``i`` with turbulence and sensor seed ``seed + 1000 i``."""
    from mpc_parafoil.identification import maneuver_commands, simulate_log
    from mpc_parafoil.world.sensors import SensorSuite
    from mpc_parafoil.world.wind import wind_from_spec

    altitude = 250.0 if duration <= 90.0 else 300.0
    logs = []
    for i in range(n):
        s = seed + 1000 * i
        wind = wind_from_spec(speed=3.0, from_deg=250.0, turbulence="light", seed=s, dt=0.01,
                              airspeed=7.0, duration=duration + 1.0, release_altitude=altitude,
                              sink_rate=2.0)
        log, _ = simulate_log(vehicle, lambda t: maneuver_commands(maneuver, t), duration,
                              dt=0.01, wind=wind, sensors=SensorSuite.default(s),
                              altitude=altitude, name=f"log_{i}")
        logs.append(log)
    return logs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--wind", default="segment", choices=("segment", "constant", "none"))
    ap.add_argument("--duration", type=float, default=60.0, help="length of each log, s")
    ap.add_argument("--logs", type=int, default=1, help="number of fit logs (turbulence and "
                    "sensor seeds seed, seed + 1000, ...)")
    ap.add_argument("--segment", type=float, default=5.0, help="shooting segment length, s")
    ap.add_argument("--maneuver", default="doublets", choices=("doublets", "3211", "sweep"))
    ap.add_argument("--method", default="output-error", choices=("output-error", "filter-error"))
    ap.add_argument("--no-compile", action="store_true")
    ap.add_argument("--no-warm", action="store_true", help="skip the second (warm-cache) run")
    ap.add_argument("--cache", default=None, help="compile cache folder (default: a fresh one)")
    args = ap.parse_args()
    os.environ["MPC_PARAFOIL_CACHE"] = args.cache or tempfile.mkdtemp(prefix="ident_bench_")

    from mpc_parafoil.identification import (
        IdentifySettings,
        Maneuver,
        identify,
        resolve_parameters,
    )
    from mpc_parafoil.identification.params import apply_parameters
    from mpc_parafoil.model.vehicle import load_vehicle

    names = ["CD0", "CL_ds", "Cn_r", "Cn_da"]
    base = load_vehicle("snowflake")
    ps = resolve_parameters(names, base)
    truth = np.array([p.value(base) for p in ps]) * np.array([1.25, 0.78, 1.3, 0.75])
    vehicle = apply_parameters(base, ps, truth)
    print("simulating the log", file=sys.stderr)
    logs = _fit_logs(vehicle, args.seed, args.logs, args.duration, Maneuver(args.maneuver))
    settings = IdentifySettings(segment_s=args.segment, wind=args.wind,
                                compile=not args.no_compile, method=args.method,
                                turbulence_airspeed=7.0)  # the V of the logs' turbulence
    print("identifying", file=sys.stderr)
    t0 = time.perf_counter()
    res = identify(logs, base, names, settings)
    wall = time.perf_counter() - t0
    wall_warm = None
    if not args.no_warm:
        print("identifying again (warm compile cache)", file=sys.stderr)
        t0 = time.perf_counter()
        identify(logs, base, names, settings)
        wall_warm = time.perf_counter() - t0
    out = {
        "case": f"snowflake +-22..30 %, {args.logs} x {args.duration:g} s {args.maneuver} at "
                f"100 Hz, default sensors, light turbulence, seed {args.seed}, "
                + (f"wind model {args.wind}, segments {args.segment:g} s"
                   if args.method == "output-error" else "filter error"),
        "method": args.method,
        "rows": sum(log.n for log in logs), "samples": res.samples, "wall_s": wall,
        "wall_s_warm": wall_warm, "iterations": res.iterations, "status": res.status,
        "compiled": res.trace["compiled"],
        "estimates": {e.name: {"value": e.value, "truth": float(t), "initial": e.initial,
                               "rel_error": (e.value - t) / t, "std": e.std,
                               "std_corrected": e.std_corrected,
                               "error_in_sigma": (e.value - t) / e.std_corrected}
                      for e, t in zip(res.estimates, truth, strict=True)},
        "wind_estimate": res.wind[0].tolist(), "warnings": list(res.warnings),
        "condition_number": res.condition_number,
        "whiteness": res.trace.get("whiteness"),
        "correlation": res.correlation.tolist(),
    }
    out.update(_validation(args.seed, vehicle, base, res))
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
