"""Implicit Runge-Kutta (Radau IIA) intervals against the NMPC's RK4: cost, accuracy, damping.

Run from the repository root::

    python bench/implicit.py              # prints one JSON object on stdout
    python bench/implicit.py --quick      # fewer repetitions and sequences
    python bench/implicit.py --out result.json

For each vehicle (``warg-2006-seed-inertia``, today's stiff inertia, and ``warg-2006``) in
``rigid6`` at the NMPC's default interval (``dt = 0.25 s``, ``N = 20``), and each integrator:

* ``rk4``: the NMPC's own interval Jacobian (``NonlinearMPC._interval``) with the sub-steps
  the controller picks from the model's RK4 stability limit (``stiffness.rk4_step_limit``);
* ``radau<s>x<M>`` (and ``gauss2x1`` for comparison): :func:`mpc_parafoil.collocation.
  collocation_interval` with ``s`` stages and ``M`` steps, started from the explicit predictor
  ``k_i = f(x0)`` (``cold_jacobian``, what a controller without stored stages calls) with
  ``newton`` iterations, and warm-started from the converged stages scaled by 1.01
  (``jacobian``, what an RTI iteration would call with the previous iteration's stages);

it reports

1. **cost**: CasADi instructions of one interval with its 12 x 14 sensitivities, and the
   median time of the ``N = 20`` intervals of one RTI linearization (``.map(N)``) compiled
   with ``-O2`` by ``mpc_parafoil.jit``; rounds visit every case in turn, so compare ratios
   (``ratios``: each case's time over ``rk4``'s, in the same run);
2. **accuracy**: the largest position error over a 5 s horizon (20 x 0.25 s) against a
   250-sub-step RK4 reference, over seeded brake sequences (five steady turns, the rest
   random, a random wind), median and max over the sequences; for the collocation cases with
   the cold start at the case's Newton iterations and converged (8 iterations);
3. **damping of the yaw mode**: ``|R|`` over one interval of the fastest mode of the model's
   trims (``exp(lambda dt)`` is the exact value, 0 to printing precision);
4. ``linear_solve``: the stage system of Radau IIA 2 x 1 (24 x 24, 15 right-hand sides)
   solved by the module's SX LU without pivoting, by SX ``casadi.solve`` (symbolic QR) and by
   MX ``casadi.solve(..., "qr")`` (CasADi's sparse QR, code-generated): instructions and time.

Times depend on the machine's load: compare the ratios within one run. See ``bench/README.md``.
"""

from __future__ import annotations

import argparse
import sys
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from machine import describe, emit, load_average  # bench/machine.py
from timing import dense, native_timer  # bench/timing.py

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.analysis.stiffness import rk4_growth, rk4_step_limit
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.collocation import (
    CollocationSettings,
    amplification,
    collocation_interval,
    lu_factor,
    lu_solve,
    tableau,
)
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.integrators import rk4_step

VEHICLES = ("warg-2006-seed-inertia", "warg-2006")
CASES = (  # label, settings (scheme, stages, steps, Newton iterations from the cold start:
    # the fewest whose prediction error equals the converged one, see "newton_sweep")
    ("radau2x1", ("radau", 2, 1, 5)), ("radau2x2", ("radau", 2, 2, 4)),
    ("radau3x1", ("radau", 3, 1, 5)), ("gauss2x1", ("gauss", 2, 1, 5)),
)
SWEEP = (2, 3, 4, 5)
WARM_ITERATIONS = 2
CONVERGED_ITERATIONS = 8
REFERENCE_SUBSTEPS = 250
DIVERGED_M = 1.0  # a sequence whose position error exceeds this (or is not finite) diverged
SEED = 0


def _timer(f: ca.Function, inputs: list[np.ndarray]) -> Any:
    """A callable timing ``calls`` calls of ``f`` compiled with ``-O2``: their times, us."""
    return native_timer(dense(f), [np.ascontiguousarray(a, dtype=float).ravel(order="F")
                                   for a in inputs])


