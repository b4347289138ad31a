"""Headless figures of a planned path of :mod:`mpc_parafoil.guidance.planner`: from above and
as an altitude profile.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure

from mpc_parafoil.guidance.planner import Plan, WindowTarget
from mpc_parafoil.plots.common import PlotError, check_folder, new_figure, save_png, style

__all__ = ["PLAN_FIGURE_NAMES", "plot_plan"]

Array = npt.NDArray[np.float64]

PLAN_FIGURE_NAMES: tuple[str, ...] = ("plan_top", "plan_side")
"""File stems written by :func:`plot_plan`, in order."""

_LEG_COLOURS = {"approach": "C0", "energy": "C1", "final": "C2"}


def _plan_top(plan: Plan, caption: str) -> Figure:
    fig = new_figure((8.0, 7.6))
    ax = fig.subplots()
    wp, target = plan.path.waypoints, plan.target
    for leg in plan.legs:  # east horizontal, north up: a map
        seg = wp[leg.first_segment:leg.first_segment + leg.n_segments + 1]
        ax.plot(seg[:, 1], seg[:, 0], "-", color=_LEG_COLOURS[leg.kind], lw=1.6)
    for kind, colour in _LEG_COLOURS.items():
        ax.plot([], [], "-", color=colour, lw=1.6, label=kind)
    ax.plot(wp[:, 1], wp[:, 0], ".", color="0.3", ms=2.5, zorder=3)
    start = wp[0]
    ax.plot(start[1], start[0], "o", color="k", mfc="white", ms=8, zorder=4, label="release")
    arrow = 0.8 * plan.turn_radius
    ax.annotate("", (start[1] + arrow * np.sin(plan.release_heading),
                     start[0] + arrow * np.cos(plan.release_heading)), (start[1], start[0]),
                arrowprops={"arrowstyle": "->", "color": "k", "lw": 1.2})
    fe = plan.final_entry
    ax.plot(fe[1], fe[0], "D", color="C2", ms=6, zorder=4, label="final entry")
    points = [wp[:, :2]]
    if isinstance(target, WindowTarget):
        c, normal = target.centre, target.normal
        along = np.array([-normal[1], normal[0]])
        span = 2.0 * float(np.max(np.hypot(*(wp[:, :2] - c[:2]).T))) + 100.0
        depth = 0.25 * span
        corners = np.array([c[:2] + a * span * along - b * depth * normal
                            for a, b in ((-1, 0), (1, 0), (1, 1), (-1, 1))])
        ax.fill(corners[:, 1], corners[:, 0], fc="0.85", ec="none", hatch="//", zorder=0,
                label="building")
        ends = np.array([c[:2] - span * along, c[:2] + span * along])
        ax.plot(ends[:, 1], ends[:, 0], "-", color="0.2", lw=1.4, label="facade")
        half = 0.5 * target.width * along
        ax.plot([c[1] - half[1], c[1] + half[1]], [c[0] - half[0], c[0] + half[0]], "-",
                color="C3", lw=5, solid_capstyle="butt", zorder=5)
        ax.plot(c[1], c[0], "s", color="C3", mfc="none", ms=10, mew=1.6, zorder=5,
                label=f"window {target.width:g} m x {target.height:g} m at "
                      f"{c[2]:g} m, normal {target.normal_deg % 360:g} deg")
        points.append(c[None, :2])
    else:
        p = target.position
        ax.plot(p[1], p[0], "X", color="C3", ms=11, zorder=5, label="target")
        points.append(p[None, :2])
    pts = np.vstack(points)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.08 * float(max(hi - lo)) + 10.0
    mid, half_span = 0.5 * (lo + hi), 0.5 * float(max(hi - lo)) + pad
    ax.set_xlim(mid[1] - half_span, mid[1] + half_span)
    ax.set_ylim(mid[0] - half_span, mid[0] + half_span)
    ax.set_aspect("equal", adjustable="box")
    speed = float(np.hypot(plan.wind[0], plan.wind[1]))
    if speed > 0.0:  # the wind arrow, pointing downwind, in the upper-left corner
        d = 0.12 * half_span * plan.wind[:2] / speed
        base = np.array([mid[0] + 0.82 * half_span, mid[1] - 0.82 * half_span])
        ax.annotate("", (base[1] + d[1], base[0] + d[0]), (base[1] - d[1], base[0] - d[0]),
                    arrowprops={"arrowstyle": "-|>", "color": "C4", "lw": 2.0})
        src = float(np.degrees(np.arctan2(-plan.wind[1], -plan.wind[0])) % 360.0)
        ax.annotate(f"wind {speed:.2f} m/s\nfrom {src:.0f} deg", (base[1], base[0] - 0.2 *
                    half_span), ha="center", va="top", color="C4", fontsize="small")
    ax.set_xlabel("east $p_E$ (m)")
    ax.set_ylabel("north $p_N$ (m)")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="lower right", fontsize="small", framealpha=0.9)
    fig.suptitle(f"Planned path, top view (turn radius {plan.turn_radius:.1f} m)\n{caption}",
                 fontsize="medium")
    return fig


def _plan_side(plan: Plan, caption: str) -> Figure:
    fig = new_figure((9.0, 4.8))
    ax = fig.subplots()
    wp = plan.path.waypoints
    lengths = plan.path.segment_lengths()
    s = np.concatenate([[0.0], np.cumsum(lengths)])
    # the glide cone: altitudes from which the rest of the path reaches its end within the
    # margined glide range of every segment
    lo, hi = plan.glide_limits[:, 0], plan.glide_limits[:, 1]
    top = wp[-1, 2] + np.concatenate([np.cumsum((lengths / lo)[::-1])[::-1], [0.0]])
    bottom = wp[-1, 2] + np.concatenate([np.cumsum((lengths / hi)[::-1])[::-1], [0.0]])
    ax.fill_between(s, bottom, top, color="C0", alpha=0.15, lw=0,
                    label="feasible glide cone to the end (margined glide range)")
    ax.plot(s, top, color="C0", lw=0.8, ls="--")
    ax.plot(s, bottom, color="C0", lw=0.8, ls="--")
    for leg in plan.legs:
        i, j = leg.first_segment, leg.first_segment + leg.n_segments
        ax.plot(s[i:j + 1], wp[i:j + 1, 2], "-", color=_LEG_COLOURS[leg.kind], lw=1.8)
    for kind, colour in _LEG_COLOURS.items():
        ax.plot([], [], "-", color=colour, lw=1.8, label=kind)
    ax.plot(s[0], wp[0, 2], "o", color="k", mfc="white", ms=8, label="release")
    k = plan.legs[-1].first_segment
    ax.plot(s[k], wp[k, 2], "D", color="C2", ms=6, label="final entry")
    if isinstance(plan.target, WindowTarget):
        d = plan.target.outside_distance(wp)
        cross = int(np.flatnonzero(d <= 0.0)[0])
        f = d[cross - 1] / (d[cross - 1] - d[cross])
        s_w = s[cross - 1] + f * (s[cross] - s[cross - 1])
        c, h = plan.target.centre[2], 0.5 * plan.target.height
        ax.plot([s_w, s_w], [c - h, c + h], "-", color="C3", lw=5, solid_capstyle="butt",
                label=f"window ({plan.target.height:g} m high)")
    else:
        ax.plot(s[-1], wp[-1, 2], "X", color="C3", ms=11, label="target")
    ax.set_xlabel("horizontal distance along the path (m)")
    ax.set_ylabel("altitude $p_U$ (m)")
    style(ax)
    ax.set_xlim(-0.02 * s[-1], 1.03 * s[-1])  # room for the markers at both ends
    ax.legend(loc="upper right", fontsize="small", framealpha=0.9)
    loops = f"{plan.loops} loiter loop{'' if plan.loops == 1 else 's'}"
    fig.suptitle(f"Planned path, altitude profile (authority {plan.authority:.2f}, {loops})\n"
                 f"{caption}", fontsize="medium")
    return fig


def plot_plan(plan: Plan, out_dir: str | Path, *, prefix: str = "",
              title: str | None = None) -> list[Path]:
    """Write a planned path as two PNG files.

    Parameters
    ----------
    plan : Plan
        From :func:`~mpc_parafoil.guidance.planner.plan`.
    out_dir : str or Path
        Folder to write into; created if missing.
    prefix : str
        Put before every file name (no path separators).
    title : str, optional
        Second title line; by default the pattern, the wind and the final glide ratio.

    Returns
    -------
    list of Path
        In the order of :data:`PLAN_FIGURE_NAMES`: ``plan_top.png`` (east against north at
        equal scale: the legs coloured by kind, the release point with its heading, the final
        entry, the target or the window with its facade and the building side hatched, the wind
        arrow pointing downwind) and ``plan_side.png`` (altitude against the horizontal
        distance along the path, with the band of altitudes from which the rest of the path
        reaches its end within every segment's margined glide range).

    Raises
    ------
    PlotError
        If ``plan`` is not a :class:`~mpc_parafoil.guidance.planner.Plan`, ``out_dir`` is an
        existing file or ``prefix`` contains a path separator.
    """
    if not isinstance(plan, Plan):
        raise PlotError(f"plan: expected a Plan, got {type(plan).__name__}")
    folder = check_folder(out_dir, prefix)
    caption = title if title is not None else (
        f"{plan.pattern}; wind {np.round(plan.wind, 2).tolist()} m/s; final "
        f"{np.degrees(plan.final_track) % 360:.0f} deg at glide ratio "
        f"{plan.final_glide_ratio:.2f}")
    totals = plan.to_dict()["totals"]
    meta: dict[str, object] = {"target": plan.target.to_dict(), "wind_m_s": plan.wind.tolist(),
                               **{k: totals[k] for k in ("length_m", "drop_m", "loops",
                                                         "pattern", "turn_radius_m")}}
    figures = (_plan_top(plan, caption), _plan_side(plan, caption))
    return [save_png(fig, folder / f"{prefix}{stem}.png", meta)
            for fig, stem in zip(figures, PLAN_FIGURE_NAMES, strict=True)]
