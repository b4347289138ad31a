"""Print the trim comparison tables of docs/model.md (run: python docs/trim_table.py)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from mpc_parafoil import TrimError, build_model, load_vehicle, trim

ROWS = [
    ("seed-2006-verbatim", "seed6"),
    ("warg-2006", "seed6"),
    ("warg-2006", "rigid6"),
    ("warg-2006-seed-inertia", "rigid6"),
    ("snowflake", "rigid6"),
]


def fastest_pole(model, tp) -> float:
    x = ca.SX.sym("x", 12)
    xdot = model.dynamics(x, tp.u, [0, 0, 0])
    jac = ca.Function("fastest_pole_jac", [x], [ca.jacobian(xdot, x)])
    return float(np.min(np.real(np.linalg.eigvals(np.asarray(jac(tp.x))))))


def main() -> None:
    print("| vehicle | formulation | delta_s | airspeed m/s | alpha deg | theta deg | u m/s | "
          "w m/s | sink m/s | glide | fastest pole 1/s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for vehicle, formulation in ROWS:
        model = build_model(load_vehicle(vehicle), formulation)
        for ds in (0.0, 1.0):
            tp = trim(model, ds)
            d = tp.to_dict()
            print(f"| {vehicle} | {formulation} | {ds:.0f} | {d['airspeed']:.2f} | "
                  f"{d['alpha_deg']:.2f} | {d['theta_deg']:.2f} | {d['u']:.2f} | {d['w']:.2f} | "
                  f"{d['sink_rate']:.2f} | {d['glide_ratio']:.2f} | "
                  f"{fastest_pole(model, tp):.0f} |")
    print()
    print("| vehicle | formulation | delta_s | delta_a | turn rate deg/s | bank deg | "
          "sideslip deg | radius m | sink m/s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for vehicle, formulation in ROWS:
        model = build_model(load_vehicle(vehicle), formulation)
        for ds, da in ((0.0, 0.5), (0.0, 1.0), (1.0, 1.0)):
            try:
                tp = trim(model, ds, da)
            except TrimError:
                print(f"| {vehicle} | {formulation} | {ds:.0f} | {da:.1f} | no steady turn "
                      "| | | | |")
                continue
            d = tp.to_dict()
            print(f"| {vehicle} | {formulation} | {ds:.0f} | {da:.1f} | "
                  f"{d['turn_rate_deg_s']:.2f} | {d['phi_deg']:.2f} | {d['beta_deg']:.2f} | "
                  f"{tp.turn_radius:.1f} | {d['sink_rate']:.2f} |")


if __name__ == "__main__":
    main()
