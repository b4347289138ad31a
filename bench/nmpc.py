"""Nonlinear MPC step time: real-time iteration vs SQP to convergence vs IPOPT, per horizon.

Run from the repository root::

    python bench/nmpc.py                 # full run, prints one JSON object on stdout
    python bench/nmpc.py --quick         # smoke test: 1 repeat, fewer steps, N in (10, 20)
    python bench/nmpc.py --out result.json

For each horizon ``N`` at ``dt = 0.25 s`` a closed loop is flown once on ``warg-2006`` /
``rigid6`` (RK4 plant at 13 sub-steps, wind 1, 0.5, 0 m/s) by the RTI controller, tracking a
reference that glides straight, then turns at 3 deg/s. The recorded ``(x0, refs, wind, u_prev)``
sequence is then replayed by every method, in order (RTI and SQP warm-started from their own
shifted previous solution, IPOPT from its own too, on the first ``ipopt_steps`` problems only: it
takes about a second per solve). ``rti`` is the default controller (the QP condensed onto
DAQP), ``rti_osqp`` the same with the sparse QP on OSQP (what the generated C runs). Repeats are
interleaved, the method order rotated; times are the median and 99th percentile of the per-step
wall times (``step_ms``) and process CPU times (``step_cpu_ms``) of ``NonlinearMPC.solve``
pooled over the repeats. See ``bench/README.md``.
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
from machine import describe, emit, load_average  # bench/machine.py

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.model.integrators import rk4_step

DT = 0.25
WIND = np.array([1.0, 0.5, 0.0])
TURN_RATE = np.deg2rad(3.0)
TARGET_MS = 5.0  # RTI step, N = 20, median, in Python
METHODS = ("rti", "rti_osqp", "sqp", "ipopt")
# method -> NMPCSettings overrides ("rti_osqp": the sparse QP on OSQP, as the generated C runs)
SETTINGS: dict[str, dict[str, Any]] = {"rti": {"solver": "rti"},
                                       "rti_osqp": {"solver": "rti", "qp_solver": "osqp"},
                                       "sqp": {"solver": "sqp"}, "ipopt": {"solver": "ipopt"}}


@dataclass(frozen=True)
class Config:
    """Size of one run."""

    repeats: int
    steps: int
    ipopt_steps: int
    horizons: tuple[int, ...]


FULL = Config(repeats=3, steps=60, ipopt_steps=5, horizons=(10, 20, 40))
QUICK = Config(repeats=1, steps=12, ipopt_steps=2, horizons=(10, 20))


def _reference(tp: Any, t0: float, N: int, x_alt: float) -> tuple[np.ndarray, np.ndarray]:
    """Positions (3, N) and courses over ground (N) at ``t0 + dt k``: a straight 5 s glide,
    then a 3 deg/s turn (of the heading), drifting with the wind; the course is the direction
    of the reference's own ground velocity, so the two references agree (the NMPC's default
    ``heading_error="course"``)."""
    t = t0 + DT * np.arange(1, N + 1)
    V = tp.horizontal_speed
    psi = TURN_RATE * np.clip(t - 5.0, 0.0, None)
    straight = np.minimum(t, 5.0) * V
    R = V / TURN_RATE
    tt = np.clip(t - 5.0, 0.0, None)
    pn = straight + R * np.sin(TURN_RATE * tt)
    pe = R * (1.0 - np.cos(TURN_RATE * tt))
    course = np.arctan2(V * np.sin(psi) + WIND[1], V * np.cos(psi) + WIND[0])
    return np.vstack([pn + WIND[0] * t, pe + WIND[1] * t, x_alt - tp.sink_rate * t]), course


def _ms(v: list[float]) -> dict[str, float]:
    a = np.asarray(v) * 1e3
    return {"median": float(f"{np.median(a):.4g}"), "p99": float(f"{np.percentile(a, 99):.4g}"),
            "max": float(f"{a.max():.4g}")}


def run(cfg: Config, log: Any) -> dict[str, Any]:
    """Fly, replay, summarize."""
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    tp = trim(model, 0.5)
    plant = rk4_step(model, 13)
    cases: dict[str, Any] = {}
    target = None
    for N in cfg.horizons:
        log(f"N = {N}: building")
        ctrl, setup = {}, {}
        for m in METHODS:
            t0 = time.perf_counter()
            ctrl[m] = NonlinearMPC(model, NMPCSettings(dt=DT, horizon=N, **SETTINGS[m]))
            setup[m] = float(f"{time.perf_counter() - t0:.3g}")
        x = tp.x.copy()
        x[2], x[5] = 500.0, 0.1
        u = np.array([0.5, 0.0])
        problems = []
        for k in range(cfg.steps):
            ref, hd = _reference(tp, k * DT, N, 500.0)
            problems.append((x.copy(), ref, hd, WIND, u.copy()))
            r = ctrl["rti"].solve(x, ref, hd, WIND, u)
            u = r.u
            x = np.asarray(plant(x, u, WIND, DT), dtype=float).ravel()
        samples: dict[str, list[Any]] = {m: [] for m in METHODS}
        for rep in range(cfg.repeats):
            log(f"N = {N}: repeat {rep + 1}/{cfg.repeats}")
            j = rep % len(METHODS)
            order = METHODS[j:] + METHODS[:j]
            for m in order:
                c = ctrl[m]
                c.reset()
                gc.collect()
                seq = problems[:cfg.ipopt_steps] if m == "ipopt" else problems
                out = []
                for p in seq:
                    c0, t0 = time.process_time(), time.perf_counter()
                    r = c.solve(*p)
                    out.append((time.perf_counter() - t0, r, time.process_time() - c0))
                samples[m].append(out)
        res: dict[str, Any] = {"N": N, "dt": DT, "steps": cfg.steps, "setup_seconds": setup,
                               "compiled_linearization": ctrl["rti"].compiled}
        for m in METHODS:
            flat = [s for rep in samples[m] for s in rep[1:]]  # first step: cold start
            res[m] = {
                "step_ms": _ms([w for w, _, _ in flat]),
                # CPU time of the process (all threads): what the step costs, less sensitive
                # than wall time to other jobs on a shared machine
                "step_cpu_ms": _ms([cpu for _, _, cpu in flat]),
                "iterations_median": float(np.median([r.iterations for _, r, _ in flat])),
                "qp_iterations_median": (float(np.median([r.info.get("qp_iterations", 0)
                                                          for _, r, _ in flat]))
                                         if m != "ipopt" else None),
                "statuses": sorted({r.status.value for _, r, _ in flat}),
                "fallbacks": sum(r.fallback.value != "none" for _, r, _ in flat),
            }
        # quality: first input of RTI and SQP against IPOPT on the shared first steps
        k = min(cfg.ipopt_steps, len(problems))
        u_ip = np.array([r.u for _, r, _ in samples["ipopt"][0][:k]])
        res["first_input_max_abs_diff_vs_ipopt"] = {
            m: float(f"{np.abs(np.array([r.u for _, r, _ in samples[m][0][:k]]) - u_ip).max():.3g}")
            for m in ("rti", "rti_osqp", "sqp")}
        cases[f"N{N}"] = res
        if N == 20:
            target = res["rti"]["step_ms"]["median"]
    return {
        "benchmark": "mpc_parafoil nonlinear MPC per-step time: RTI vs SQP vs IPOPT",
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "date_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "config": {**asdict(cfg), "dt": DT, "wind": WIND.tolist(), "vehicle": "warg-2006",
                   "formulation": "rigid6", "turn_rate_deg_s": 3.0,
                   "settings": {k: v for k, v in asdict(NMPCSettings()).items()
                                if k not in ("horizon", "solver")}},
        "machine": {**describe(("casadi", "numpy", "osqp", "daqp")),
                    "load_average": load_average()},
        "cases": cases,
        "targets": {"rti_step_N20_median_ms": {
            "description": "RTI step for N = 20 under 5 ms median in Python",
            "target": TARGET_MS, "measured": target,
            "met": None if target is None else target < TARGET_MS}},
    }


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; always returns 0 (the target is reported, not enforced)."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smoke test")
    parser.add_argument("--out", type=Path, help="also write the JSON to this file")
    args = parser.parse_args(argv)

    def log(msg: str) -> None:
        print(f"[bench/nmpc] {msg}", file=sys.stderr, flush=True)

    result = run(QUICK if args.quick else FULL, log)
    result["quick"] = args.quick
    emit(result, args.out, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
