"""The time histories of a guided drop: heading and path errors (``drop_heading``), brake
deflections (``drop_controls``), wind (``drop_wind``) and the solver's effort (``drop_solver``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from mpc_parafoil.plots.common import log_scale, new_figure, style
from mpc_parafoil.plots.drop_scene import DEG, YAW, Scene, finish, legend_handles, thin

__all__ = ["drop_controls", "drop_heading", "drop_solver", "drop_wind"]

_GOOD_STATUS = ("solved", "not_an_optimizer")
_INEXACT_STATUS = ("solved_inaccurate",)
"""Usable but not converged: the rule for a real-time iteration (one QP per step), not a
failure. Every other status (``max_iter``, ``time_limit``, ``infeasible``, ``failed``) is one."""


def _time_axes(fig: Figure, labels: Sequence[str]) -> list[Axes]:
    axes = list(fig.subplots(len(labels), 1, sharex=True, squeeze=False)[:, 0])
    for ax, label in zip(axes, labels, strict=True):
        style(ax)
        ax.set_ylabel(label)
    axes[-1].set_xlabel("time since release (s)")
    return axes


def _style_proxies(*styles: tuple[str, str]) -> list[Any]:
    """Grey legend entries ``(linestyle, label)`` for what the line styles mean."""
    return [Line2D([], [], color="0.3", ls=ls, lw=1.3, label=label) for ls, label in styles]


def drop_heading(scene: Scene) -> Figure:
    fig = new_figure((9.0, 7.6))
    hd, ct, alt = _time_axes(fig, (r"heading $\psi$ (deg)",
                                   "cross-track error (m)\n+ right of the path",
                                   "altitude error (m)\n+ above the path"))
    seen = {"heading_ref": False, "cross_track": False, "altitude_error": False}
    for _, c, log in scene.items():
        psi = np.unwrap(log.x[:, YAW])
        psi -= 2.0 * np.pi * np.round(psi[0] / (2.0 * np.pi))  # start within +-180 deg
        sl, n, refs = thin(len(log.t)), len(log.ctrl_t), log.references
        hd.plot(log.t[sl], DEG * psi[sl], color=c, lw=1.4)
        for key, ax in (("heading_ref", hd), ("cross_track", ct), ("altitude_error", alt)):
            if n == 0 or key not in refs or refs[key].size != n:
                continue
            seen[key] = True
            if key == "heading_ref":  # on the branch of the unwrapped heading
                psi_c = np.interp(log.ctrl_t, log.t, psi)
                err = (refs[key] - psi_c + np.pi) % (2.0 * np.pi) - np.pi
                ax.plot(log.ctrl_t, DEG * (psi_c + err), "--", color=c, lw=1.2,
                        drawstyle="steps-post")
            else:
                ax.plot(log.ctrl_t, refs[key], color=c, lw=1.4)
    for ax, key in ((ct, "cross_track"), (alt, "altitude_error")):
        if seen[key]:
            ax.axhline(0.0, color="0.3", lw=0.8)
        else:
            ax.text(0.5, 0.5, f"{key.replace('_', '-')} not logged", transform=ax.transAxes,
                    ha="center", va="center", color="0.4")
    styles = [("-", "heading (truth)")] + ([("--", "heading reference")]
                                           if seen["heading_ref"] else [])
    return finish(fig, legend_handles(scene) + _style_proxies(*styles),
                   "Heading (unwrapped) and path errors", scene)


def drop_controls(scene: Scene) -> Figure:
    fig = new_figure((9.0, 6.4))
    axes = _time_axes(fig, (r"symmetric brake $\delta_s$",
                            r"asymmetric brake $\delta_a$ (+ turns right)"))
    any_sat = False
    for _, c, log in scene.items():
        sl = thin(len(log.t))
        for i, ax in enumerate(axes):
            sat = log.saturated[:, i]
            if np.any(sat):  # held to the next sample
                ax.fill_between(log.t, 0.0, 1.0, where=sat, step="post", color=c, alpha=0.16,
                                lw=0, transform=ax.get_xaxis_transform())
                any_sat = True
            ax.plot(log.t[sl], log.u_cmd[sl, i], "--", color=c, lw=1.0, alpha=0.8)
            ax.plot(log.t[sl], log.u[sl, i], "-", color=c, lw=1.5)
    axes[1].axhline(0.0, color="0.3", lw=0.8)
    handles = legend_handles(scene) + _style_proxies(("-", "applied (actuator)"),
                                                     ("--", "commanded"))
    if any_sat:
        handles.append(Patch(fc="0.3", alpha=0.25, label="actuator saturated (shaded)"))
    return finish(fig, handles, "Brake deflections (fraction of full travel)", scene)


def drop_wind(scene: Scene) -> Figure:
    fig = new_figure((9.0, 7.6))
    axes = _time_axes(fig, [f"{name} (m/s)" for name in ("north", "east", "up",
                                                         "horizontal\nspeed")])
    estimated = False
    for _, c, log in scene.items():
        sl = thin(len(log.t))
        est = log.meta.get("navigation", "") != "perfect" and len(log.est_t) > 1
        estimated = estimated or est
        for i, ax in enumerate(axes):
            truth = log.wind[sl, i] if i < 3 else np.hypot(log.wind[sl, 0], log.wind[sl, 1])
            ax.plot(log.t[sl], truth, color=c, lw=1.4)
            if est:
                ew = log.est_wind
                ax.plot(log.est_t, ew[:, i] if i < 3 else np.hypot(ew[:, 0], ew[:, 1]), "--",
                        color=c, lw=1.1)
    for ax in axes:  # at least 1 m/s tall: a steady wind is not magnified
        lo, hi = ax.get_ylim()
        if hi - lo < 1.0:
            ax.set_ylim(0.5 * (lo + hi) - 0.5, 0.5 * (lo + hi) + 0.5)
    styles = [("-", "at the vehicle (truth)")] + ([("--", "estimated")] if estimated else [])
    note = "" if estimated else " (no estimate drawn: perfect navigation)"
    return finish(fig, legend_handles(scene) + _style_proxies(*styles),
                   f"Wind, velocity of the air (north-east-up){note}", scene)


def _status_note(statuses: Sequence[str]) -> str:
    """``"91 solved_inaccurate (one real-time iteration), 1 solved"``: the steps per status."""
    counts: dict[str, int] = {}
    for st in statuses:
        counts[st] = counts.get(st, 0) + 1
    parts = []
    for st, n in sorted(counts.items(), key=lambda kv: -kv[1]):
        note = " (real-time iteration)" if st in _INEXACT_STATUS else ""
        parts.append(f"{n} {st}{note}")
    return ", ".join(parts)


def drop_solver(scene: Scene) -> Figure:
    fig = new_figure((9.0, 6.8))
    tax, iax = _time_axes(fig, ("wall time per\nautopilot step (ms)",
                                "iterations\n(lateral controller)"))
    marks = {"fallback": False, "failure": False}
    handles: list[Any] = []
    for label, c, log in scene.items():
        ms = np.asarray(log.solve_time, dtype=float) * 1e3
        t = log.ctrl_t[:len(ms)]
        pos = np.where(ms > 0.0, ms, np.nan)
        tax.plot(t, pos, ".-", color=c, lw=0.8, ms=3)
        iax.plot(t, log.iterations[:len(t)], color=c, lw=1.2, drawstyle="steps-post")
        statuses = [str(st) for st in log.status[:len(t)]]
        fb = np.array([f != "none" for f in log.fallback[:len(t)]], dtype=bool)
        failed = np.array([st not in _GOOD_STATUS + _INEXACT_STATUS for st in statuses],
                          dtype=bool)
        if np.any(fb):
            tax.plot(t[fb], pos[fb], "X", color=c, mec="k", ms=9, zorder=5)
            for ti in t[fb]:
                iax.axvline(ti, color=c, lw=0.8, alpha=0.5)
            marks["fallback"] = True
        if np.any(failed):
            tax.plot(t[failed], pos[failed], "D", color=c, mfc="none", mec="k", ms=7, mew=1.3,
                     zorder=4)
            marks["failure"] = True
        stats = (f"mean {np.nanmean(pos):.3g} ms, max {np.nanmax(pos):.3g} ms"
                 if np.any(np.isfinite(pos)) else "no timing")
        n_fb = int(fb.sum())
        text = f"{label}: {stats}, {n_fb} fallback{'s' * (n_fb != 1)}"
        if statuses and all(st == "not_an_optimizer" for st in statuses):
            text += "\n    state feedback (no iterations)"
        elif statuses:
            text += f"\n    {_status_note(statuses)}"
        handles.append(Line2D([], [], color=c, lw=2.0, label=text))
    log_scale(tax)
    if marks["fallback"]:
        handles.append(Line2D([], [], ls="", marker="X", color="0.5", mec="k", ms=9,
                              label="fallback applied"))
    if marks["failure"]:
        handles.append(Line2D([], [], ls="", marker="D", color="0.3", mfc="none", mec="k",
                              ms=7, label="solver failure (max_iter, time_limit, infeasible "
                                          "or failed)"))
    return finish(fig, handles, "Solver effort per autopilot step (solved_inaccurate: usable, "
                                 "not marked)", scene, ncol=2)
