"""Print the tables of the pole-placement section of docs/controllers.md.

Run: python docs/pole_placement_table.py   (rigid6 on warg-2006, about 10 s)

Closed loops on the nonlinear model: RK4 at 0.01 s, the law at its dt = 0.05 s with the input
held, still air, from the straight glide at the design brake 0.5.
"""

from __future__ import annotations

import numpy as np

from mpc_parafoil import build_model, glide_polar, load_vehicle, trim
from mpc_parafoil.analysis.linearize import wind_axes_state
from mpc_parafoil.control.pole_placement import (
    PolePlacement,
    PolePlacementSettings,
    alpha_for_glide_ratio,
)
from mpc_parafoil.simulation.simulate import Simulator

T_END = 40.0


def fmt(p: complex) -> str:
    return f"{p.real:.4g}" if abs(p.imag) < 1e-12 else f"{p.real:.4g} {p.imag:+.4g}j"


def run(ctrl: PolePlacement, sim: Simulator, x0: np.ndarray, alpha_ref: float, psi_ref: float,
        t_end: float = T_END) -> dict[str, np.ndarray]:
    ctrl.reset()
    hold = round(ctrl.settings.dt / sim.dt)
    x = x0.copy()
    t, a, p, u, raw, xi = [0.0], [], [], [], [], []
    z = wind_axes_state(x)
    a.append(z[2])
    p.append(z[5])
    for k in range(round(t_end / ctrl.settings.dt)):
        res = ctrl.solve(x, alpha_ref, psi_ref)
        for _ in range(hold):
            x = sim.step(x, res.u, np.zeros(3))
        z = wind_axes_state(x)
        t.append((k + 1) * ctrl.settings.dt)
        a.append(z[2])
        p.append(z[5])
        u.append(res.u)
        raw.append(res.info["u_unsaturated"])
        xi.append(res.info["xi"])
    return {"t": np.array(t), "alpha": np.array(a), "psi": np.array(p), "u": np.array(u),
            "u_raw": np.array(raw), "xi": np.array(xi)}


def metrics(t: np.ndarray, y: np.ndarray, y0: float, r: float) -> dict[str, float]:
    """Rise time 10-90 %, settling times (2 % band, 1e-3 rad band), overshoot %, final error."""
    step = r - y0
    frac = (y - y0) / step
    rise = t[np.argmax(frac >= 0.9)] - t[np.argmax(frac >= 0.1)]
    out2 = np.nonzero(np.abs(y - r) > 0.02 * abs(step))[0]
    out3 = np.nonzero(np.abs(y - r) > 1e-3)[0]
    return {
        "rise": float(rise),
        "settle2": float(t[out2[-1] + 1]) if out2.size else 0.0,
        "settle_mrad": float(t[out3[-1] + 1]) if out3.size else 0.0,
        "overshoot": float(max(0.0, np.max(frac) - 1.0) * 100.0),
        "final": float(abs(y[-1] - r)),
    }