def _sequences(model: ParafoilModel, N: int, count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seeded brake sequences (N x 2) with a wind each: five steady turns, the rest random."""
    rng = np.random.default_rng(SEED)
    turns = (0.3, -0.6, 1.0, 0.1, -0.2)
    out = []
    for k in range(count):
        U = (np.tile([0.5, turns[k]], (N, 1)) if k < len(turns)
             else np.c_[rng.uniform(0.0, 1.0, N), rng.uniform(-1.0, 1.0, N)])
        out.append((U, np.array([rng.normal(0.0, 3.0), rng.normal(0.0, 3.0), 0.0])))
    return out


def _prediction_errors(steppers: dict[str, ca.Function], reference: ca.Function,
                       x0: np.ndarray, seqs: list[tuple[np.ndarray, np.ndarray]]
                       ) -> dict[str, dict[str, float]]:
    """Largest position error over the horizon per sequence, median and max, m."""
    errors: dict[str, list[float]] = {k: [] for k in steppers}
    for U, wind in seqs:
        xr = x0.copy()
        xs = {k: x0.copy() for k in steppers}
        worst = dict.fromkeys(steppers, 0.0)
        for u in U:
            xr = np.asarray(reference(xr, u, wind), dtype=float).ravel()
            for k, F in steppers.items():
                xs[k] = np.asarray(F(xs[k], u, wind), dtype=float).ravel()
                worst[k] = max(worst[k], float(np.max(np.abs(xs[k][:3] - xr[:3]))))
        for k in steppers:
            errors[k].append(worst[k])
    out = {}
    for k, v in errors.items():
        ok = [e for e in v if np.isfinite(e) and e <= DIVERGED_M]
        out[k] = {"median_m": float(f"{np.median(v):.3g}"), "max_m": float(f"{max(v):.3g}"),
                  "diverged_sequences": len(v) - len(ok),
                  "max_m_other_sequences": float(f"{max(ok):.3g}") if ok else None}
    return out


def _linear_solve(model: ParafoilModel) -> dict[str, Any]:
    """The stage system of Radau IIA 2 x 1 by three solves: instructions, and the functions to
    time (inputs: x, u, wind, K, right-hand sides)."""
    tb, h, n, s = tableau("radau", 2), 0.25, model.nx, 2
    x, u, w, K = ca.SX.sym("x", n), ca.SX.sym("u", 2), ca.SX.sym("w", 3), ca.SX.sym("K", n, s)
    xs = ca.SX.sym("xs", n)
    jac = ca.Function("jx", [xs, u, w], [ca.jacobian(model.dynamics(xs, u, w), xs)])
    Js = [jac(x + h * (tb.A[i, 0] * K[:, 0] + tb.A[i, 1] * K[:, 1]), u, w) for i in range(s)]
    M = ca.SX.eye(n * s) - h * ca.vertcat(*[ca.horzcat(*[tb.A[i, j] * Js[i] for j in range(s)])
                                            for i in range(s)])
    R = ca.SX.sym("R", n * s, n + 3)
    base = ca.Function("stage_matrix", [x, u, w, K, R], [ca.densify(M)])
    fs = {"sx_lu_no_pivoting": ca.Function("solve_lu", [x, u, w, K, R],
                                           [lu_solve(lu_factor(M), R)]),
          "sx_casadi_solve_qr": ca.Function("solve_sxqr", [x, u, w, K, R], [ca.solve(M, R)])}
    xm, um, wm = ca.MX.sym("x", n), ca.MX.sym("u", 2), ca.MX.sym("w", 3)
    Km, Rm = ca.MX.sym("K", n, s), ca.MX.sym("R", n * s, n + 3)
    Mf = ca.Function("Mf", [x, u, w, K], [M])
    fs["mx_linsol_qr"] = ca.Function("solve_mxqr", [xm, um, wm, Km, Rm],
                                     [ca.solve(Mf(xm, um, wm, Km), Rm, "qr")])
    return {"base": base, "functions": fs, "stage_matrix_nnz": int(M.nnz()),
            "stage_matrix_size": n * s}


def _cases(model: ParafoilModel, mpc: NonlinearMPC) -> dict[str, dict[str, ca.Function]]:
    """The Functions of every case: interval Jacobian to time, value functions to predict."""
    dt = mpc.settings.dt
    F, FJ = mpc._interval()
    out = {"rk4": {"timed": FJ, "cold": F}}
    for label, (scheme, s, steps, newton) in CASES:
        st = CollocationSettings(scheme, s, steps, newton)  # type: ignore[arg-type]
        it = collocation_interval(model.dynamics, dt, st, name=f"bench_{label}")
        warm = collocation_interval(model.dynamics, dt,
                                    CollocationSettings(scheme, s, steps,  # type: ignore[arg-type]
                                                        WARM_ITERATIONS), name=f"bench_{label}w")
        conv = collocation_interval(model.dynamics, dt,
                                    CollocationSettings(scheme, s, steps,  # type: ignore[arg-type]
                                                        CONVERGED_ITERATIONS),
                                    name=f"bench_{label}c")
        out[label] = {"timed": it.cold_jacobian, "cold": it.cold, "converged": conv.cold,
                      "warm_timed": warm.jacobian, "conv_value": conv.value,
                      "init": conv.initial_stages}
    return out


def _damping(mpc: NonlinearMPC, lam: complex) -> dict[str, float]:
    dt, n = mpc.settings.dt, mpc.substeps
    out = {"exact": float(f"{abs(np.exp(lam * dt)):.3g}"),
           "rk4": float(f"{float(rk4_growth(lam * dt / n)) ** n:.3g}")}
    for label, (scheme, s, steps, newton) in CASES:
        st = CollocationSettings(scheme, s, steps, newton)  # type: ignore[arg-type]
        out[label] = float(f"{float(amplification(st, lam * dt / steps)) ** steps:.3g}")
    return out


def _case_rows(labels: list[str], ops: dict[str, Any], med: dict[str, float],
               acc: dict[str, Any], damping: dict[str, float], substeps: int, N: int
               ) -> dict[str, Any]:
    """The JSON rows of the cases from the measured instructions, times and errors."""
    cases: dict[str, Any] = {}
    for label in labels:
        c: dict[str, Any] = {
            "instructions_per_interval": ops[label],
            "horizon_intervals_us": float(f"{med[label]:.4g}"),
            "us_per_interval": float(f"{med[label] / N:.3g}"),
            "position_error_over_horizon": acc[label],
            "yaw_mode_damping_per_interval": damping[label]}
        if label == "rk4":
            c["substeps"] = substeps
        else:
            scheme, s, steps, newton = dict(CASES)[label]
            warm = {"newton_iterations": WARM_ITERATIONS,
                    "instructions_per_interval": ops[label + "_warm"],
                    "horizon_intervals_us": float(f"{med[label + '_warm']:.4g}")}
            c.update({"scheme": scheme, "stages": s, "steps": steps, "newton_iterations_cold":
                      newton, "position_error_converged": acc[label + "_converged"],
                      "newton_sweep": {str(n): acc[f"{label}_n{n}"] for n in SWEEP},
                      "warm_start": warm})
        cases[label] = c
    return cases


def _vehicle(name: str, rounds: int, sequences: int, log: Any) -> dict[str, Any]:
    """Every measurement on one vehicle."""
    model = build_model(load_vehicle(name), "rigid6")
    base = NMPCSettings()
    dt, N = base.dt, base.horizon
    log(f"{name}: the NMPC's RK4 interval")
    mpc = NonlinearMPC(model, NMPCSettings(compile=False))
    lim = rk4_step_limit(model, base.trim_brakes())
    tp = trim(model, 0.5)
    rng = np.random.default_rng(SEED)
    X = np.tile(np.asarray(tp.x, dtype=float)[:, None], (1, N)) + 1e-2 * rng.standard_normal(
        (12, N))
    U = np.tile([[0.5], [0.1]], (1, N))
    W = np.tile(np.array([[1.0], [0.5], [0.0]]), (1, N))
    ins = [X.ravel(order="F"), U.ravel(order="F"), W.ravel(order="F")]
    fns = _cases(model, mpc)
    timers, ops = {}, {}
    for label, f in fns.items():
        log(f"{name}: compiling {label}")
        # the arithmetic of the expanded Function (the RK4 interval is MX calls of its sub-step)
        ops[label] = int(f["timed"].expand().n_instructions())
        timers[label] = _timer(f["timed"].map(N), ins)
        if "warm_timed" in f:
            Kc = np.asarray(f["conv_value"].map(N)(X, U, W, f["init"].map(N)(X, U, W))[1])
            ops[label + "_warm"] = int(f["warm_timed"].n_instructions())
            timers[label + "_warm"] = _timer(f["warm_timed"].map(N),
                                             [*ins, (1.01 * Kc).ravel(order="F")])
    ls = _linear_solve(model)
    ls_in = [X[:, 0], U[:, 0], W[:, 0], np.full(2 * model.nx, 0.1),
             rng.standard_normal(ls["stage_matrix_size"] * 15)]
    base_ops = int(ls["base"].n_instructions())
    for key, f in ls["functions"].items():
        timers["solve_" + key] = _timer(f, ls_in)
        # the MX function's instructions are calls, not arithmetic: not comparable
        ops["solve_" + key] = (int(f.n_instructions()) - base_ops if key != "mx_linsol_qr"
                               else None)
    timers["solve_stage_matrix_only"] = _timer(ls["base"], ls_in)
    samples: dict[str, list[float]] = {k: [] for k in timers}
    for _ in range(rounds):
        for k, t in timers.items():
            samples[k].extend(t(10))
    med = {k: float(np.median(v)) for k, v in samples.items()}
    log(f"{name}: prediction errors")
    seqs = _sequences(model, N, sequences)
    ref = rk4_step(model, REFERENCE_SUBSTEPS)
    args = ref.mx_in()[:3]
    reference = ca.Function("ref", args, [ref(*args, dt)])
    steppers = {"rk4": fns["rk4"]["cold"]}
    for label, (scheme, s, steps, _) in CASES:
        steppers[label] = fns[label]["cold"]
        steppers[label + "_converged"] = fns[label]["converged"]
        for n in SWEEP:
            st = CollocationSettings(scheme, s, steps, n)  # type: ignore[arg-type]
            steppers[f"{label}_n{n}"] = collocation_interval(model.dynamics, dt, st).cold
    acc = _prediction_errors(steppers, reference, np.asarray(tp.x, dtype=float), seqs)
    damping = _damping(mpc, lim.eigenvalue)
    cases = _case_rows(list(fns), ops, med, acc, damping, mpc.substeps, N)
    solve = {k[6:]: {"instructions": ops.get(k), "us": float(f"{med[k]:.3g}")}
             for k in timers if k.startswith("solve_")}
    return {
        "stiffness": {"fastest_rate_per_s": float(f"{lim.rate:.4g}"),
                      "eigenvalue_per_s": [float(f"{lim.eigenvalue.real:.4g}"),
                                           float(f"{lim.eigenvalue.imag:.4g}")],
                      "at_delta_s_delta_a": [lim.delta_s, lim.delta_a],
                      "rk4_max_step_s": float(f"{lim.step:.4g}"), "rk4_substeps": mpc.substeps},
        "cases": cases,
        "ratios_time_over_rk4": {k: float(f"{med[k] / med['rk4']:.3g}") for k in fns},
        "linear_solve": {"stage_matrix": [ls["stage_matrix_size"]] * 2,
                         "stage_matrix_nnz": ls["stage_matrix_nnz"], "right_hand_sides": 15,
                         "note": "us includes forming the stage matrix (solve_stage_matrix_only)",
                         **solve},
    }


def run(quick: bool, log: Any) -> dict[str, Any]:
    """Measure both vehicles."""
    rounds, sequences = (5, 8) if quick else (20, 30)
    return {
        "benchmark": "mpc_parafoil: implicit Runge-Kutta intervals against the NMPC's RK4",
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "date_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "config": {"formulation": "rigid6", "dt": NMPCSettings().dt,
                   "horizon": NMPCSettings().horizon, "compile_flags": ["-O2"],
                   "rounds_of_10_calls": rounds, "sequences": sequences, "seed": SEED,
                   "reference_substeps": REFERENCE_SUBSTEPS,
                   "warm_start": "converged stages x 1.01", "converged_iterations":
                   CONVERGED_ITERATIONS},
        "machine": {**describe(("casadi", "numpy")), "load_average": load_average()},
        "vehicles": {name: _vehicle(name, rounds, sequences, log) for name in VEHICLES},
    }


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; always returns 0."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions and sequences")
    parser.add_argument("--out", type=Path, help="also write the JSON to this file")
    args = parser.parse_args(argv)

    def log(msg: str) -> None:
        print(f"[bench/implicit] {msg}", file=sys.stderr, flush=True)

    result = run(args.quick, log)
    result["quick"] = args.quick
    emit(result, args.out, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
