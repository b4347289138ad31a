"""The NMPC step's floor set by its exact RK4 sensitivities, and what fewer sub-steps cost.

Run from the repository root::

    python bench/nmpc_floor.py              # prints one JSON object on stdout
    python bench/nmpc_floor.py --quick      # fewer repetitions and sequences
    python bench/nmpc_floor.py --out result.json
    python bench/nmpc_floor.py --vehicle warg-2006-seed-inertia   # the seed's inertia J_1

The generated NMPC step (``mpc-parafoil codegen nmpc``) spends most of its time in the exact
sensitivities of its RK4 shooting intervals. This benchmark measures the parts of that cost on
``warg-2006`` / ``rigid6`` at the default settings (``N = 20``, ``dt = 0.25 s``):

1. **Stiffness.** The fastest mode of the model over the trims the controller examines
   (:func:`mpc_parafoil.analysis.stiffness.rk4_step_limit`: straight glides and the tightest turns
   in the brake box; the yaw damping) bounds the classical RK4 step (``2.785 / |lambda|`` for a real
   mode), hence a minimum number of sub-steps per interval.
2. **Arithmetic.** CasADi instructions of one sub-step with its exact ``12 x 14`` sensitivity,
   built as the controller builds it (``NonlinearMPC._interval``).
3. **Time.** The interval Jacobians of the whole horizon (``FJ.map(N)``) and the condensed
   linearization, compiled with ``-O2`` as the generated Makefile does, median of the calls
   of rounds that visit every sub-step count in turn. ``floor_ms`` is the interval Jacobians
   at the minimum stable sub-step count: a time no RTI step of this formulation goes below on
   this machine, before condensing and the QP.
4. **Accuracy.** The largest position error over the horizon against a 250-sub-step RK4
   reference, for seeded brake sequences (five steady turns, the rest random), per sub-step
   count: what fewer sub-steps would cost in prediction.

Times depend on the machine's load: compare the ratios within one run. See ``bench/README.md``.
"""

from __future__ import annotations

import argparse
import math
import sys
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from machine import describe, emit, load_average  # bench/machine.py
from timing import dense, native_timer  # bench/timing.py

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.analysis.stiffness import rk4_step_limit
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.control.nmpc import NX, NMPCSettings, NonlinearMPC

TARGET_MS = 1.0  # C RTI step, N = 20, median
SUBSTEPS = (11, 12, 13)
REFERENCE_SUBSTEPS = 250
SEED = 0


def _stiffness(model: Any, settings: NMPCSettings) -> dict[str, Any]:
    """The model's RK4 stability limit over the trims the controller examines."""
    lim = rk4_step_limit(model, settings.trim_brakes())
    glides = {f"{ds:g}": float(f"{rk4_step_limit(model, [(ds, 0.0)]).rate:.4g}")
              for ds in (0.0, 0.25, 0.5, 0.75, 1.0)}
    return {"fastest_rate_per_s": float(f"{lim.rate:.4g}"),
            "at_delta_s_delta_a": [lim.delta_s, lim.delta_a],
            "rk4_max_step_s": float(f"{lim.step:.4g}"),
            "min_stable_substeps": math.ceil(settings.dt / lim.step - 1e-9),
            "straight_glide_fastest_rate_per_s_by_delta_s": glides}


def _substep_instructions(FJ: ca.Function) -> int:
    """Instructions of the RK4 sub-step with its exact Jacobians that the controller's interval
    Jacobian ``FJ`` (``NonlinearMPC._interval``) calls."""
    for k in range(FJ.n_instructions()):
        node = FJ.instruction_MX(k)
        if not node.is_null() and node.is_call():
            sub = node.which_function()
            if sub.name() == "nmpc_rk4_sub":
                return int(sub.n_instructions())
    raise RuntimeError(f"{FJ.name()}: expected a call of nmpc_rk4_sub, got none")


def _prediction_errors(model: Any, dt: float, N: int, sequences: int
                       ) -> dict[str, dict[str, float]]:
    """Largest position error over the horizon against the fine reference, per sub-step count."""
    rng = np.random.default_rng(SEED)
    tp = trim(model, 0.5)
    steppers = {n: NonlinearMPC(model, NMPCSettings(dt=dt, horizon=N, substeps=n,
                                                    compile=False))._interval()[0]
                for n in (*SUBSTEPS, REFERENCE_SUBSTEPS)}
    errors: dict[int, list[float]] = {n: [] for n in SUBSTEPS}
    turns = (0.3, -0.6, 1.0, 0.1, -0.2)
    for k in range(sequences):
        if k < len(turns):
            U = np.tile([0.5, turns[k]], (N, 1))
        else:
            U = np.c_[rng.uniform(0.0, 1.0, N), rng.uniform(-1.0, 1.0, N)]
        wind = [rng.normal(0.0, 3.0), rng.normal(0.0, 3.0), 0.0]
        xs = {n: np.asarray(tp.x, dtype=float).copy() for n in steppers}
        worst = dict.fromkeys(SUBSTEPS, 0.0)
        for j in range(N):
            for n, F in steppers.items():
                xs[n] = np.asarray(F(xs[n], U[j], wind), dtype=float).ravel()
            for n in SUBSTEPS:
                err = float(np.max(np.abs(xs[n][:3] - xs[REFERENCE_SUBSTEPS][:3])))
                worst[n] = max(worst[n], err)
        for n in SUBSTEPS:
            errors[n].append(worst[n])
    return {str(n): {"median_m": float(f"{np.median(v):.3g}"), "max_m": float(f"{max(v):.3g}")}
            for n, v in errors.items()}