def main() -> None:
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    sim = Simulator(model, dt=0.01)
    ctrl = PolePlacement(model)
    lin = ctrl.linear
    glide = trim(model, ctrl.settings.design_brake)
    a0 = float(lin.x0[2])

    print("<!-- table: poles -->")
    print("| block | open loop 1/s | closed loop 1/s | damping | natural frequency rad/s | rule |")
    print("|---|---|---|---|---|---|")
    ol = np.linalg.eigvals(lin.A)
    blocks = ["longitudinal"] * 5 + ["lateral"] * 6
    for blk, p in zip(blocks, ctrl.poles, strict=True):
        if p.imag < 0:
            continue
        d = np.abs(ol - p)
        if np.min(d) < 1e-9:
            rule, src = "kept", p
        else:
            cand = [q for q in ol if abs(abs(q) - abs(p)) < 1e-9 * abs(p) and q.imag >= 0]
            rule, src = ("damping raised", cand[0]) if cand else ("placed", None)
        w = abs(p)
        zeta = -p.real / w
        pm = "" if p.imag == 0 else " (pair)"
        print(f"| {blk} | {fmt(src) if src is not None else '0 or integrator'} | "
              f"{fmt(p)}{pm} | {zeta:.3g} | {w:.4g} | {rule} |")
    print()
    print("Gains (rows delta_s, delta_a):")
    print("K  =", np.array2string(ctrl.K, precision=4, suppress_small=True, max_line_width=120))
    print("Ki =", np.array2string(ctrl.Ki, precision=4, suppress_small=True))
    print()

    print("<!-- table: sampled -->")
    print("| dt s | sampled spectral radius | exp(-min|Re p| dt) |")
    print("|---|---|---|")
    slow = float(np.min(np.abs(ctrl.poles.real)))
    for dt in (0.05, 0.1, 0.5, 1.0):
        c = PolePlacement(model, PolePlacementSettings(dt=dt, back_calculation_gain=1.0 / dt))
        rho = float(np.max(np.abs(c.discrete_closed_loop_poles())))
        print(f"| {dt:g} | {rho:.6f} | {np.exp(-slow * dt):.6f} |")
    print()

    print("<!-- table: steps -->")
    print("| command | structure | rise s | settling 2 % s | settling 1e-3 rad s | overshoot % | "
          "peak abs(delta_s - 0.5) | peak abs(delta_a) | other output, peak abs dev. rad | "
          "error at 40 s rad |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    polar = glide_polar(model)
    a_g = alpha_for_glide_ratio(model, 2.4, polar)
    cases = [("heading +0.3 rad", a0, 0.3, "psi"), ("alpha +0.03 rad", a0 + 0.03, 0.0, "alpha"),
             ("alpha -0.03 rad", a0 - 0.03, 0.0, "alpha"),
             (f"glide ratio 2.4 (alpha {a_g:.4f} rad)", a_g, 0.0, "alpha")]
    for structure in ("decoupled", "coupled"):
        c = PolePlacement(model, PolePlacementSettings(structure=structure))
        for name, ar, pr, out in cases:
            res = run(c, sim, glide.x, ar, pr)
            y, r, y0 = (res["psi"], pr, 0.0) if out == "psi" else (res["alpha"], ar, a0)
            other = res["alpha"] - ar if out == "psi" else res["psi"] - pr
            m = metrics(res["t"], y, y0, r)
            print(f"| {name} | {structure} | {m['rise']:.2f} | {m['settle2']:.2f} | "
                  f"{m['settle_mrad']:.2f} | {m['overshoot']:.2f} | "
                  f"{np.max(np.abs(res['u'][:, 0] - 0.5)):.3f} | "
                  f"{np.max(np.abs(res['u'][:, 1])):.3f} | {np.max(np.abs(other)):.2g} | "
                  f"{m['final']:.1e} |")
    print(f"\nglide ratio command 2.4: polar brake {polar.brake_for_glide_ratio(2.4):.4f}")
    print()

    print("<!-- table: windup -->")
    print("| heading step 2 rad, anti_windup | samples saturated | overshoot % | settling 2 % s | "
          "settling 1e-3 rad s | peak abs(unsaturated delta_a) | peak abs(xi_psi) rad s |")
    print("|---|---|---|---|---|---|---|")
    for aw in ("none", "conditional", "back_calculation"):
        c = PolePlacement(model, PolePlacementSettings(anti_windup=aw))
        res = run(c, sim, glide.x, a0, 2.0)
        m = metrics(res["t"], res["psi"], 0.0, 2.0)
        nsat = int(np.sum(np.abs(res["u_raw"][:, 1]) > 1.0))
        print(f"| {aw} | {nsat} | {m['overshoot']:.2f} | {m['settle2']:.2f} | "
              f"{m['settle_mrad']:.2f} | {np.max(np.abs(res['u_raw'][:, 1])):.3f} | "
              f"{np.max(np.abs(res['xi'][:, 1])):.3f} |")


if __name__ == "__main__":
    main()
