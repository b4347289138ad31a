"""Print the reduced-model tables of docs/linearization.md (run: python docs/reduced_table.py).

For each brake setting of warg-2006 (rigid6), a 0.05 asymmetric-brake step from the straight
glide: the heading response of the full nonlinear model against the full linear model and the two
4-state lateral models (truncation and residualization of the other states).
"""

from __future__ import annotations

import numpy as np

from mpc_parafoil import build_model, load_vehicle, simulate, trim
from mpc_parafoil.analysis.linearize import lateral_model, linearize, longitudinal_model

STEP = 0.05
T_END = 10.0


def fmt(ev: np.ndarray) -> str:
    parts = []
    for e in ev:
        if abs(e.imag) < 1e-9:
            parts.append(f"{e.real:.3g}")
        elif e.imag > 0:
            parts.append(f"{e.real:.3g}±{e.imag:.3g}j")
    return ", ".join(parts)


def main() -> None:
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    t = np.arange(0.0, T_END + 1e-9, 0.01)
    print("| delta_s | full linear lateral eigenvalues | truncated | residualized | "
          "heading error, full linear | truncated | residualized |")
    print("|---|---|---|---|---|---|---|")
    for ds in (0.0, 0.5, 1.0):
        tp = trim(model, ds)
        lin = linearize(model, tp, "body")
        x0 = tp.x.copy()
        x0[2] = 1000.0
        nl = simulate(model, x0, (ds, STEP), t_final=T_END, stop_altitude=None)
        psi = nl.state("psi")
        peak = np.max(np.abs(psi))
        full = lin.response(np.zeros(9), [0.0, STEP], t)[:, lin.index("psi")]
        lat_idx = [lin.index(s) for s in ("v", "phi", "psi", "p", "r")]
        lat_full = np.linalg.eigvals(lin.A[np.ix_(lat_idx, lat_idx)])
        row = [f"{ds:.1f}", fmt(np.sort_complex(lat_full))]
        errs = [np.max(np.abs(full - psi)) / peak]
        for method in ("truncate", "residualize"):
            red = lateral_model(lin, method)
            row.append(fmt(np.sort_complex(red.eigenvalues())))
            y = red.response(np.zeros(4), [STEP], t)[:, 1]
            errs.append(np.max(np.abs(y - psi)) / peak)
        row += [f"{100 * e:.2f} %" for e in errs]
        print("| " + " | ".join(row) + " |")
    print()
    print("| delta_s | longitudinal eigenvalues (truncated) | max coupling to lateral states |")
    print("|---|---|---|")
    for ds in (0.0, 0.5, 1.0):
        lin = linearize(model, trim(model, ds), "body")
        lon = longitudinal_model(lin)
        lon_idx = [lin.index(s) for s in ("u", "w", "theta", "q")]
        lat_idx = [i for i in range(lin.nx) if i not in lon_idx]
        coupling = max(np.abs(lin.A[np.ix_(lon_idx, lat_idx)]).max(),
                       np.abs(lin.A[np.ix_(lat_idx, lon_idx)]).max())
        print(f"| {ds:.1f} | {fmt(np.sort_complex(lon.eigenvalues()))} | {coupling:.1e} |")


if __name__ == "__main__":
    main()