def run(quick: bool, log: Any, vehicle: str = "warg-2006") -> dict[str, Any]:
    """Measure, summarize."""
    model = build_model(load_vehicle(vehicle), "rigid6")
    base = NMPCSettings()
    dt, N = base.dt, base.horizon
    rounds, sequences = (5, 8) if quick else (30, 30)
    stiff = _stiffness(model, base)
    min_substeps = stiff["min_stable_substeps"]
    tp = trim(model, 0.5)
    rng = np.random.default_rng(SEED)
    X = np.tile(np.asarray(tp.x, dtype=float)[:, None], (1, N + 1))
    X += 1e-2 * rng.standard_normal(X.shape)
    U = np.tile([[0.5], [0.1]], (1, N))
    wind = np.array([1.0, 0.5, 0.0])
    w = np.r_[X.ravel(order="F"), U.ravel(order="F"), np.zeros(2 * N)]
    timers: dict[int, tuple[Any, Any]] = {}
    ops: dict[int, int] = {}
    for n in sorted({min_substeps, *SUBSTEPS}):
        log(f"{n} sub-steps: building and compiling")
        mpc = NonlinearMPC(model, NMPCSettings(substeps=n, compile=False))
        p = np.zeros(mpc.np_)
        p[:NX] = X[:, 0]
        p[NX + 5 * N:NX + 5 * N + 3] = wind
        FJ = mpc._interval()[1]
        ops[n] = _substep_instructions(FJ)
        ins = [X[:, :N].ravel(order="F"), U.ravel(order="F"), np.tile(wind, N)]
        timers[n] = (native_timer(dense(FJ.map(N)), ins), native_timer(mpc._step_lin, [w, p]))
    # rounds over all cases in turn, so that a change of the machine's load hits all of them
    samples: dict[int, tuple[list[float], list[float]]] = {n: ([], []) for n in timers}
    for _ in range(rounds):
        for n, (t_int, t_lin) in timers.items():
            samples[n][0].extend(t_int(10))
            samples[n][1].extend(t_lin(10))
    cases: dict[str, Any] = {}
    for n, (s_int, s_lin) in samples.items():
        t_i, t_l = float(np.median(s_int)), float(np.median(s_lin))
        cases[str(n)] = {
            "substep_s": float(f"{dt / n:.4g}"),
            "h_lambda": float(f"{stiff['fastest_rate_per_s'] * dt / n:.3g}"),
            "stable": n >= min_substeps,
            "instructions_per_substep": ops[n],
            "instructions_per_step": ops[n] * n * N,
            "interval_jacobians_us": float(f"{t_i:.4g}"),
            "linearization_us": float(f"{t_l:.4g}"),
            "interval_share_of_linearization": float(f"{t_i / t_l:.3g}"),
            "us_per_substep": float(f"{t_i / (n * N):.3g}"),
            "giga_instructions_per_s": float(f"{ops[n] * n * N / t_i / 1e3:.3g}"),
        }
    log("prediction errors")
    accuracy = _prediction_errors(model, dt, N, sequences)
    floor = cases[str(min_substeps)]["interval_jacobians_us"] / 1e3
    return {
        "benchmark": "mpc_parafoil NMPC: the step-time floor of exact RK4 sensitivities",
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "date_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "config": {"vehicle": vehicle, "formulation": "rigid6", "dt": dt, "horizon": N,
                   "default_substeps": base.n_substeps, "compile_flags": ["-O2"],
                   "rounds_of_10_calls": rounds, "sequences": sequences, "seed": SEED,
                   "reference_substeps": REFERENCE_SUBSTEPS},
        "machine": {**describe(("casadi", "numpy")), "load_average": load_average()},
        "stiffness": stiff,
        "cases": cases,
        "prediction_error_over_horizon": accuracy,
        "floor": {"description": ("interval Jacobians of one RTI step at the minimum stable "
                                  "sub-step count, before condensing and the QP"),
                  "floor_ms": float(f"{floor:.3g}"), "target_ms": TARGET_MS,
                  "floor_over_target": float(f"{floor / TARGET_MS:.3g}")},
    }


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; always returns 0 (the floor is reported, not enforced)."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions and sequences")
    parser.add_argument("--out", type=Path, help="also write the JSON to this file")
    parser.add_argument("--vehicle", default="warg-2006", help="vehicle name or file")
    args = parser.parse_args(argv)

    def log(msg: str) -> None:
        print(f"[bench/nmpc_floor] {msg}", file=sys.stderr, flush=True)

    result = run(args.quick, log, args.vehicle)
    result["quick"] = args.quick
    emit(result, args.out, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
