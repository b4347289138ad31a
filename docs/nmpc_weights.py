"""The NMPC's weights on seeded default drops: the table of docs/controllers.md ("Defaults").

    python docs/nmpc_weights.py TURBULENCE FIRST_SEED END_SEED [FIELD=VALUE ...]
        [--dispersion M] [--controller nmpc]

flies ``DropScenario(seed=k, turbulence=TURBULENCE, dispersion=M)`` for ``k`` in
``[FIRST_SEED, END_SEED)`` with the NMPC's settings ``FIELD=VALUE`` replaced (perfect
navigation) and prints one JSON object: the lateral and vertical errors at the facade plane per
seed (m) and their medians, the hits (through the window), and per seed the slowest autopilot
step (ms, the drop's ``max_solve_time_ms``: wall time, so it depends on the machine's load), the
first step's (the cold start at release) and the fallbacks; a VALUE that is an integer is passed
as an int (``cold_iterations=3``), one that is not a number as a string (``hessian=euler``).
``--controller lmpc`` flies the linear MPC on the same seeds (the fields are then ignored).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys

import numpy as np

from mpc_parafoil.analysis.performance import performance
from mpc_parafoil.flight.drop import DropScenario, run_drop
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.model import build_model
from mpc_parafoil.model.vehicle import load_vehicle


def _value(text: str) -> int | float | str:
    """A field's value: an integer or a number where it parses as one, else the string
    (``cold_iterations=3``, ``q_cross=0.3``, ``hessian=euler``)."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("turbulence", choices=("none", "light", "moderate", "severe"))
    ap.add_argument("first", type=int)
    ap.add_argument("end", type=int)
    ap.add_argument("fields", nargs="*", metavar="FIELD=VALUE")
    ap.add_argument("--dispersion", type=float, default=0.0)
    ap.add_argument("--controller", default="nmpc", choices=("nmpc", "lmpc", "pp"))
    a = ap.parse_intermixed_args(argv)  # FIELD=VALUE after --dispersion too
    changes = {k: _value(v) for k, v in (f.split("=", 1) for f in a.fields)}
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    perf = performance(model)
    envelope = GlideEnvelope.from_polar(perf.polar(), perf.turns)
    lateral, vertical, slowest, first, fallbacks, hits = [], [], [], [], [], 0
    for seed in range(a.first, a.end):
        s = DropScenario(seed=seed, turbulence=a.turbulence, dispersion=a.dispersion)
        s = dataclasses.replace(s, nmpc=dataclasses.replace(s.nmpc, **changes))
        r = run_drop(s, a.controller, model=model, envelope=envelope)
        m = r.metrics
        slowest.append(round(float(m["max_solve_time_ms"]), 1))
        first.append(round(float(r.log.solve_time[0]) * 1e3, 1))
        fallbacks.append(int(m["fallback_count"]))
        hits += bool(m["through_window"])
        lateral.append(round(float(m["window_lateral_error_m"]), 3))
        vertical.append(round(float(m["window_vertical_error_m"]), 3))
    miss = np.hypot(lateral, vertical)
    print(json.dumps({
        "controller": a.controller, "turbulence": a.turbulence, "dispersion": a.dispersion,
        "seeds": [a.first, a.end], "nmpc": changes, "lateral_m": lateral, "vertical_m": vertical,
        "median_abs_lateral_m": float(np.median(np.abs(lateral))),
        "median_abs_vertical_m": float(np.median(np.abs(vertical))),
        "median_miss_m": float(np.median(miss)), "hits": hits,
        "slowest_step_ms": slowest, "first_step_ms": first, "fallbacks": fallbacks,
        "max_slowest_step_ms": max(slowest),
    }))


if __name__ == "__main__":
    main(sys.argv[1:])
