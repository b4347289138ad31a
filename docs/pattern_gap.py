"""Why an energy re-plan finds no pattern: the lengths the path families can fly, measured.

Flies one seeded default window drop (light turbulence, perfect navigation, lmpc) and keeps the
arguments of every re-plan the :class:`~mpc_parafoil.guidance.replan.Replanner` attempts (it
calls :func:`mpc_parafoil.guidance.planning.plan`; this script wraps the name the re-planner
imported, for this process only). For the first failed attempt, or the one at ``--time``, it
prints per final length and brake the air-path length the descent needs (``V T``), the
shortest Dubins path, and what the families of :mod:`mpc_parafoil.guidance.air_path` reach
on a fine grid of their parameter (400 values, no bisection): the longest path no longer than
the need and the shortest longer than it. A need far between the two is a pattern gap of a
vehicle with a minimum turn radius (a need below the shortest path: out of reach).

    python docs/pattern_gap.py [--seed 5] [--time T]

prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from mpc_parafoil.flight.drop import DropScenario, run_drop
from mpc_parafoil.guidance import air_path, replan
from mpc_parafoil.guidance.approach import approach, final_tracks
from mpc_parafoil.guidance.planning import brake_order


def _reach(pb: air_path.AirProblem) -> dict[str, float]:
    """Lengths the families fly on a fine grid of their parameter (no bisection)."""
    r, base = pb.radius, pb.shortest_length()
    grid = (2.0 * math.pi * r + 4.0 * r) * np.linspace(0.0, 1.0, 400) ** 1.5
    # the paths' lengths, release run included
    lengths = np.array([air_path._length(air_path._family_prims(pb, f, w, float(v), sd))
                        for f, w, sd in air_path.family_specs() for v in grid])
    lengths = lengths[np.isfinite(lengths)]
    below, above = lengths[lengths <= pb.length], lengths[lengths > pb.length]
    return {"radius_m": round(r, 1), "needed_m": round(pb.length, 1),
            "shortest_m": round(base, 1),
            "longest_short_of_need_m": round(float(below.max()), 1) if below.size else None,
            "shortest_beyond_need_m": round(float(above.min()), 1) if above.size else None}


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--time", type=float, help="the attempt at this time, s (default: first)")
    a = ap.parse_args(argv)
    calls: list[tuple[tuple, dict]] = []
    inner = replan.plan

    def recording(*args, **kwargs):
        calls.append((args, kwargs))
        return inner(*args, **kwargs)

    replan.plan = recording
    try:
        r = run_drop(DropScenario(seed=a.seed, turbulence="light"), "lmpc")
    finally:
        replan.plan = inner
    events = r.log.meta["replans"]
    attempts = [e for e in events if e["message"] != "too close to the target"]
    pick = [i for i, e in enumerate(attempts)
            if (a.time is None and not e["success"]) or (a.time is not None
                                                          and abs(e["time_s"] - a.time) < 1e-6)]
    if not pick:
        print(json.dumps({"seed": a.seed, "events": events}, indent=1))
        return
    i = pick[0]
    (p0, psi, target, env, w, s), kw = calls[i][0][:6], calls[i][1]
    budget, rows = kw["budget"], []
    for final in kw["final_lengths"]:
        chi_f = final_tracks(target, p0, w, s)[0]
        for brake in brake_order(env, chi_f, w, s.max_brake, s.target_authority):
            apr = approach(p0, psi, target, env, w, s, budget, chi_f, final, brake)
            if apr is not None:
                rows.append({"final_m": final, "brake": round(brake, 3), **_reach(apr.problem)})
    print(json.dumps({"seed": a.seed, "event": attempts[i],
                      "position_m": [round(float(x), 1) for x in p0],
                      "mean_wind_m_s": [round(float(x), 2) for x in w], "rows": rows},
                     indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
