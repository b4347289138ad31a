"""Where the window miss of a turbulent drop comes from: the table of docs/guidance.md.

For seeded default window drops (perfect navigation, so that the error is the guidance's and the
controller's, not the estimator's) this prints, per drop, the vertical and lateral error at the
facade plane and what explains the vertical one:

* ``authority_at_final``: the brake authority the rest of the path needed when the vehicle
  entered the final (:class:`~mpc_parafoil.guidance.energy.EnergyState`; 0 flattest glide,
  1 steepest; outside [0, 1] the brake alone could no longer make it);
* ``gust_final_m``: the vertical wind integrated over the final, m (positive: the air lifted
  the vehicle that much); ``gust_flight_m`` the same over the whole flight;
* ``band_release_m``: half the width of the brake's band over the release plan's whole path,
  m: the most the brake alone could ever take on either side of the middle;
* ``band_final_m``: half the width of the brake's band over the final, m: what the brake can
  take on either side of the middle;
* ``saturated_final``: the share of the final flown with the symmetric brake at 0 or 1;
* ``replans`` / ``replans_failed``: re-plans made and attempted in vain (with the commonest
  reason they failed).

    python docs/guidance_error.py [N] [--turbulence light] [--controller lmpc] [--no-replan]
        [--planner FIELD=VALUE ...] [--seeds S ...]

prints one JSON object (rows and the summary: the correlation of the vertical error with the
final's gust, the share of drops that entered the final beyond the band, the medians).
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import sys

import numpy as np

from mpc_parafoil.analysis.performance import performance
from mpc_parafoil.flight.drop import DropScenario, run_drop
from mpc_parafoil.guidance.energy import energy_state
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.guidance.planner_settings import PlannerSettings
from mpc_parafoil.model import build_model
from mpc_parafoil.model.vehicle import load_vehicle


def _row(seed: int, turbulence: str, controller: str, model, envelope, replan: bool,
         planner: PlannerSettings) -> dict:
    r = run_drop(DropScenario(seed=seed, turbulence=turbulence, replan=replan, planner=planner),
                 controller, model=model, envelope=envelope)
    log, plan = r.log, r.plan
    # the plan flown last: the final entry of the release plan is where the final starts unless
    # a re-plan moved it; the final's start is taken as the moment the vehicle passes the
    # release plan's final entry in north (the final of the default drop flies north)
    fe = plan.final_entry
    on_final = log.x[:, 0] >= fe[0]
    k0 = int(np.argmax(on_final)) if np.any(on_final) else len(log.t) - 1
    x0 = log.x[k0]
    lengths = plan.path.segment_lengths()
    along0 = float(lengths[:plan.legs[-1].first_segment].sum())
    wind0 = np.array([log.wind[k0, 0], log.wind[k0, 1], 0.0])
    e = energy_state(plan.path, along0 + float(x0[0] - fe[0]), float(x0[2]), envelope, wind0)
    dt = np.diff(log.t, prepend=log.t[0])
    gust = float(np.sum(log.wind[k0:, 2] * dt[k0:]))
    gust_flight = float(np.sum(log.wind[:, 2] * dt))
    band0 = energy_state(plan.path, 0.0, float(log.x[0, 2]), envelope, plan.wind)
    ds = log.u_cmd[k0:, 0]
    events = log.meta.get("replans", [])
    failed = [ev for ev in events if not ev["success"]]
    why = collections.Counter(ev["message"].split(":")[0] for ev in failed).most_common(1)
    return {
        "seed": seed,
        "vertical_m": r.metrics.get("window_vertical_error_m", math.nan),
        "lateral_m": r.metrics.get("window_lateral_error_m", math.nan),
        "authority_at_final": round(e.authority, 3),
        "excess_at_final_m": round(e.excess, 2),
        "band_final_m": round(0.5 * (e.drop_steep - e.drop_flat), 2),
        "gust_final_m": round(gust, 2),
        "gust_flight_m": round(gust_flight, 2),
        "band_release_m": round(0.5 * (band0.drop_steep - band0.drop_flat), 2),
        "saturated_final": round(float(np.mean((ds <= 1e-3) | (ds >= 1 - 1e-3))), 3),
        "replans": sum(ev["success"] for ev in events),
        "replans_failed": len(failed),
        "failed_because": why[0][0] if why else "",
    }


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", nargs="?", type=int, default=16)
    ap.add_argument("--turbulence", default="light")
    ap.add_argument("--controller", default="lmpc")
    ap.add_argument("--no-replan", action="store_true", help="fly the release plan only")
    ap.add_argument("--planner", nargs="*", default=[], metavar="FIELD=VALUE",
                    help="PlannerSettings fields of the plans and re-plans, e.g. wind_change=2")
    ap.add_argument("--seeds", type=int, nargs="*", help="seeds to fly (default 0 .. n-1)")
    a = ap.parse_args(argv)
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    perf = performance(model)
    envelope = GlideEnvelope.from_polar(perf.polar(), perf.turns)
    fields = {k: float(v) for k, v in (item.split("=", 1) for item in a.planner)}
    planner = PlannerSettings(**{k: int(v) if k in ("polygon_sides", "max_loops") else v
                                 for k, v in fields.items()})
    seeds = a.seeds if a.seeds else range(a.n)
    rows = [_row(k, a.turbulence, a.controller, model, envelope, not a.no_replan, planner)
            for k in seeds]
    v = np.array([r["vertical_m"] for r in rows], dtype=float)
    g = np.array([r["gust_final_m"] for r in rows])
    gf = np.array([r["gust_flight_m"] for r in rows])
    ex = np.array([r["excess_at_final_m"] for r in rows])
    f = np.array([r["authority_at_final"] for r in rows])
    ok = np.isfinite(v)
    summary = {
        "n": len(rows), "turbulence": a.turbulence, "controller": a.controller,
        "replan": not a.no_replan, "planner": fields,
        "median_abs_vertical_m": float(np.median(np.abs(v[ok]))),
        "median_abs_lateral_m": float(np.nanmedian(np.abs([r["lateral_m"] for r in rows]))),
        "corr_vertical_gust_final": float(np.corrcoef(v[ok], g[ok])[0, 1]),
        "corr_vertical_excess_at_final": float(np.corrcoef(v[ok], ex[ok])[0, 1]),
        "corr_vertical_gust_flight": float(np.corrcoef(v[ok], gf[ok])[0, 1]),
        "median_abs_gust_flight_m": float(np.median(np.abs(gf))),
        "median_band_release_m": float(np.median([r["band_release_m"] for r in rows])),
        "share_final_entered_outside_band": float(np.mean((f < 0.0) | (f > 1.0))),
        "median_band_final_m": float(np.median([r["band_final_m"] for r in rows])),
        "median_abs_gust_final_m": float(np.median(np.abs(g))),
        "median_saturated_final": float(np.median([r["saturated_final"] for r in rows])),
    }
    print(json.dumps({"rows": rows, "summary": summary}, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
