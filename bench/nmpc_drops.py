"""The NMPC's integrators in the closed loop: the same seeded window drops flown with each.

Run from the repository root::

    python bench/nmpc_drops.py                      # 10 seeds per condition, JSON on stdout
    python bench/nmpc_drops.py --seeds 4 --integrators rk4 radau2x1
    python bench/nmpc_drops.py --out result.json

The default window drop (``DropScenario()``: warg-2006, released 60 m above and 120 m before
the window, 3.66 m/s crosswind, perfect navigation) flown by the NMPC of ``NMPCSettings()``
with only the shooting interval changed (``rk4x13``, ``rk4x4``: 13 or 4 RK4 sub-steps;
``radau<s>x<M>``: Radau IIA with ``s`` stages and ``M`` steps per interval, the default Newton
iterations), in two conditions, seeds ``0 .. S-1``, the same drops for every integrator:

* ``calm``: no turbulence, a 5 m (1-sigma) release dispersion (``docs/drop_table.py``'s
  drops; without dispersion every calm seed is the same flight);
* ``light``: light Dryden turbulence, no dispersion (``mpc-parafoil drop --controller nmpc
  --seed K --turbulence light``).

Per integrator and condition: drops through the window with the 95 % Wilson interval, RMS and
largest lateral and vertical error at the facade plane, fallbacks, the saturation fraction and
the largest solve time (machine-dependent, unlike the rest). ``docs/codegen.md`` uses it to
choose the default integrator.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
from machine import describe, emit, load_average  # bench/machine.py

from mpc_parafoil import build_model, glide_polar, load_vehicle, turn_performance
from mpc_parafoil.control.nmpc_settings import NMPCSettings
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.flight.drop import DropScenario, run_drop
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.montecarlo.stats import wilson_interval

INTEGRATORS = {"rk4x13": ("rk4", 1, 13), "rk4x4": ("rk4", 1, 4), "radau2x1": ("radau2", 1, 0),
               "radau2x2": ("radau2", 2, 0), "radau3x1": ("radau3", 1, 0)}
"""label: (integrator, integrator_steps, substeps): RK4 with 13 sub-steps (the earlier default,
the 20 ms rule) and 4 (the default on warg-2006, the 62.5 ms rule), the collocation intervals."""
CONDITIONS = {"calm": {"turbulence": "none", "dispersion": 5.0},
              "light": {"turbulence": "light", "dispersion": 0.0}}


def _summary(rows: list[dict[str, Any]], refused: int) -> dict[str, Any]:
    n = len(rows)
    hits = sum(bool(r["through_window"]) for r in rows)
    lat = np.array([r["window_lateral_error_m"] for r in rows], dtype=float)
    ver = np.array([r["window_vertical_error_m"] for r in rows], dtype=float)
    lo, hi = wilson_interval(hits, n) if n else (float("nan"), float("nan"))

    def rms(a: np.ndarray) -> float:
        return float(f"{np.sqrt(np.nanmean(a ** 2)):.4g}") if a.size else float("nan")

    def worst(a: np.ndarray) -> float:
        return float(f"{np.nanmax(np.abs(a)):.4g}") if a.size else float("nan")

    return {"drops": n, "planner_refused": refused, "through_window": hits,
            "wilson_95": [round(lo, 3), round(hi, 3)],
            "lateral_rms_m": rms(lat), "lateral_max_m": worst(lat),
            "vertical_rms_m": rms(ver), "vertical_max_m": worst(ver),
            "lateral_m": [float(f"{v:.4g}") for v in lat],
            "vertical_m": [float(f"{v:.4g}") for v in ver],
            "fallbacks": int(sum(r.get("fallback_count", 0) for r in rows)),
            "saturation_fraction_max": float(
                f"{max(r.get('saturation_fraction', 0.0) for r in rows):.3g}")
            if rows else None,
            "max_solve_time_ms": float(f"{max(r['max_solve_time_ms'] for r in rows):.4g}")
            if rows else None}


def run(seeds: int, labels: list[str], log: Any, conditions: list[str] | None = None
        ) -> dict[str, Any]:
    """Fly every drop; the JSON object."""
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    envelope = GlideEnvelope.from_polar(glide_polar(model), turn_performance(model))
    out: dict[str, Any] = {}
    for cond, kw in CONDITIONS.items():
        if conditions is not None and cond not in conditions:
            continue
        out[cond] = {}
        for label in labels:
            integ, steps, sub = INTEGRATORS[label]
            nmpc = replace(NMPCSettings(), integrator=integ, integrator_steps=steps,
                           substeps=sub)
            rows, refused = [], 0
            for seed in range(seeds):
                scenario = DropScenario(seed=seed, nmpc=nmpc, **kw)  # type: ignore[arg-type]
                try:
                    r = run_drop(scenario, "nmpc", model=model, envelope=envelope)
                except GuidanceError:
                    refused += 1
                    continue
                rows.append(dict(r.metrics))
                log(f"{cond} {label} seed {seed}: lateral "
                    f"{r.metrics['window_lateral_error_m']:.3f} m, vertical "
                    f"{r.metrics['window_vertical_error_m']:.3f} m")
            out[cond][label] = _summary(rows, refused)
    return out


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; always returns 0."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds per condition (10)")
    parser.add_argument("--integrators", nargs="+", choices=list(INTEGRATORS),
                        default=list(INTEGRATORS), help="which integrators (all)")
    parser.add_argument("--conditions", nargs="+", choices=list(CONDITIONS),
                        default=list(CONDITIONS), help="which conditions (both)")
    parser.add_argument("--out", type=Path, help="also write the JSON to this file")
    args = parser.parse_args(argv)

    def log(msg: str) -> None:
        print(f"[bench/nmpc_drops] {msg}", file=sys.stderr, flush=True)

    result: dict[str, Any] = {
        "benchmark": "mpc_parafoil: NMPC integrators on the same seeded window drops",
        "command": " ".join(["python", "bench/nmpc_drops.py", *(argv or sys.argv[1:])]),
        "date_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "machine": {**describe(("casadi", "numpy")), "load_average_start": load_average()},
        "conditions": CONDITIONS, "seeds": args.seeds}
    result["results"] = run(args.seeds, args.integrators, log, args.conditions)
    result["machine"]["load_average_end"] = load_average()
    emit(result, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
