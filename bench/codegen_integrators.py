"""The NMPC's generated C on each integrator, side by side: step time, sizes, prediction, damping.

Run from the repository root::

    python bench/codegen_integrators.py                  # JSON on stdout
    python bench/codegen_integrators.py --quick          # 40 rows, 3 timing rounds, 8 sequences
    python bench/codegen_integrators.py --out result.json

For the default NMPC (``NMPCSettings()``, warg-2006, N = 20, the condensed QP on DAQP) with
only the shooting interval changed, ``rk4`` (13 sub-steps), ``rk4x4`` (4, the default),
``radau2x1``, ``radau2x2`` and ``radau3x1`` (Radau IIA, stages x steps per interval, the
default Newton iterations), the library is generated into a temporary folder, built (``-O2``)
and checked (:func:`mpc_parafoil.codegen.nmpc.check`: the seeded closed-loop rows through C and
the Python twin, no valgrind). The step times are then taken in rounds that visit every library
in turn (one run of the rows each), so that the machine's load hits all alike: the median over
the rounds of each round's median and 99th percentile of the thread CPU time per step, and
their ratios to ``rk4``'s.

Beside the C: the largest position error over the 5 s horizon of the controller's own
interval function against a 250-sub-step RK4 reference on the seeded brake sequences of
``bench/implicit.py`` (median and max over the sequences), and the amplification ``|R|`` of
the model's fastest mode over one interval (exact: ``exp(lambda dt)``). With the cross
compiler installed the sizes include the Cortex-M7 build (``arm_text_bytes``,
``arm_ram_bytes``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from implicit import REFERENCE_SUBSTEPS, _prediction_errors, _sequences  # bench/implicit.py
from machine import describe, emit, load_average  # bench/machine.py

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.analysis.stiffness import rk4_growth
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.codegen import common
from mpc_parafoil.codegen import nmpc as gen
from mpc_parafoil.codegen.onboard import arm_sizes
from mpc_parafoil.collocation import CollocationSettings, amplification
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.control.nmpc_settings import INTEGRATORS
from mpc_parafoil.model.integrators import rk4_step

CASES = {"rk4": ("rk4", 1, 13), "rk4x4": ("rk4", 1, 4), "radau2x1": ("radau2", 1, 0),
         "radau2x2": ("radau2", 2, 0), "radau3x1": ("radau3", 1, 0)}
"""label: (integrator, integrator_steps, substeps): RK4 with 13 sub-steps (the earlier default,
by a 20 ms accuracy rule; the reference of the ratios), with 4 (the default on warg-2006, the
62.5 ms rule; stable: its fastest mode allows 0.168 s), and the collocation intervals."""
KEEP = ("max_abs_diff", "iterations_match", "c_iterations_mean", "code_bytes",
        "static_ram_bytes", "arm_text_bytes", "arm_ram_bytes", "arm_compiler",
        "alloc_calls_after_init", "python_step_us_median")


def _damping(mpc: NonlinearMPC, lam: complex) -> float:
    s = mpc.settings
    if s.integrator == "rk4":
        n = mpc.substeps
        return float(f"{abs(float(rk4_growth(lam * s.dt / n))) ** n:.3g}")
    st = CollocationSettings("radau", INTEGRATORS[s.integrator], s.integrator_steps,
                             s.newton_iterations)
    amp = abs(float(amplification(st, lam * s.dt / s.integrator_steps)))
    return float(f"{amp ** s.integrator_steps:.3g}")


def run(quick: bool, log: Any) -> dict[str, Any]:
    """Generate, build, check and time every case; the JSON object."""
    steps, rounds, sequences = (40, 3, 8) if quick else (200, 7, 30)
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    mpcs = {k: NonlinearMPC(model, replace(NMPCSettings(), integrator=i, integrator_steps=m,
                                           substeps=n)) for k, (i, m, n) in CASES.items()}
    lim = mpcs["rk4"].step_limit
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        libs, rows = {}, {}
        for key, mpc in mpcs.items():
            log(f"{key}: generate, build, check")
            lib = gen.generate(mpc, Path(tmp) / key, "warg-2006")
            common.build(lib)
            report = gen.check(lib, mpc, steps, repeats=1, valgrind=False)
            report.update(arm_sizes(lib))
            out[key] = {k: report[k] for k in KEEP if k in report}
            libs[key], rows[key] = lib, gen.sample_rows(mpc, steps)
        med: dict[str, list[float]] = {k: [] for k in libs}
        p99: dict[str, list[float]] = {k: [] for k in libs}
        for r in range(rounds):
            log(f"timing round {r + 1} of {rounds}")
            for key, lib in libs.items():
                t = common.run_timing(lib, rows[key], 1)
                med[key].append(t["cpu_median_us"])
                p99[key].append(t["cpu_p99_us"])
    log("prediction errors")
    seqs = _sequences(model, NMPCSettings().horizon, sequences)
    ref = rk4_step(model, REFERENCE_SUBSTEPS)
    args = ref.mx_in()[:3]
    reference = ca.Function("ref", args, [ref(*args, NMPCSettings().dt)])
    tp = trim(model, 0.5)
    acc = _prediction_errors({k: m.problem.functions["interval"] for k, m in mpcs.items()},
                             reference, np.asarray(tp.x, dtype=float), seqs)
    base_med, base_p99 = float(np.median(med["rk4"])), float(np.median(p99["rk4"]))
    for key, mpc in mpcs.items():
        m, p = float(np.median(med[key])), float(np.median(p99[key]))
        out[key].update({
            "integrator": mpc.settings.integrator, "integrator_steps":
            mpc.settings.integrator_steps, "substeps": mpc.substeps,
            "newton_iterations": mpc.settings.newton_iterations,
            "c_step_cpu_us_median": round(m, 1), "c_step_cpu_us_p99": round(p, 1),
            "ratio_median_over_rk4": round(m / base_med, 3),
            "ratio_p99_over_rk4": round(p / base_p99, 3),
            "position_error_over_horizon": acc[key],
            "fastest_mode_damping_per_interval": _damping(mpc, lim.eigenvalue)})
    return {"steps": steps, "timing_rounds": rounds, "sequences": sequences,
            "fastest_mode": {"rate_per_s": float(f"{lim.rate:.4g}"),
                             "eigenvalue_per_s": [float(f"{lim.eigenvalue.real:.4g}"),
                                                  float(f"{lim.eigenvalue.imag:.4g}")],
                             "at_delta_s_delta_a": [lim.delta_s, lim.delta_a],
                             "exact_damping_per_interval": float(
                                 f"{abs(np.exp(lim.eigenvalue * NMPCSettings().dt)):.3g}")},
            "cases": out}


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; always returns 0."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="40 rows, 3 timing rounds, 8 sequences (200, 7, 30)")
    parser.add_argument("--out", type=Path, help="also write the JSON to this file")
    args = parser.parse_args(argv)

    def log(msg: str) -> None:
        print(f"[bench/codegen_integrators] {msg}", file=sys.stderr, flush=True)

    result: dict[str, Any] = {
        "benchmark": "mpc_parafoil: the NMPC's generated C on each integrator",
        "command": " ".join(["python", "bench/codegen_integrators.py", *(argv or sys.argv[1:])]),
        "date_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "machine": {**describe(("casadi", "numpy", "daqp")),
                    "load_average_start": load_average()}}
    result.update(run(args.quick, log))
    result["machine"]["load_average_end"] = load_average()
    emit(result, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
