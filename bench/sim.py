"""Open-loop simulation speed: real-time factors of the simulator and of a numpy baseline.

Run from the repository root::

    python bench/sim.py                 # full run, prints one JSON object on stdout
    python bench/sim.py --quick         # smoke test: fewer repeats, shorter flights
    python bench/sim.py --out result.json

The real-time factor (RTF) of a case is simulated seconds / wall seconds of one call, the median
over interleaved repeats (every repeat runs every case once, so slow phases of a shared machine
hit all cases alike). Compilation is done once before the timed repeats and reported separately
(``setup_seconds``), by default into a fresh temporary cache so that the cold compile is measured.
See ``bench/README.md`` for what each number means.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from machine import describe, emit, load_average  # bench/machine.py

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.jit import CompileError, find_compiler
from mpc_parafoil.simulation.simulate import Simulator, release_state, simulate, simulate_batch

TARGET_RTF_RIGID6 = 5000.0  # one rigid6 trajectory, compiled, x real time
TARGET_OVER_NUMPY = 100.0  # rigid6 compiled RTF / numpy seed6 baseline RTF
TARGET_RTF_ONE_SHOT = 5000.0  # one-shot simulate(..., compile=True) of a 60 s flight, x real time
ONE_SHOT_S = 60.0  # s, flight of the one-shot case


@dataclass(frozen=True)
class Config:
    """Durations and sizes of one benchmark run (all times in s)."""

    repeats: int
    dt: float
    t_single: float  # one compiled trajectory, rigid6 and seed6
    t_vm: float  # one trajectory through CasADi's virtual machine
    batch_size: int
    t_batch: float
    batch_threads: int
    t_numpy: float  # numpy RK4 baseline
    altitude: float  # release altitude, m (no ground stop: stop_altitude=None)


FULL = Config(repeats=7, dt=0.01, t_single=100.0, t_vm=100.0, batch_size=1000, t_batch=30.0,
              batch_threads=2, t_numpy=5.0, altitude=3000.0)
QUICK = Config(repeats=3, dt=0.01, t_single=100.0, t_vm=5.0, batch_size=50, t_batch=5.0,
               batch_threads=2, t_numpy=0.5, altitude=3000.0)

RIGID6_CONTROLS = (0.1, 0.2)  # delta_s, delta_a: a steady right turn
# seed6 at dt = 0.01 s diverges with any asymmetric brake (seed defect 4, stiff yaw): symmetric only
SEED6_CONTROLS = (0.2, 0.0)
WIND = (2.0, 1.0, 0.0)  # m/s north-east-up, constant


def _load_baseline() -> ModuleType:
    path = Path(__file__).resolve().parent / "numpy_seed6.py"
    spec = importlib.util.spec_from_file_location("numpy_seed6", path)
    if spec is None or spec.loader is None:
        raise RuntimeError(f"{path}: expected an importable module")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _seconds(fn: Callable[[], Any]) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def _compiler_version() -> str:
    try:
        cc = find_compiler()
    except CompileError:
        return "none"
    try:
        out = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return cc
    return f"{cc}: {out.stdout.splitlines()[0] if out.stdout else '?'}"


def _machine() -> dict[str, Any]:
    return {**describe(("casadi", "numpy")), "compiler": _compiler_version()}


def run(cfg: Config, log: Callable[[str], None]) -> dict[str, Any]:
    """Set up, time every case ``cfg.repeats`` times interleaved, and return the result record."""
    baseline = _load_baseline()
    warg, seed_veh = load_vehicle("warg-2006"), load_vehicle("seed-2006-verbatim")
    r6, s6 = build_model(warg, "rigid6"), build_model(seed_veh, "seed6")
    x0 = release_state(cfg.altitude)
    n_batch = round(cfg.t_batch / cfg.dt)
    setup: dict[str, float] = {}

    log("compiling (cold cache) ...")
    setup["rigid6_compile_cold"], sim_r6 = _seconds(lambda: Simulator(r6, cfg.dt, compile=True))
    setup["rigid6_construct_cached"], _ = _seconds(lambda: Simulator(r6, cfg.dt, compile=True))
    setup["seed6_compile_cold"], sim_s6 = _seconds(lambda: Simulator(s6, cfg.dt, compile=True))
    setup["seed6_construct_cached"], _ = _seconds(lambda: Simulator(s6, cfg.dt, compile=True))
    setup["rigid6_vm_construct"], vm_r6 = _seconds(lambda: Simulator(r6, cfg.dt))
    setup["seed6_vm_construct"], vm_s6 = _seconds(lambda: Simulator(s6, cfg.dt))
    if not (sim_r6.compiled_ok and sim_s6.compiled_ok):
        raise CompileError("bench: expected a working C compiler, compile=True fell back to the VM")

    rng = np.random.default_rng(20260514)
    B = cfg.batch_size
    X0 = np.tile(x0, (B, 1))
    X0[:, 5] = rng.uniform(-np.pi, np.pi, B)  # heading, rad
    X0[:, 6] += rng.uniform(-1.0, 1.0, B)  # u, m/s
    X0[:, 8] += rng.uniform(-0.5, 0.5, B)  # w, m/s
    UB = np.column_stack([rng.uniform(0.0, 0.5, B), rng.uniform(-0.5, 0.5, B)])

    def batch(threads: int) -> np.ndarray:
        return simulate_batch(r6, X0, UB, WIND, cfg.t_batch, cfg.dt, compile=True,
                              threads=threads)

    setup["batch_compile_cold"], _ = _seconds(
        lambda: simulate_batch(r6, X0[:2], UB[:2], WIND, cfg.t_batch, cfg.dt, compile=True)
    )
    rhs = baseline.Seed6Numpy(seed_veh)
    n_numpy = round(cfg.t_numpy / cfg.dt)

    def single(
        sim: Simulator, controls: tuple[float, float], t_final: float
    ) -> Callable[[], float]:
        def go() -> float:
            traj = sim.run(x0, controls, WIND, t_final, stop_altitude=None)
            if traj.status != "completed":
                raise RuntimeError(f"bench: expected a completed flight, got {traj.status}")
            return float(traj.t[-1] - traj.t[0])

        return go

    def batch_case(threads: int = cfg.batch_threads) -> float:
        out = batch(threads)
        if not np.all(np.isfinite(out)):
            raise RuntimeError("bench: expected finite batch trajectories")
        return B * n_batch * cfg.dt

    def batch_case_serial() -> float:
        return batch_case(1)

    def numpy_case() -> float:
        xs = baseline.rk4(rhs, x0, SEED6_CONTROLS, WIND, cfg.dt, n_numpy)
        if not np.all(np.isfinite(xs)):
            raise RuntimeError("bench: expected a finite numpy trajectory")
        return n_numpy * cfg.dt

    def one_shot() -> float:
        traj = simulate(r6, x0, RIGID6_CONTROLS, WIND, ONE_SHOT_S, cfg.dt,
                        stop_altitude=None, compile=True)
        if traj.status != "completed":
            raise RuntimeError(f"bench: expected a completed flight, got {traj.status}")
        return float(traj.t[-1] - traj.t[0])

    cases: dict[str, Callable[[], float]] = {
        "rigid6_compiled": single(sim_r6, RIGID6_CONTROLS, cfg.t_single),
        "rigid6_one_shot_60s": one_shot,
        "rigid6_reused_60s": single(sim_r6, RIGID6_CONTROLS, ONE_SHOT_S),
        "rigid6_vm": single(vm_r6, RIGID6_CONTROLS, cfg.t_vm),
        "seed6_compiled": single(sim_s6, SEED6_CONTROLS, cfg.t_single),
        "seed6_vm": single(vm_s6, SEED6_CONTROLS, cfg.t_vm),
        "rigid6_batch_compiled": batch_case,
        "rigid6_batch_compiled_1thread": batch_case_serial,
        "seed6_numpy_baseline": numpy_case,
    }
    for fn in cases.values():  # warm-up: first calls, page faults, caches
        fn()

    load_before = load_average()
    samples: dict[str, list[float]] = {name: [] for name in cases}
    walls: dict[str, list[float]] = {name: [] for name in cases}
    for rep in range(cfg.repeats):
        log(f"repeat {rep + 1}/{cfg.repeats}")
        for name, fn in cases.items():
            wall, simulated = _seconds(fn)
            samples[name].append(simulated / wall)
            walls[name].append(wall)
    load_after = load_average()

    rtf = {name: statistics.median(v) for name, v in samples.items()}
    ratios = {
        "rigid6_compiled_over_numpy": rtf["rigid6_compiled"] / rtf["seed6_numpy_baseline"],
        "seed6_compiled_over_numpy": rtf["seed6_compiled"] / rtf["seed6_numpy_baseline"],
        "rigid6_compiled_over_vm": rtf["rigid6_compiled"] / rtf["rigid6_vm"],
        "seed6_compiled_over_vm": rtf["seed6_compiled"] / rtf["seed6_vm"],
        "rigid6_vm_over_numpy": rtf["rigid6_vm"] / rtf["seed6_numpy_baseline"],
        "batch_over_single_compiled": rtf["rigid6_batch_compiled"] / rtf["rigid6_compiled"],
        "batch_threads_speedup": rtf["rigid6_batch_compiled"]
        / rtf["rigid6_batch_compiled_1thread"],
    }
    pairs = {
        "rigid6_compiled_over_numpy": ("rigid6_compiled", "seed6_numpy_baseline"),
        "seed6_compiled_over_numpy": ("seed6_compiled", "seed6_numpy_baseline"),
        "rigid6_compiled_over_vm": ("rigid6_compiled", "rigid6_vm"),
        "seed6_compiled_over_vm": ("seed6_compiled", "seed6_vm"),
    }
    ratios_paired = {
        name: statistics.median(a / b for a, b in zip(samples[num], samples[den], strict=True))
        for name, (num, den) in pairs.items()
    }
    targets = {
        "rigid6_compiled_rtf": {
            "target": TARGET_RTF_RIGID6,
            "measured": rtf["rigid6_compiled"],
            "met": rtf["rigid6_compiled"] >= TARGET_RTF_RIGID6,
        },
        "rigid6_one_shot_60s_rtf": {
            "target": TARGET_RTF_ONE_SHOT,
            "measured": rtf["rigid6_one_shot_60s"],
            "met": rtf["rigid6_one_shot_60s"] >= TARGET_RTF_ONE_SHOT,
        },
        "rigid6_compiled_over_numpy": {
            "target": TARGET_OVER_NUMPY,
            "measured": ratios["rigid6_compiled_over_numpy"],
            "met": ratios["rigid6_compiled_over_numpy"] >= TARGET_OVER_NUMPY,
        },
    }

    # honesty checks of the baseline: same right-hand side, same trajectory
    rhs_ref = s6.xdot(x0, SEED6_CONTROLS, WIND)
    rhs_diff = float(np.abs(rhs(x0, np.array(SEED6_CONTROLS), np.array(WIND)) - rhs_ref).max()
                     / np.abs(rhs_ref).max())
    xs_np = baseline.rk4(rhs, x0, SEED6_CONTROLS, WIND, cfg.dt, n_numpy)
    xs_c = sim_s6.run(x0, SEED6_CONTROLS, WIND, n_numpy * cfg.dt, stop_altitude=None).x
    traj_diff = float(np.abs(xs_np - xs_c[: len(xs_np)]).max())

    return {
        "benchmark": "mpc_parafoil open-loop simulation speed "
                     "(real-time factor = simulated s / wall s)",
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "date_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "config": asdict(cfg),
        "cases": {
            "rigid6_compiled": f"warg-2006 rigid6, one {cfg.t_single:g} s flight, dt={cfg.dt}, "
                               "Simulator(compile=True).run (incl. air data, Trajectory)",
            "rigid6_one_shot_60s": f"same model, one {ONE_SHOT_S:g} s flight, "
                                   "simulate(..., compile=True) called anew each time "
                                   f"(target >= {TARGET_RTF_ONE_SHOT:g} x real time)",
            "rigid6_reused_60s": f"the same {ONE_SHOT_S:g} s flight through the reused "
                                 "Simulator(compile=True)",
            "rigid6_vm": f"same model, {cfg.t_vm:g} s, Simulator(compile=False): CasADi VM",
            "seed6_compiled": f"seed-2006-verbatim seed6, one {cfg.t_single:g} s flight, "
                              "compile=True",
            "seed6_vm": f"seed-2006-verbatim seed6, {cfg.t_vm:g} s, compile=False",
            "rigid6_batch_compiled": f"warg-2006 rigid6, {B} flights x {cfg.t_batch:g} s, "
                                     f"simulate_batch(compile=True, threads={cfg.batch_threads}); "
                                     "RTF = flights * duration / wall",
            "rigid6_batch_compiled_1thread": "the same batch with threads=1",
            "seed6_numpy_baseline": f"bench/numpy_seed6.py, plain numpy RHS + RK4 loop, "
                                    f"{cfg.t_numpy:g} s of seed6 flight",
        },
        "inputs": {
            "x0": x0.tolist(),
            "rigid6_controls": RIGID6_CONTROLS,
            "seed6_controls": SEED6_CONTROLS,
            "wind_neu_m_s": WIND,
            "batch_seed": 20260514,
        },
        "machine": _machine(),
        "load_average_before_after": [load_before, load_after],
        "setup_seconds": setup,
        "real_time_factor": rtf,
        "real_time_factor_samples": samples,
        "wall_seconds_median": {name: statistics.median(v) for name, v in walls.items()},
        "ratios": ratios,
        "ratios_paired_median": ratios_paired,
        "targets": targets,
        "all_targets_met": all(t["met"] for t in targets.values()),
        "checks": {
            "numpy_rhs_max_rel_diff_vs_casadi": rhs_diff,
            "numpy_rk4_vs_compiled_seed6_max_abs_diff": traj_diff,
        },
    }


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; returns the exit code (0 also when a target is missed)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smoke test: few repeats, short runs")
    parser.add_argument("--out", type=Path, help="also write the JSON to this file")
    parser.add_argument("--cache", type=Path,
                        help="compile cache folder (default: a fresh temporary one, removed after)")
    args = parser.parse_args(argv)
    cfg = QUICK if args.quick else FULL

    def log(msg: str) -> None:
        print(f"[bench/sim] {msg}", file=sys.stderr, flush=True)

    tmp = None
    old = os.environ.get("MPC_PARAFOIL_CACHE")
    if args.cache is None:
        tmp = tempfile.mkdtemp(prefix="mpc_parafoil_bench_")
        os.environ["MPC_PARAFOIL_CACHE"] = tmp
    else:
        os.environ["MPC_PARAFOIL_CACHE"] = str(args.cache)
    try:
        result = run(cfg, log)
        result["quick"] = args.quick
        result["cache"] = "fresh temporary folder" if tmp else str(args.cache)
    finally:
        if old is None:
            os.environ.pop("MPC_PARAFOIL_CACHE", None)
        else:
            os.environ["MPC_PARAFOIL_CACHE"] = old
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    emit(result, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
