"""The NMPC's weights on seeded default drops: the table of docs/controllers.md ("Defaults").

    python docs/nmpc_weights.py TURBULENCE FIRST_SEED END_SEED [FIELD=VALUE ...]
        [--dispersion M] [--controller nmpc]

flies ``DropScenario(seed=k, turbulence=TURBULENCE, dispersion=M)`` for ``k`` in
``[FIRST_SEED, END_SEED)`` with the NMPC's settings ``FIELD=VALUE`` replaced (perfect
navigation) and prints one JSON object: the lateral and vertical errors at the facade plane per
seed (m) and their medians; a VALUE that is not a number is passed as a string
(``hessian=euler``). ``--controller lmpc`` flies the linear MPC on the same seeds (the
fields are then ignored).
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


def _value(text: str) -> float | str:
    """A field's value: a number where it parses as one, else the string (``hessian=euler``)."""
    try:
        return float(text)
    except ValueError:
        return text


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("turbulence", choices=("none", "light", "moderate", "severe"))
    ap.add_argument("first", type=int)
    ap.add_argument("end", type=int)
    ap.add_argument("fields", nargs="*", metavar="FIELD=VALUE")
    ap.add_argument("--dispersion", type=float, default=0.0)
    ap.add_argument("--controller", default="nmpc", choices=("nmpc", "lmpc", "pp"))
    a = ap.parse_args(argv)
    changes = {k: _value(v) for k, v in (f.split("=", 1) for f in a.fields)}
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    perf = performance(model)
    envelope = GlideEnvelope.from_polar(perf.polar(), perf.turns)
    lateral, vertical = [], []
    for seed in range(a.first, a.end):
        s = DropScenario(seed=seed, turbulence=a.turbulence, dispersion=a.dispersion)
        s = dataclasses.replace(s, nmpc=dataclasses.replace(s.nmpc, **changes))
        m = run_drop(s, a.controller, model=model, envelope=envelope).metrics
        lateral.append(round(float(m["window_lateral_error_m"]), 3))
        vertical.append(round(float(m["window_vertical_error_m"]), 3))
    miss = np.hypot(lateral, vertical)
    print(json.dumps({
        "controller": a.controller, "turbulence": a.turbulence, "dispersion": a.dispersion,
        "seeds": [a.first, a.end], "nmpc": changes, "lateral_m": lateral, "vertical_m": vertical,
        "median_abs_lateral_m": float(np.median(np.abs(lateral))),
        "median_abs_vertical_m": float(np.median(np.abs(vertical))),
        "median_miss_m": float(np.median(miss)),
    }))


if __name__ == "__main__":
    main(sys.argv[1:])
