"""Planner coverage over the release envelope, against an independent reachability check.

Run from the repository root::

    python bench/guidance_envelope.py                # window and ground grids, JSON on stdout
    python bench/guidance_envelope.py --quick        # 2 heights x 1 distance x 4 directions
    python bench/guidance_envelope.py --check-all    # also run the check on planned releases
    python bench/guidance_envelope.py --directions 4 # winds from 0, 90, 180, 270 deg only
    python bench/guidance_envelope.py --out result.json

The grid is the issue's: release heights 60/100/150 m above the target x distances 120/200 m out
along the facade normal of the default drop (window centre ``[0, 0, 10]``, normal 180 deg, final
flown north), calm air and winds of 2, 3.66 and 5 m/s from 12 directions (222 releases per
target), released on the approach track's wind-triangle heading at the design brake, as
``mpc_parafoil.flight.drop`` does. Targets: the window, and a ground point at its foot (heights then
above the ground).

Each release is planned (``plan`` with the budget of ``TurnBudget.from_model``) and, when the
planner refuses (or with ``--check-all`` always), checked by
:class:`mpc_parafoil.guidance.reachability.ReachabilityCheck` (a point-mass trajectory
optimisation on the polar and the turn limits, no margins, a 30 m final). A release is *flyable*
when it was planned (the validated plan is a witness) or the check found a trajectory.
Classes: ``planned``, ``last_resort`` (planned on the unmargined glide range), ``refused_reach``
(the planner's out-of-reach refusal), ``refused_pattern`` (a pattern gap). Targets of the issue:
0 pattern-gap refusals, ``coverage = planned / flyable >= 0.98``, ``refused_flyable = 0``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from machine import describe, emit  # bench/machine.py

from mpc_parafoil import build_model, load_vehicle, trim
from mpc_parafoil.analysis.polar import glide_polar, turn_performance
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.guidance.envelope import GlideEnvelope, wind_triangle
from mpc_parafoil.guidance.planner import GroundTarget, TurnBudget, WindowTarget, plan
from mpc_parafoil.guidance.reachability import ReachabilityCheck

HEIGHTS, DISTANCES, SPEEDS = (60.0, 100.0, 150.0), (120.0, 200.0), (2.0, 3.66, 5.0)
CENTRE, NORMAL = np.array([0.0, 0.0, 10.0]), 180.0


def releases(quick: bool, directions: int) -> list[tuple[float, float, float, float]]:
    """(height, distance, wind speed, wind from) of the grid."""
    heights, dists = ((60.0, 150.0), (120.0,)) if quick else (HEIGHTS, DISTANCES)
    dirs = (0.0, 90.0, 180.0, 270.0) if quick else tuple(360.0 / directions * k
                                                          for k in range(directions))
    winds = [(0.0, 0.0)] + [(s, d) for s in ((3.66,) if quick else SPEEDS) for d in dirs]
    return [(h, d, s, f) for h in heights for d in dists for s, f in winds]


def one(kind: str, h: float, d: float, speed: float, frm: float, ctx: dict[str, Any],
        check_all: bool) -> dict[str, Any]:
    a = math.radians(frm)
    w = np.array([-speed * math.cos(a), -speed * math.sin(a), 0.0])
    chi = math.radians(NORMAL + 180.0) % (2 * math.pi)
    if kind == "window":
        target: Any = WindowTarget(centre=CENTRE, normal_deg=NORMAL)
        p0 = np.array([CENTRE[0] - d * math.cos(chi), CENTRE[1] - d * math.sin(chi),
                       CENTRE[2] + h])
    else:
        target = GroundTarget(position=[CENTRE[0], CENTRE[1], 0.0])
        p0 = np.array([CENTRE[0] - d * math.cos(chi), CENTRE[1] - d * math.sin(chi), h])
    heading, _ = wind_triangle(chi, w, ctx["v_design"])
    row: dict[str, Any] = {"target": kind, "height_m": h, "distance_m": d, "wind_m_s": speed,
                           "wind_from_deg": frm}
    t0 = time.perf_counter()
    try:
        p = plan(p0, heading, target, ctx["envelope"], w, budget=ctx["budget"])
        row["class"] = "last_resort" if p.last_resort else "planned"
        row.update(pattern=p.pattern, brake=p.brake, authority=p.authority)
    except GuidanceError as exc:
        msg = str(exc)
        row["class"] = "refused_pattern" if msg.startswith("plan:") else "refused_reach"
        row["message"] = msg
    row["plan_time_s"] = time.perf_counter() - t0
    if row["class"].startswith("refused") or check_all:
        t0 = time.perf_counter()
        res = ctx["check"].check(p0, heading, target, w)
        row.update(check_flyable=res.flyable, check_time_s=time.perf_counter() - t0)
    return row


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    classes = ("planned", "last_resort", "refused_reach", "refused_pattern")
    out: dict[str, Any] = {c: sum(r["class"] == c for r in rows) for c in classes}
    planned = [r for r in rows if r["class"] in ("planned", "last_resort")]
    refused_flyable = [r for r in rows if r["class"].startswith("refused")
                       and r.get("check_flyable")]
    flyable = len(planned) + len(refused_flyable)
    checked_planned = [r for r in planned if "check_flyable" in r]
    out.update(n=len(rows), flyable=flyable, refused_flyable=len(refused_flyable),
               coverage=len(planned) / flyable if flyable else None,
               plan_time_mean_s=float(np.mean([r["plan_time_s"] for r in rows])),
               plan_time_max_s=float(np.max([r["plan_time_s"] for r in rows])))
    if checked_planned:
        out["check_confirms_planned"] = (sum(bool(r["check_flyable"]) for r in checked_planned)
                                         / len(checked_planned))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--check-all", action="store_true")
    ap.add_argument("--targets", default="window,ground")
    ap.add_argument("--directions", type=int, default=12, help="wind directions (default 12)")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    polar, turns = glide_polar(model), turn_performance(model)
    budget = TurnBudget.from_model(model)
    ctx = {"envelope": GlideEnvelope.from_polar(polar, turns), "budget": budget,
           "check": ReachabilityCheck(polar, turns, budget),
           "v_design": trim(model, 0.5).horizontal_speed}
    rows = []
    for kind in args.targets.split(","):
        for h, d, s, f in releases(args.quick, args.directions):
            rows.append(one(kind, h, d, s, f, ctx, args.check_all))
            print(f"{kind} {h:g} m {d:g} m {s:g} m/s from {f:g}: {rows[-1]['class']}"
                  f"{' (check: flyable)' if rows[-1].get('check_flyable') else ''}",
                  file=sys.stderr, flush=True)
    result: dict[str, Any] = {"benchmark": "guidance_envelope", "machine": describe(),
                              "command": " ".join(["python", "bench/guidance_envelope.py",
                                                   *(argv if argv is not None else sys.argv[1:])])}
    for kind in args.targets.split(","):
        sel = [r for r in rows if r["target"] == kind]
        result[kind] = {"all": summarise(sel),
                        "by_wind_m_s": {f"{s:g}": summarise([r for r in sel if r["wind_m_s"] == s])
                                        for s in sorted({r["wind_m_s"] for r in sel})},
                        "by_height_m": {f"{h:g}": summarise([r for r in sel if r["height_m"] == h])
                                        for h in sorted({r["height_m"] for r in sel})}}
    result["refused"] = [{k: r[k] for k in ("target", "height_m", "distance_m", "wind_m_s",
                                             "wind_from_deg", "class", "message",
                                             "check_flyable")}
                         for r in rows if r["class"].startswith("refused")]
    emit(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
