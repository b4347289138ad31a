"""Nonlinear MPC step time: real-time iteration vs SQP to convergence vs IPOPT vs do-mpc.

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
DAQP), ``rti_osqp`` the same with the sparse QP on OSQP (what the generated C runs),
``rti_exact`` and ``rti_euler`` the RTI with the exact Hessian of the Lagrangian and with
Gauss-Newton plus the dynamics' curvature by an Euler step (``hessian="exact"``, ``"euler"``;
not the default); ``sqp`` (exact Hessian, its default) and ``sqp_gn`` (Gauss-Newton) iterate to
convergence. Where do-mpc imports (``pip install -e '.[compare]'``), ``do_mpc`` solves the same
OCP on orthogonal collocation with IPOPT (``bench/nmpc_dompc.py``), else it is skipped with a
note. Repeats are interleaved, the method order rotated; times are the median and 99th
percentile of the per-step wall times (``step_ms``) and process CPU times (``step_cpu_ms``) of
each ``solve`` pooled over the repeats. First inputs are compared with IPOPT's on the shared
first steps and with the converged SQP's on every step. See ``bench/README.md``.
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
from machine import describe, emit, load_average  # bench/machine.py
from nmpc_dompc import DEGREE, DoMPCController, available  # bench/nmpc_dompc.py

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.model.integrators import rk4_step

DT = 0.25
WIND = np.array([1.0, 0.5, 0.0])
TURN_RATE = np.deg2rad(3.0)
TARGET_MS = 5.0  # RTI step, N = 20, median, in Python
RATIO_TARGET = 20.0  # do-mpc's step over the RTI's, median, N = 20 (issue 19)
METHODS = ("rti", "rti_osqp", "rti_exact", "rti_euler", "sqp", "sqp_gn", "ipopt")
# method -> NMPCSettings overrides ("rti_osqp": the sparse QP on OSQP, as the generated C runs;
# "sqp": the exact Hessian, its default; "sqp_gn", "rti_exact", "rti_euler" other Hessians)
SETTINGS: dict[str, dict[str, Any]] = {
    "rti": {"solver": "rti"}, "rti_osqp": {"solver": "rti", "qp_solver": "osqp"},
    "rti_exact": {"solver": "rti", "hessian": "exact"},
    "rti_euler": {"solver": "rti", "hessian": "euler"}, "sqp": {"solver": "sqp"},
    "sqp_gn": {"solver": "sqp", "hessian": "gauss-newton"}, "ipopt": {"solver": "ipopt"}}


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


def _record(model: Any, tp: Any, cfg: Config, N: int) -> list[tuple[Any, ...]]:
    """The closed loop flown once by the default RTI: its ``(x0, refs, courses, wind, u_prev)``."""
    plant = rk4_step(model, 13)
    rti = NonlinearMPC(model, NMPCSettings(dt=DT, horizon=N))
    x = tp.x.copy()
    x[2], x[5] = 500.0, 0.1
    u = np.array([0.5, 0.0])
    problems = []
    for k in range(cfg.steps):
        ref, hd = _reference(tp, k * DT, N, 500.0)
        problems.append((x.copy(), ref, hd, WIND, u.copy()))
        u = rti.solve(x, ref, hd, WIND, u).u
        x = np.asarray(plant(x, u, WIND, DT), dtype=float).ravel()
    return problems


def _replay(ctrl: dict[str, Any], problems: list[Any], cfg: Config, log: Any, N: int
            ) -> dict[str, list[Any]]:
    """Every method on the sequence, ``cfg.repeats`` times, interleaved, order rotated."""
    methods = list(ctrl)
    samples: dict[str, list[Any]] = {m: [] for m in methods}
    for rep in range(cfg.repeats):
        log(f"N = {N}: repeat {rep + 1}/{cfg.repeats}")
        j = rep % len(methods)
        for m in methods[j:] + methods[:j]:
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
    return samples


def _method_summary(m: str, flat: list[Any]) -> dict[str, Any]:
    res: dict[str, Any] = {
        "step_ms": _ms([w for w, _, _ in flat]),
        # CPU time of the process (all threads): what the step costs, less sensitive than
        # wall time to other jobs on a shared machine
        "step_cpu_ms": _ms([cpu for _, _, cpu in flat]),
        "statuses": sorted({r.status.value for _, r, _ in flat}),
    }
    if m == "do_mpc":
        return res
    its = [r.iterations for _, r, _ in flat]
    res.update({
        "iterations_median": float(np.median(its)), "iterations_max": int(max(its)),
        "qp_iterations_median": (float(np.median([r.info.get("qp_iterations", 0)
                                                  for _, r, _ in flat]))
                                 if m != "ipopt" else None),
        "fallbacks": sum(r.fallback.value != "none" for _, r, _ in flat)})
    if m.startswith("sqp"):
        kkt = max(max(r.primal_residual, r.dual_residual) for _, r, _ in flat)
        res["kkt_max"] = float(f"{kkt:.3g}")
        res["iterations_per_step"] = its
    return res


def _summarize(samples: dict[str, list[Any]], cfg: Config, n: int) -> dict[str, Any]:
    """Times, iterations and first-input gaps of every method at one horizon."""
    res: dict[str, Any] = {}
    for m in samples:
        res[m] = _method_summary(m, [s for rep in samples[m] for s in rep[1:]])  # 1st: cold
    first = {m: np.array([r.u for _, r, _ in samples[m][0]]) for m in samples}
    # the first input against IPOPT on the shared first steps, and against the converged
    # (exact-Hessian) SQP on every step
    k = min(cfg.ipopt_steps, n)
    res["first_input_max_abs_diff_vs_ipopt"] = {
        m: float(f"{np.abs(first[m][:k] - first['ipopt']).max():.3g}")
        for m in first if m != "ipopt"}
    gaps = {m: np.abs(first[m] - first["sqp"]).max(axis=1) for m in first
            if m not in ("ipopt", "sqp")}
    res["first_input_abs_diff_vs_sqp"] = {
        m: {"median": float(f"{np.median(g):.3g}"), "max": float(f"{g.max():.3g}")}
        for m, g in gaps.items()}
    if "do_mpc" in res:
        for key in ("step_ms", "step_cpu_ms"):
            res["do_mpc"][f"{key}_over_rti"] = float(
                f"{res['do_mpc'][key]['median'] / res['rti'][key]['median']:.3g}")
    return res


def run(cfg: Config, log: Any) -> dict[str, Any]:
    """Fly, replay, summarize."""
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    tp = trim(model, 0.5)
    cases: dict[str, Any] = {}
    target = None
    dompc = available()
    if dompc is None:
        log("do-mpc is not installed (pip install -e '.[compare]'): skipped")
    for N in cfg.horizons:
        log(f"N = {N}: building")
        ctrl: dict[str, Any] = {}
        setup = {}
        for m in METHODS + (("do_mpc",) if dompc else ()):
            t0 = time.perf_counter()
            ctrl[m] = (DoMPCStep(model, NMPCSettings(dt=DT, horizon=N)) if m == "do_mpc" else
                       NonlinearMPC(model, NMPCSettings(dt=DT, horizon=N, **SETTINGS[m])))
            setup[m] = float(f"{time.perf_counter() - t0:.3g}")
        problems = _record(model, tp, cfg, N)
        samples = _replay(ctrl, problems, cfg, log, N)
        res: dict[str, Any] = {"N": N, "dt": DT, "steps": cfg.steps, "setup_seconds": setup,
                               "compiled_linearization": ctrl["rti"].compiled,
                               **_summarize(samples, cfg, len(problems))}
        cases[f"N{N}"] = res
        if N == 20:
            target = res["rti"]["step_ms"]["median"]
    return {
        "benchmark": "mpc_parafoil nonlinear MPC per-step time: RTI vs SQP vs IPOPT vs do-mpc",
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "date_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "config": {**asdict(cfg), "dt": DT, "wind": WIND.tolist(), "vehicle": "warg-2006",
                   "formulation": "rigid6", "turn_rate_deg_s": 3.0,
                   "settings": {k: v for k, v in asdict(NMPCSettings()).items()
                                if k not in ("horizon", "solver")},
                   "methods": SETTINGS, "do_mpc": dompc or "not installed",
                   "do_mpc_collocation": f"radau, {DEGREE} points, 1 element per interval"},
        "machine": {**describe(("casadi", "numpy", "osqp", "daqp", "do-mpc")),
                    "load_average": load_average()},
        "cases": cases,
        "targets": {"rti_step_N20_median_ms": {
            "description": "RTI step for N = 20 under 5 ms median in Python",
            "target": TARGET_MS, "measured": target,
            "met": None if target is None else target < TARGET_MS},
            "do_mpc_over_rti_N20": _ratio_target(cases.get("N20"))},
    }


def _ratio_target(res: dict[str, Any] | None) -> dict[str, Any]:
    """The RTI at least ``RATIO_TARGET`` times faster than do-mpc's step (median wall time)."""
    got = None if res is None or "do_mpc" not in res else res["do_mpc"]["step_ms_over_rti"]
    return {"description": f"do-mpc's median step over RTI's at N = 20, >= {RATIO_TARGET}",
            "target": RATIO_TARGET, "measured": got,
            "met": None if got is None else got >= RATIO_TARGET}


class DoMPCStep:
    """do-mpc behind the bench's controller calls: ``reset`` and ``solve(*problem)``."""

    def __init__(self, model: Any, settings: NMPCSettings) -> None:
        self._c = DoMPCController(model, settings)
        self.compiled = False

    def reset(self) -> None:
        self._c.reset()

    def solve(self, *problem: Any) -> Any:
        u, ok = self._c.solve(*problem)
        return SimpleNamespace(u=u, status=SimpleNamespace(value="solved" if ok else "failed"))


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
