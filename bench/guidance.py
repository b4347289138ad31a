"""Per-step guidance time: the references an autopilot computes at each step of a default drop.

Run from the repository root::

    python bench/guidance.py                 # full run, prints one JSON object on stdout
    python bench/guidance.py --quick         # smoke test: 2 repeats on every 4th step
    python bench/guidance.py --out result.json

The default drop (``run_drop(DropScenario(), "lmpc")``) is flown once, untimed. Then, at every
autopilot step of it, the navigation estimate of that time is replayed through the guidance
calls the autopilots make, with their arguments (``MPCAutopilot``'s airspeed, turn-rate limit and
lookahead settings, the scenario's ``dt`` and horizon):

* ``heading_reference``: pursuit with ``max_turn_rate``, as ``MPCAutopilot`` calls it;
* ``position_reference``: ``beyond_end="extend"``, the design trim's sink rate, as
  ``NMPCAutopilot`` calls it;
* ``lookahead_command``.

Then the drop's release plan is made again ``repeats`` times (``plan_drop``, in the same
process: the model's trims are cached, so this is the planner's search and the plan's build,
what a re-plan costs): ``plan_drop_ms``.

A step's time is the wall time of the three calls; every repeat replays every step once and the
reported times are the median and the 99th percentile of the per-step times pooled over the
repeats (also per call). See ``bench/README.md`` for what each number means.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
from machine import describe, emit, load_average  # bench/machine.py

from mpc_parafoil import build_model, load_vehicle, trim
from mpc_parafoil.flight.autopilot import MPCAutopilot
from mpc_parafoil.flight.drop import DropScenario, plan_drop, run_drop
from mpc_parafoil.guidance.lookahead import lookahead_command
from mpc_parafoil.guidance.reference import heading_reference, position_reference
from mpc_parafoil.world.navigation import Estimate

CALLS = ("heading_reference", "position_reference", "lookahead_command")


@dataclass(frozen=True)
class Config:
    """Size of one benchmark run."""

    repeats: int
    stride: int  # replay every stride-th autopilot step


FULL = Config(repeats=5, stride=1)
QUICK = Config(repeats=2, stride=4)


def _percentile(values: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(values), q))


def _stats_ms(values: list[float]) -> dict[str, float]:
    ms = [1e3 * v for v in values]
    return {"median": round(statistics.median(ms), 4), "p99": round(_percentile(ms, 99.0), 4),
            "max": round(max(ms), 4)}


def run(cfg: Config, log: Callable[[str], None]) -> dict[str, Any]:
    """Fly the default drop once, then time the guidance calls along it."""
    scenario = DropScenario()
    model = build_model(load_vehicle(scenario.vehicle), "rigid6")
    t0 = time.perf_counter()
    drop = run_drop(scenario, "lmpc", model=model)
    drop_wall = time.perf_counter() - t0
    log(f"default drop flown in {drop_wall:.2f} s ({drop.log.ctrl_t.size} autopilot steps)")
    path = drop.plan.path
    settings = scenario.lmpc
    autopilot = MPCAutopilot(model, path, settings)
    airspeed = autopilot.horizontal_airspeed
    max_turn_rate = autopilot.max_turn_rate
    lookahead = autopilot.lookahead
    sink = trim(model, settings.design_brake).sink_rate
    dt, horizon = settings.dt, settings.horizon
    flog = drop.log
    estimates = []
    for t in flog.ctrl_t[::cfg.stride]:
        i = int(np.searchsorted(flog.est_t, t + 1e-9, side="right")) - 1
        estimates.append(Estimate(t=float(flog.est_t[i]), x=np.array(flog.est_x[i]),
                                  wind=np.array(flog.est_wind[i]), gyro_bias=np.zeros(3),
                                  covariance=np.eye(17)))

    def call(name: str, est: Estimate) -> Any:
        if name == "heading_reference":
            return heading_reference(path, est, est.wind, airspeed, dt, horizon,
                                     method="pursuit", settings=lookahead,
                                     max_turn_rate=max_turn_rate)
        if name == "position_reference":
            return position_reference(path, est, est.wind, airspeed, sink, dt, horizon,
                                      settings=lookahead, beyond_end="extend")
        return lookahead_command(path, est, est.wind, lookahead, airspeed)

    for est in estimates[:3]:  # warm-up
        for name in CALLS:
            call(name, est)
    per_call: dict[str, list[float]] = {name: [] for name in CALLS}
    per_step: list[float] = []
    per_repeat: list[float] = []
    load_before = load_average()
    for r in range(cfg.repeats):
        steps = []
        for est in estimates:
            total = 0.0
            for name in CALLS:
                start = time.perf_counter()
                call(name, est)
                elapsed = time.perf_counter() - start
                per_call[name].append(elapsed)
                total += elapsed
            steps.append(total)
        per_step.extend(steps)
        per_repeat.append(round(1e3 * statistics.median(steps), 4))
        log(f"repeat {r + 1}/{cfg.repeats}: median step {per_repeat[-1]:.3f} ms")
    plans = []
    for _ in range(cfg.repeats):  # the release plan again, warm: the model's trims are made
        start = time.perf_counter()
        plan_drop(scenario, model)
        plans.append(time.perf_counter() - start)
    log(f"plan_drop: median {1e3 * statistics.median(plans):.1f} ms")
    load_after = load_average()
    return {
        "benchmark": "mpc_parafoil per-step guidance time along the default drop (ms)",
        "command": " ".join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]]),
        "date_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "config": asdict(cfg),
        "inputs": {
            "scenario": "DropScenario() defaults, controller 'lmpc'",
            "path_segments": path.n_segments,
            "path_length_m": round(float(path.length()), 3),
            "steps_replayed": len(estimates),
            "dt_s": dt,
            "horizon": horizon,
            "horizontal_airspeed_m_s": round(airspeed, 6),
            "max_turn_rate_rad_s": round(max_turn_rate, 6),
            "sink_rate_m_s": round(sink, 6),
            "lookahead": lookahead.to_dict(),
        },
        "machine": describe(("numpy", "scipy", "casadi")),
        "load_average_before_after": [load_before, load_after],
        "step_ms": _stats_ms(per_step),
        "step_ms_median_per_repeat": per_repeat,
        "call_ms": {name: _stats_ms(v) for name, v in per_call.items()},
        "plan_drop_ms": _stats_ms(plans),
        "drop_wall_seconds": round(drop_wall, 3),
    }


def main(argv: list[str] | None = None) -> int:
    """Command line entry point; returns 0."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="smoke test: 2 repeats on every 4th step")
    parser.add_argument("--out", type=Path, help="also write the JSON to this file")
    args = parser.parse_args(argv)
    cfg = QUICK if args.quick else FULL

    def log(msg: str) -> None:
        print(f"[bench/guidance] {msg}", file=sys.stderr, flush=True)

    result = run(cfg, log)
    result["quick"] = args.quick
    emit(result, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
