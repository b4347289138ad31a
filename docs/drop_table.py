"""Monte Carlo of the default window drop (python docs/drop_table.py [N] [CONTROLLER ...]): the
numbers of the "Guided drop" section of docs/controllers.md.

Default scenario (warg-2006 rigid6, released 60 m above and 120 m before a 1 m x 1 m window,
3.66 m/s crosswind, perfect navigation, no turbulence) with a 5 m (1-sigma) release dispersion,
seeds 0..N-1, the named controllers (default: lmpc, pp and nmpc; the same seeded drops for
each).
"""

from __future__ import annotations

import sys

import numpy as np

from mpc_parafoil import build_model, glide_polar, load_vehicle, turn_performance
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.flight.drop import DropScenario, run_drop
from mpc_parafoil.guidance.envelope import GlideEnvelope


def main(n: int = 40, controllers: tuple[str, ...] = ("lmpc", "pp", "nmpc")) -> None:
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    envelope = GlideEnvelope.from_polar(glide_polar(model), turn_performance(model))
    print("| controller | drops | through the window | planner refused | lateral RMS / max (m) "
          "| vertical RMS / max (m) | mean / max solve (ms) |")
    print("|---|---|---|---|---|---|---|")
    for controller in controllers:
        hits, refused, lat, ver, mean_t, max_t = 0, 0, [], [], [], []
        for seed in range(n):
            scenario = DropScenario(dispersion=5.0, seed=seed)
            try:
                r = run_drop(scenario, controller, model=model, envelope=envelope)  # type: ignore[arg-type]
            except GuidanceError:
                refused += 1
                continue
            m = r.metrics
            hits += bool(m["through_window"])
            lat.append(m["window_lateral_error_m"])
            ver.append(m["window_vertical_error_m"])
            mean_t.append(m["mean_solve_time_ms"])
            max_t.append(m["max_solve_time_ms"])
        la, ve = np.array(lat), np.array(ver)
        print(f"| {controller} | {n} | {hits} ({100 * hits / n:.0f} %) | {refused} | "
              f"{np.sqrt(np.mean(la**2)):.3f} / {np.max(np.abs(la)):.3f} | "
              f"{np.sqrt(np.mean(ve**2)):.3f} / {np.max(np.abs(ve)):.3f} | "
              f"{np.mean(mean_t):.3f} / {np.max(max_t):.3f} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 40, tuple(sys.argv[2:]) or
         ("lmpc", "pp", "nmpc"))
