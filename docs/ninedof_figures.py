"""Figures and tables of docs/ninedof.md: ninedof against rigid6.

Run from the repository root: ``python docs/ninedof_figures.py [--out docs/figures]``. Writes
``ninedof_brake.png``, ``ninedof_turn.png``, ``ninedof_gust.png`` and ``ninedof_modes.png`` to the
output folder (headless, Agg) and prints the trim and mode tables as Markdown.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from mpc_parafoil import build_model, linearize, load_vehicle, modal_analysis, trim
from mpc_parafoil.analysis.linearize import linearize_ninedof
from mpc_parafoil.analysis.trim import trim_ninedof
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.dynamics.ninedof import auxiliary_function
from mpc_parafoil.simulation.simulate import ControlSchedule, Simulator
from mpc_parafoil.simulation.trajectory import Trajectory

VEHICLE = "warg-2006"
DT = 0.01
DPI = 80


def simulate_ninedof(model: ParafoilModel, x0: np.ndarray,
                     segments: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0),),
                     wind: np.ndarray | None = None, t_final: float = 60.0,
                     dt: float = DT) -> Trajectory:
    """An open-loop run on the one Simulator: piecewise-constant inputs, a constant wind, no
    stall or ground stop."""
    return Simulator(model, dt=dt, stall_airspeed=0.0).run(
        x0, ControlSchedule.steps(*segments), wind, t_final=t_final, stop_altitude=None)


def _relative(model: ParafoilModel, run: Trajectory) -> np.ndarray:
    f = auxiliary_function(model)
    n = len(run.t)
    out = f.map(n)(run.x.T, run.u.T, run.wind.T)
    return np.asarray(out[f.name_out().index("relative_angles")]).T


def _air(model: ParafoilModel, run: Trajectory) -> np.ndarray:
    n = len(run.t)
    out = model.air_data.map(n)(run.x.T, run.wind.T)
    return np.column_stack([np.asarray(v).ravel() for v in out])


def _pair(segments: tuple[tuple[float, float, float], ...], t_final: float):
    veh = load_vehicle(VEHICLE)
    m6, m9 = build_model(veh, "rigid6"), build_model(veh, "ninedof")
    x6 = trim(m6, segments[0][1], segments[0][2]).x
    x9 = trim_ninedof(m9, segments[0][1], segments[0][2]).x
    r6 = simulate_ninedof(m6, x6, segments, t_final=t_final, dt=DT)
    r9 = simulate_ninedof(m9, x9, segments, t_final=t_final, dt=DT)
    return veh, m6, m9, r6, r9


Line = tuple[np.ndarray, np.ndarray, str, str]


def _panels(path: Path, title: str, xlabel: str, panels: list[tuple[str, list[Line]]]) -> None:
    """One figure of stacked panels; each panel is (y label, [(t, y, style, label), ...])."""
    fig, axes = plt.subplots(len(panels), 1, figsize=(6.5, 6.0), sharex=True)
    for ax, (ylabel, lines) in zip(axes, panels, strict=True):
        for t, y, style, label in lines:
            ax.plot(t, y, style, label=label or None)
        ax.set_ylabel(ylabel)
        if any(label for *_, label in lines):
            ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel(xlabel)
    fig.suptitle(f"{VEHICLE}: {title}")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def brake_figure(out: Path) -> None:
    _, m6, m9, r6, r9 = _pair(((0.0, 0.0, 0.0), (2.0, 0.6, 0.0)), 20.0)
    a6, a9 = _air(m6, r6), _air(m9, r9)
    rel = _relative(m9, r9)
    deg = np.rad2deg
    _panels(out / "ninedof_brake.png", "symmetric brake step", "t s (delta_s 0 -> 0.6 at 2 s)", [
        ("airspeed m/s", [(r6.t, a6[:, 0], "k-", "rigid6"), (r9.t, a9[:, 0], "C1--", "ninedof")]),
        ("pitch deg", [(r6.t, deg(r6.x[:, 4]), "k-", "rigid6"),
                       (r9.t, deg(r9.x[:, 4]), "C1--", "ninedof canopy"),
                       (r9.t, deg(r9.x[:, 13]), "C2:", "ninedof payload")]),
        ("relative pitch deg", [(r9.t, deg(rel[:, 1]), "C2-", "")]),
    ])


def turn_figure(out: Path) -> None:
    _, _, m9, r6, r9 = _pair(((0.0, 0.0, 0.0), (2.0, 0.0, 0.5)), 20.0)
    rel = _relative(m9, r9)
    deg = np.rad2deg
    _panels(out / "ninedof_turn.png", "asymmetric brake step", "t s (delta_a 0 -> 0.5 at 2 s)", [
        ("yaw rate deg/s", [(r6.t, deg(r6.x[:, 11]), "k-", "rigid6"),
                            (r9.t, deg(r9.x[:, 11]), "C1--", "ninedof canopy"),
                            (r9.t, deg(r9.x[:, 17]), "C2:", "ninedof payload")]),
        ("roll deg", [(r6.t, deg(r6.x[:, 3]), "k-", ""), (r9.t, deg(r9.x[:, 3]), "C1--", ""),
                      (r9.t, deg(r9.x[:, 12]), "C2:", "")]),
        ("relative deg", [(r9.t, deg(rel[:, 2]), "C2-", "yaw"),
                          (r9.t, deg(rel[:, 0]), "C3-.", "roll")]),
    ])


def gust_figure(out: Path) -> None:
    """A sharp-edged crosswind gust of 2 m/s towards east at 2 s, from a straight glide."""
    veh = load_vehicle(VEHICLE)
    m6, m9 = build_model(veh, "rigid6"), build_model(veh, "ninedof")
    gust = np.array([0.0, 2.0, 0.0])  # NEU m/s
    runs = {}
    for name, model, x0 in (("rigid6", m6, trim(m6, 0.0).x),
                            ("ninedof", m9, trim_ninedof(m9, 0.0).x)):
        calm = simulate_ninedof(model, x0, t_final=2.0, dt=DT)
        windy = simulate_ninedof(model, calm.x[-1], wind=gust, t_final=18.0, dt=DT)
        runs[name] = (np.concatenate([calm.t, 2.0 + windy.t[1:]]),
                      np.vstack([calm.x, windy.x[1:]]),
                      np.vstack([_air(model, calm), _air(model, windy)[1:]]))
    t9, x9, a9 = runs["ninedof"]
    t6, x6, a6 = runs["rigid6"]
    n = len(t9)
    rel = np.asarray(auxiliary_function(m9).map(n)(x9.T, np.zeros((2, n)), np.zeros((3, n)))[2]).T
    deg = np.rad2deg
    _panels(out / "ninedof_gust.png", "sharp-edged crosswind gust",
            "t s (2 m/s crosswind step at 2 s)", [
        ("sideslip deg", [(t6, deg(a6[:, 2]), "k-", "rigid6"), (t9, deg(a9[:, 2]), "C1--",
                                                                 "ninedof")]),
        ("roll deg", [(t6, deg(x6[:, 3]), "k-", "rigid6"), (t9, deg(x9[:, 3]), "C1--", "canopy"),
                      (t9, deg(x9[:, 12]), "C2:", "payload")]),
        ("relative deg", [(t9, deg(rel[:, 0]), "C3-.", "roll"), (t9, deg(rel[:, 2]), "C2-",
                                                                 "yaw")]),
    ])


def modes(out: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.6))
    for ax, name in zip(axes, ("warg-2006", "snowflake"), strict=True):
        veh = load_vehicle(name)
        m6, m9 = build_model(veh, "rigid6"), build_model(veh, "ninedof")
        lin6 = linearize(m6, trim(m6, 0.0))
        lin9 = linearize_ninedof(m9, trim_ninedof(m9, 0.0))
        for lin, style, label in ((lin6, "ks", "rigid6"), (lin9, "C1x", "ninedof")):
            lam = np.linalg.eigvals(lin.A)
            lam = lam[np.abs(lam) > 1e-8]
            ax.plot(lam.real, lam.imag, style, label=label, mfc="none")
        ax.set_xscale("symlog", linthresh=1.0)
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("Re 1/s")
        ax.grid(True, alpha=0.3)
        print(f"\n{name} modes (ninedof, straight glide, delta_s = 0):\n")
        print("| eigenvalue 1/s | frequency rad/s | damping | dominant states |")
        print("|---|---|---|---|")
        for mode in modal_analysis(lin9):
            if abs(mode.eigenvalue) < 1e-8:
                continue
            states = ", ".join(list(mode.participation)[:4])
            print(f"| {mode.eigenvalue.real:.3f} {mode.eigenvalue.imag:+.3f}j | "
                  f"{mode.natural_frequency:.2f} | {mode.damping:.3f} | {states} |")
    axes[0].set_ylabel("Im rad/s")
    axes[0].legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "ninedof_modes.png", dpi=DPI)
    plt.close(fig)


def trim_table() -> None:
    print("| vehicle | delta_s | delta_a | model | airspeed m/s | alpha deg | canopy theta deg | "
          "payload theta deg | sink m/s | glide | turn deg/s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name in ("warg-2006", "snowflake"):
        veh = load_vehicle(name)
        m6, m9 = build_model(veh, "rigid6"), build_model(veh, "ninedof")
        for ds, da in ((0.0, 0.0), (0.5, 0.0), (0.0, 0.3)):
            t6, t9 = trim(m6, ds, da), trim_ninedof(m9, ds, da)
            for label, tp, th_p in (("rigid6", t6, t6.x[4]), ("ninedof", t9, t9.x[13])):
                print(f"| {name} | {ds} | {da} | {label} | {tp.airspeed:.3f} | "
                      f"{np.rad2deg(tp.alpha):.2f} | {np.rad2deg(tp.x[4]):.2f} | "
                      f"{np.rad2deg(th_p):.2f} | {tp.sink_rate:.3f} | {tp.glide_ratio:.3f} | "
                      f"{np.rad2deg(tp.turn_rate):.2f} |")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/figures"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"command: python docs/ninedof_figures.py --out {args.out}\n")
    trim_table()
    brake_figure(args.out)
    turn_figure(args.out)
    gust_figure(args.out)
    modes(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
