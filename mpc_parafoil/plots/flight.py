"""Headless figures of closed-loop drops: one or several autopilots flown to the same target.

:func:`plot_drop` overlays the :class:`~mpc_parafoil.flight.FlightLog` of each autopilot (one
colour per autopilot, the same in every figure) and writes six PNG files: the drop in 3-D, the
drop from above with the target in close-up (for a window, a front view of the facade plane
with each crossing point against the window rectangle, above a plan view of the last 30 m),
the heading and the path errors, the brake deflections, the wind, and the solver's effort.

Window offsets follow :meth:`~mpc_parafoil.guidance.planner.WindowTarget.crossing`: lateral
positive to the right seen from outside looking in, vertical positive up, both from the window
centre, where the flown path first crosses the facade plane from outside.

The figures are drawn as those of :mod:`mpc_parafoil.plots` (Agg canvas, no pyplot, constrained
layout, 120 dpi) and carry each log's ``meta``, end and target in their PNG ``Description``.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from mpc_parafoil.flightlog import FlightLog
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.planner import GroundTarget, WindowTarget
from mpc_parafoil.plots.common import PlotError, check_folder, new_figure, save_png, style

__all__ = ["DROP_FIGURE_NAMES", "ZOOM_M", "plot_drop"]

Array = npt.NDArray[np.float64]

DROP_FIGURE_NAMES: tuple[str, ...] = (
    "drop_3d", "drop_top", "drop_heading", "drop_controls", "drop_wind", "drop_solver",
)
"""File stems (without prefix and ``.png``) written by :func:`plot_drop`, in order."""

ZOOM_M = 30.0
"""Depth of the close-up before the target, m."""

# one colour per autopilot; red is the target's, grey the planned path's
_COLOURS = ("C0", "C1", "C2", "C4", "C5", "C6", "C8", "C9")
_TARGET = "C3"
_PLANNED = "0.35"
_MIN_BOX = 0.35  # shortest side of the 3-D box, as a fraction of the longest horizontal one
_MOST_POINTS = 4000  # a line of a plant-rate log is thinned to about this many points
_DEG = 180.0 / math.pi
_GOOD_STATUS = ("solved", "not_an_optimizer")
_INEXACT_STATUS = ("solved_inaccurate",)
"""Usable but not converged: the rule for a real-time iteration (one QP per step), not a
failure. Every other status (``max_iter``, ``time_limit``, ``infeasible``, ``failed``) is one."""
_CROSSING_SIZES = (1.0, 0.7, 0.45)
"""Marker sizes of the 1st, 2nd, 3rd... controller's crossing, relative to the first: drawn
largest first, so that coinciding crossings stay visible as concentric rings."""


def _crossing_size(k: int, largest: float) -> float:
    return largest * _CROSSING_SIZES[min(k, len(_CROSSING_SIZES) - 1)]


def _thin(n: int) -> slice:
    """Every k-th sample so that about :data:`_MOST_POINTS` remain (the last kept)."""
    step = max(1, math.ceil(n / _MOST_POINTS))
    return slice((n - 1) % step, None, step)


def _dense(waypoints: Array, step: float = 0.5) -> Array:
    """A polyline resampled every ``step`` m or closer (vertices kept), ``(M, 3)``."""
    wp = np.asarray(waypoints, dtype=float)
    out = [wp[:1]]
    for a, b in itertools.pairwise(wp):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / step))
        out.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
    return np.vstack(out)


# ---------------------------------------------------------------------------- geometry
class _Frame:
    """The window's frame: distance in front of the facade, lateral and vertical offsets."""

    def __init__(self, target: WindowTarget) -> None:
        self.target = target
        self.centre = np.asarray(target.centre, dtype=float)
        self.normal = np.asarray(target.normal, dtype=float)  # [N, E], outwards
        self.right = np.array([self.normal[1], -self.normal[0]])  # right, looking in

    def coords(self, points: Array) -> Array:
        """``(M, 3)`` distance in front, lateral and vertical offset of NEU points, m."""
        rel = np.asarray(points, dtype=float)[:, :3] - self.centre
        return np.column_stack([rel[:, :2] @ self.normal, rel[:, :2] @ self.right, rel[:, 2]])

    def crossing(self, points: Array) -> tuple[Array, bool, Array]:
        """The first crossing of the facade plane from outside, interpolated, as
        ``[d = 0, lat, vert]`` (else the point nearest the plane, and ``False``), and the
        samples of the last :data:`ZOOM_M` m before it, in the window frame."""
        w = self.coords(points)
        d = w[:, 0]
        idx = np.flatnonzero((d[:-1] > 0.0) & (d[1:] <= 0.0))
        if idx.size == 0:
            return w[int(np.argmin(np.abs(d)))], False, w[d <= ZOOM_M + 1.0]
        i = int(idx[0])
        point = w[i] + d[i] / (d[i] - d[i + 1]) * (w[i + 1] - w[i])
        before = w[: i + 2]
        return point, True, before[before[:, 0] <= ZOOM_M + 1.0]


@dataclass
class _Scene:
    """What every figure draws: the logs, the target, the path, and the window geometry."""

    logs: dict[str, FlightLog]
    target: WindowTarget | GroundTarget | None
    path: PathDatabase | None
    frame: _Frame | None = None
    cross: dict[str, tuple[Array, bool, Array]] = field(default_factory=dict)
    planned: Array = field(default_factory=lambda: np.zeros((0, 3)))  # window frame

    def __post_init__(self) -> None:
        if isinstance(self.target, WindowTarget):
            self.frame = _Frame(self.target)
            self.cross = {k: self.frame.crossing(log.x) for k, log in self.logs.items()}
            if self.path is not None:
                self.planned = self.frame.crossing(_dense(self.path.waypoints))[2]

    def items(self) -> list[tuple[str, str, FlightLog]]:
        """``(label, colour, log)`` in drawing order."""
        return [(label, _COLOURS[k % len(_COLOURS)], log)
                for k, (label, log) in enumerate(self.logs.items())]

    def outcome(self, label: str) -> str:
        """How one drop ended against the target, for its legend entry."""
        log = self.logs[label]
        if self.frame is not None:
            (d, lat, vert), crossed, _ = self.cross[label]
            if not crossed:
                return f"{log.end}, facade not reached ({abs(d):.1f} m short)"
            tg = self.frame.target
            inside = abs(lat) <= 0.5 * tg.width and abs(vert) <= 0.5 * tg.height
            return (f"{'through' if inside else 'missed'}, {lat:+.2f} m lat {vert:+.2f} m vert"
                    f" ({math.hypot(lat, vert):.2f} m)")
        if isinstance(self.target, GroundTarget):
            miss = float(np.hypot(*(log.x[-1, :2] - self.target.position[:2])))
            return f"{log.end}, {miss:.2f} m from the target"
        return log.end

    def caption(self) -> str:
        """One line: the vehicle and the navigation, and how each flight ended."""
        first = next(iter(self.logs.values())).meta
        where = ", ".join(str(first[k]) for k in ("vehicle", "formulation") if k in first)
        if "navigation" in first:
            where += f", {first['navigation']} navigation"
        ends = []
        for label, _, log in self.items():
            ap = str(log.meta.get("autopilot", label))
            ends.append(f"{label}{'' if ap == label else f' ({ap})'} ended: {log.end}")
        return "; ".join(p for p in (where, ", ".join(ends)) if p)

    def mean_wind(self) -> Array:
        """Time-weighted mean wind over every log, NEU m/s."""
        total, weight = np.zeros(3), 0.0
        for log in self.logs.values():
            dt = np.diff(log.t)
            total += (log.wind[:-1] * dt[:, None]).sum(axis=0)
            weight += float(dt.sum())
        return total / weight if weight > 0.0 else total


# ---------------------------------------------------------------------------- legends
def _handles(scene: _Scene, *, notes: bool = False, markers: bool = False) -> list[Any]:
    """Legend entries: one per autopilot, then the planned path and the release/end markers."""
    out: list[Any] = [Line2D([], [], color=c, lw=2.0,
                             label=f"{label}: {scene.outcome(label)}" if notes else label)
                      for label, c, _ in scene.items()]
    if markers:
        if scene.path is not None:
            out.append(Line2D([], [], ls="--", color=_PLANNED, label="planned path"))
        out += [Line2D([], [], ls="", marker="o", color="0.3", mfc="white", label="release"),
                Line2D([], [], ls="", marker="x", color="0.3", mew=2, label="end of run")]
    return out


def _finish(fig: Figure, handles: Sequence[Any], what: str, scene: _Scene,
            ncol: int | None = None) -> Figure:
    fig.legend(handles=list(handles), loc="outside lower center", fontsize="small",
               frameon=False, ncol=ncol or min(len(handles), 4))
    fig.suptitle(f"{what}\n{scene.caption()}", fontsize="medium")
    return fig


def _window_patch(tg: WindowTarget, **kw: Any) -> Patch:
    return Patch(fc=_TARGET, ec=_TARGET, label=f"window {tg.width:g} m x {tg.height:g} m, "
                                               f"normal {tg.normal_deg % 360.0:g} deg", **kw)


# ---------------------------------------------------------------------------- drop_3d
def _drop_3d(scene: _Scene) -> Figure:
    fig = new_figure((9.5, 6.8))
    ax = fig.add_subplot(projection="3d")
    pts = [log.x[:, :3] for log in scene.logs.values()]
    if scene.path is not None:
        pts.append(scene.path.waypoints)
    if scene.frame is not None:
        pts.append(scene.frame.centre[None, :])
    elif isinstance(scene.target, GroundTarget):
        pts.append(scene.target.position[None, :])
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    floor = lo[2] = min(0.0, float(lo[2]))
    # equal scale on the three axes, each side of the box at least _MIN_BOX of the longest
    # (the vertical exaggerated, and so marked, when the drop is flat)
    span = np.maximum(hi - lo, 1.0) * 1.06
    longest = float(span[:2].max())
    span[:2] = np.maximum(span[:2], _MIN_BOX * longest)
    mid = 0.5 * (lo + hi)
    for _, c, log in scene.items():
        p = log.x[_thin(len(log.x)), :3]
        ax.plot(p[:, 1], p[:, 0], p[:, 2], color=c, lw=1.6)
        ax.plot(p[:, 1], p[:, 0], np.full(len(p), floor), color=c, lw=0.8, alpha=0.35)
        ax.plot(*log.x[0, [1, 0, 2]], "o", color=c, mfc="white", ms=7, mew=1.6)
        ax.plot(*log.x[-1, [1, 0, 2]], "x", color=c, ms=8, mew=2)
    if scene.path is not None:
        wp = scene.path.waypoints
        ax.plot(wp[:, 1], wp[:, 0], wp[:, 2], "--", color=_PLANNED, lw=1.3)
    handles = _handles(scene, markers=True)
    if scene.frame is not None:
        tg, cen = scene.frame.target, scene.frame.centre
        along = np.array([scene.frame.right[1], scene.frame.right[0], 0.0])  # E, N, U

        def quad(w: float, z0: float, z1: float) -> list[Array]:
            base = np.array([cen[1], cen[0], 0.0])
            return [np.array([base + a * w * along + [0.0, 0.0, z]
                              for a, z in ((-1, z0), (1, z0), (1, z1), (-1, z1))])]

        top = cen[2] + 0.5 * tg.height
        ax.add_collection3d(Poly3DCollection(
            quad(0.4 * float(span[:2].min()), floor, top + 0.25 * (top - floor)),
            facecolor="0.6", alpha=0.25, edgecolor="0.4", lw=0.8))
        ax.add_collection3d(Poly3DCollection(quad(0.5 * tg.width, top - tg.height, top),
                                             facecolor=_TARGET, alpha=0.9, edgecolor=_TARGET))
        ax.plot([cen[1]], [cen[0]], [cen[2]], "s", color=_TARGET, mfc="none", ms=9, mew=1.6)
        handles += [_window_patch(tg), Patch(fc="0.6", alpha=0.4, label="facade")]
    elif isinstance(scene.target, GroundTarget):
        p = scene.target.position
        ax.plot([p[1]], [p[0]], [p[2]], "X", color=_TARGET, ms=11)
        handles.append(Line2D([], [], ls="", marker="X", color=_TARGET, ms=9, label="target"))
    ax.set_xlim(mid[1] - 0.5 * span[1], mid[1] + 0.5 * span[1])
    ax.set_ylim(mid[0] - 0.5 * span[0], mid[0] + 0.5 * span[0])
    ax.set_zlim(floor, floor + span[2])
    box_z = max(float(span[2]), _MIN_BOX * longest)
    ax.set_box_aspect((span[1], span[0], box_z), zoom=1.15)
    first = next(iter(scene.logs.values()))
    travel = first.x[-1, :2] - first.x[0, :2]  # look across the drop, from behind its left
    ax.view_init(elev=20.0, azim=float(np.degrees(np.arctan2(travel[0], travel[1]))) - 125.0)
    ax.set_xlabel("east $p_E$ (m)")
    ax.set_ylabel("north $p_N$ (m)")
    ax.set_zlabel("up $p_U$ (m)")
    scale = box_z / float(span[2])
    note = f", vertical scale x{scale:.1f}" if scale > 1.05 else ""
    return _finish(fig, handles, f"Drop in 3-D (shadows on the ground{note})", scene)


# ---------------------------------------------------------------------------- drop_top
def _map(ax: Axes, scene: _Scene) -> None:
    """East-north map of the whole drop at equal scale."""
    pts = [log.x[:, :2] for log in scene.logs.values()]
    for _, c, log in scene.items():
        p = log.x[_thin(len(log.x))]
        ax.plot(p[:, 1], p[:, 0], color=c, lw=1.5, zorder=3)
        ax.plot(log.x[0, 1], log.x[0, 0], "o", color=c, mfc="white", ms=7, mew=1.6, zorder=4)
        ax.plot(log.x[-1, 1], log.x[-1, 0], "x", color=c, ms=8, mew=2, zorder=4)
    if scene.path is not None:
        wp = scene.path.waypoints
        ax.plot(wp[:, 1], wp[:, 0], "--", color=_PLANNED, lw=1.2, zorder=2)
        pts.append(wp[:, :2])
    fr = scene.frame
    if fr is not None:  # the facade, the building behind it hatched, and the window
        cen = fr.centre[:2]
        span = 2.0 * float(np.max(np.hypot(*(np.vstack(pts) - cen).T))) + 50.0
        block = np.array([cen + a * span * fr.right - b * 0.5 * span * fr.normal
                          for a, b in ((-1, 0), (1, 0), (1, 1), (-1, 1))])
        ax.fill(block[:, 1], block[:, 0], fc="0.88", ec="none", hatch="//", zorder=0)
        ax.plot(block[:2, 1], block[:2, 0], "-", color="0.2", lw=1.3, zorder=1)
        half = 0.5 * fr.target.width * fr.right
        ax.plot([cen[1] - half[1], cen[1] + half[1]], [cen[0] - half[0], cen[0] + half[0]], "-",
                color=_TARGET, lw=5, solid_capstyle="butt", zorder=5)
        ax.plot(cen[1], cen[0], "s", color=_TARGET, mfc="none", ms=10, mew=1.6, zorder=5)
        pts.append(cen[None, :])
    elif isinstance(scene.target, GroundTarget):
        p = scene.target.position
        ax.plot(p[1], p[0], "X", color=_TARGET, ms=11, zorder=5)
        pts.append(p[None, :2])
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.06 * float(max(hi - lo)) + 5.0
    # a starting point that the equal aspect may widen (auto=None: without a warning)
    ax.set_xlim(lo[1] - pad, hi[1] + pad, auto=None)
    ax.set_ylim(lo[0] - pad, hi[0] + pad, auto=None)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east $p_E$ (m)")
    ax.set_ylabel("north $p_N$ (m)")
    ax.grid(True, alpha=0.4)
    ax.set_title("whole drop from above (equal scale)", fontsize="medium")


def _wind_inset(ax: Axes, scene: _Scene) -> None:
    """The mean wind as an arrow pointing downwind, in the map's emptiest corner (once the
    map's limits are final)."""
    wind = scene.mean_wind()
    speed = float(np.hypot(wind[0], wind[1]))
    if speed < 0.05:
        return
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    ne = np.vstack([log.x[_thin(len(log.x)), :2] for log in scene.logs.values()])
    fx, fy = (ne[:, 1] - x0) / (x1 - x0), (ne[:, 0] - y0) / (y1 - y0)
    w, h = 0.26, 0.22
    corners = ((0.02, 0.76), (0.72, 0.76), (0.02, 0.02), (0.72, 0.02))
    crowd = [np.sum((fx > cx - 0.02) & (fx < cx + w) & (fy > cy - 0.02) & (fy < cy + h))
             for cx, cy in corners]
    inset = ax.inset_axes((*corners[int(np.argmin(crowd))], w, h))
    inset.set(xticks=[], yticks=[], facecolor=(1.0, 1.0, 1.0, 0.9))
    for spine in inset.spines.values():
        spine.set_color("0.6")
    inset.set_xlim(-1.0, 1.0, auto=None)
    inset.set_ylim(-1.0, 1.0, auto=None)
    inset.set_aspect("equal", adjustable="datalim")
    u = 0.45 * wind[:2] / speed
    inset.annotate("", (u[1], 0.3 + u[0]), (-u[1], 0.3 - u[0]), arrowprops={
        "arrowstyle": "-|>", "color": "C7", "lw": 2.2, "mutation_scale": 16})
    src = math.degrees(math.atan2(-wind[1], -wind[0])) % 360.0
    inset.text(0.0, -0.55, f"mean wind {speed:.2f} m/s\nfrom {src:.0f} deg", ha="center",
               va="center", fontsize="x-small", color="0.2")


def _crossing_marker(ax: Axes, xy: tuple[float, float], c: str, crossed: bool,
                     ms: float) -> None:
    ax.plot(*xy, "o", ms=ms, mew=1.5, color=c, mec="k" if crossed else c,
            mfc=c if crossed else "white", zorder=6)


def _front(ax: Axes, scene: _Scene, frame: _Frame, lat_half: float) -> None:
    """The facade plane seen from outside: crossing points against the window."""
    tg = frame.target
    w, h = tg.width, tg.height
    ax.add_patch(Rectangle((-0.5 * w, -0.5 * h), w, h, fc=_TARGET, alpha=0.12, ec="none"))
    ax.add_patch(Rectangle((-0.5 * w, -0.5 * h), w, h, fc="none", ec=_TARGET, lw=2.0))
    ax.plot([0.0], [0.0], "+", color=_TARGET, ms=12, mew=1.2)
    ax.plot(scene.planned[:, 1], scene.planned[:, 2], "--", color=_PLANNED, lw=1.0)
    verts = [0.5 * h]
    entries: list[Any] = []
    for k, (label, c, _) in enumerate(scene.items()):
        (_, lat, vert), crossed, last = scene.cross[label]
        ax.plot(last[:, 1], last[:, 2], "-", color=c, lw=1.0, alpha=0.55)
        ms = _crossing_size(k, 13.0)
        _crossing_marker(ax, (lat, vert), c, crossed, ms)
        # a drop that never reached the plane is scored as its nearest point
        where = f"{lat:+.2f}, {vert:+.2f}" if crossed else "no crossing"
        entries.append(Line2D([], [], ls="", marker="o", ms=0.75 * ms, mew=1.5, color=c,
                              mec="k" if crossed else c, mfc=c if crossed else "white",
                              label=f"{label}: {where}"))
        if crossed:
            verts.append(abs(vert))
    # the values in a legend placed where it hides the fewest points, not beside each marker
    # (crossings a few cm apart would print their labels over each other)
    ax.legend(handles=entries, loc="best", fontsize="small", framealpha=0.9,
              title="crossing: lateral, vertical (m)", title_fontsize="small")
    v_half = max(1.2 * max(verts), 1.5)
    ground = -float(frame.centre[2])
    if ground > -v_half:
        ax.axhspan(ground - 1e4, ground, fc="0.85", ec="none", zorder=0)
        ax.axhline(ground, color="0.3", lw=1.0)
    ax.set_xlim(-lat_half, lat_half, auto=None)  # last: the equal aspect may widen them
    ax.set_ylim(-v_half, v_half, auto=None)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_ylabel("vertical offset (m), + up")
    ax.grid(True, alpha=0.4)
    ax.set_title(f"facade plane seen from outside (window centre at {-ground:g} m)",
                 fontsize="medium")


def _plan_zoom(ax: Axes, scene: _Scene, frame: _Frame) -> None:
    """The last :data:`ZOOM_M` m seen from above, flying up the page into the facade."""
    ax.axhspan(-0.12 * ZOOM_M, 0.0, fc="0.88", ec="none", hatch="//", zorder=0)
    ax.axhline(0.0, color="0.2", lw=1.3, zorder=1)
    half = 0.5 * frame.target.width
    ax.plot([-half, half], [0.0, 0.0], "-", color=_TARGET, lw=6, solid_capstyle="butt",
            zorder=5)
    ax.plot(scene.planned[:, 1], scene.planned[:, 0], "--", color=_PLANNED, lw=1.2, zorder=2)
    for k, (label, c, _) in enumerate(scene.items()):
        (d, lat, _), crossed, last = scene.cross[label]
        ax.plot(last[:, 1], last[:, 0], "-", color=c, lw=1.5, zorder=3)
        _crossing_marker(ax, (lat, d), c, crossed, _crossing_size(k, 10.0))
    ax.set_ylim(ZOOM_M, -0.12 * ZOOM_M)  # the facade at the top, the approach flying up
    ax.set_xlabel("lateral offset (m), + right seen from outside looking in")
    ax.set_ylabel("distance in front\nof the facade (m)")
    style(ax)
    ax.set_title(f"last {ZOOM_M:g} m from above (window frame, scales differ)",
                 fontsize="medium")


def _ground_zoom(ax: Axes, scene: _Scene, target: GroundTarget) -> None:
    """Around a ground target, north-east offsets at equal scale."""
    p0 = target.position[:2]
    misses = [1.0]
    for _, c, log in scene.items():
        rel = log.x[:, :2] - p0
        near = np.hypot(rel[:, 0], rel[:, 1]) <= ZOOM_M
        ax.plot(np.where(near, rel[:, 1], np.nan), rel[:, 0], color=c, lw=1.5, zorder=3)
        ax.plot(rel[-1, 1], rel[-1, 0], "x", color=c, ms=10, mew=2.2, zorder=6)
        misses.append(float(np.hypot(*rel[-1])))
    if scene.path is not None:
        wp = scene.path.waypoints[:, :2] - p0
        ax.plot(wp[:, 1], wp[:, 0], "--", color=_PLANNED, lw=1.2, zorder=2)
    t = np.linspace(0.0, 2.0 * np.pi, 120)
    for r, ls in ((1.0, "-"), (5.0, ":"), (10.0, ":")):
        ax.plot(r * np.sin(t), r * np.cos(t), ls, color=_TARGET, lw=1.0, alpha=0.7)
        ax.annotate(f"{r:g} m", (r * 0.707, r * 0.707), color=_TARGET, fontsize="x-small")
    ax.plot(0.0, 0.0, "X", color=_TARGET, ms=11, zorder=5)
    half = min(max(1.25 * max(misses), 6.0), ZOOM_M)
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal", adjustable="box")
    ax.set(xlabel="east of the target (m)", ylabel="north of the target (m)")
    style(ax)
    ax.set_title("around the target (x: end of run)", fontsize="medium")


def _drop_top(scene: _Scene) -> Figure:
    handles = _handles(scene, notes=scene.target is not None, markers=True)
    front: Axes | None = None
    if scene.frame is not None:
        fig = new_figure((13.0, 7.8))
        axes = fig.subplot_mosaic([["map", "front"], ["map", "zoom"]],
                                  width_ratios=(1.0, 1.35), height_ratios=(1.25, 1.0))
        m, front, zoom = axes["map"], axes["front"], axes["zoom"]
        _plan_zoom(zoom, scene, scene.frame)
        lats = [abs(p[1]) for p, crossed, _ in scene.cross.values() if crossed]
        _front(front, scene, scene.frame,
               max(1.15 * max([0.5 * scene.frame.target.width, *lats]) + 0.3, 1.5))
        handles += [Line2D([], [], ls="", marker="o", color="0.3", mec="k", ms=8,
                           label="facade crossing"),
                    Line2D([], [], ls="", marker="o", color="0.3", mfc="white", ms=8,
                           label="nearest to the facade (no crossing)"),
                    Line2D([], [], color="0.3", lw=1.0, alpha=0.6,
                           label=f"last {ZOOM_M:g} m (front view: projected)"),
                    _window_patch(scene.frame.target, alpha=0.5),
                    Patch(fc="0.88", hatch="//", label="building")]
        what = "Drop from above, and the window crossing"
    elif isinstance(scene.target, GroundTarget):
        fig = new_figure((13.0, 6.6))
        m, zoom = fig.subplots(1, 2)
        _ground_zoom(zoom, scene, scene.target)
        handles.append(Line2D([], [], ls="", marker="X", color=_TARGET, ms=9, label="target"))
        what = "Drop from above, and the touchdown"
    else:
        fig = new_figure((8.0, 7.6))
        m = fig.subplots()
        what = "Drop from above"
    _map(m, scene)
    _finish(fig, handles, what, scene, ncol=3)
    fig.draw_without_rendering()  # settle the layout and the equal-aspect limits
    _wind_inset(m, scene)
    if front is not None:  # the plan view under the front view, on the same lateral scale
        zoom.set_xlim(front.get_xlim())
        front.sharex(zoom)
        front.set_autoscaley_on(True)  # the equal aspect now sets the vertical range
    return fig


# ---------------------------------------------------------------------------- time histories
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


def _drop_heading(scene: _Scene) -> Figure:
    fig = new_figure((9.0, 7.6))
    hd, ct, alt = _time_axes(fig, (r"heading $\psi$ (deg)",
                                   "cross-track error (m)\n+ right of the path",
                                   "altitude error (m)\n+ above the path"))
    seen = {"heading_ref": False, "cross_track": False, "altitude_error": False}
    for _, c, log in scene.items():
        psi = np.unwrap(log.x[:, 5])
        psi -= 2.0 * np.pi * np.round(psi[0] / (2.0 * np.pi))  # start within +-180 deg
        sl, n, refs = _thin(len(log.t)), len(log.ctrl_t), log.references
        hd.plot(log.t[sl], _DEG * psi[sl], color=c, lw=1.4)
        for key, ax in (("heading_ref", hd), ("cross_track", ct), ("altitude_error", alt)):
            if n == 0 or key not in refs or refs[key].size != n:
                continue
            seen[key] = True
            if key == "heading_ref":  # on the branch of the unwrapped heading
                psi_c = np.interp(log.ctrl_t, log.t, psi)
                err = (refs[key] - psi_c + np.pi) % (2.0 * np.pi) - np.pi
                ax.plot(log.ctrl_t, _DEG * (psi_c + err), "--", color=c, lw=1.2,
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
    return _finish(fig, _handles(scene) + _style_proxies(*styles),
                   "Heading (unwrapped) and path errors", scene)


def _drop_controls(scene: _Scene) -> Figure:
    fig = new_figure((9.0, 6.4))
    axes = _time_axes(fig, (r"symmetric brake $\delta_s$",
                            r"asymmetric brake $\delta_a$ (+ turns right)"))
    any_sat = False
    for _, c, log in scene.items():
        sl = _thin(len(log.t))
        for i, ax in enumerate(axes):
            sat = log.saturated[:, i]
            if np.any(sat):  # held to the next sample
                ax.fill_between(log.t, 0.0, 1.0, where=sat, step="post", color=c, alpha=0.16,
                                lw=0, transform=ax.get_xaxis_transform())
                any_sat = True
            ax.plot(log.t[sl], log.u_cmd[sl, i], "--", color=c, lw=1.0, alpha=0.8)
            ax.plot(log.t[sl], log.u[sl, i], "-", color=c, lw=1.5)
    axes[1].axhline(0.0, color="0.3", lw=0.8)
    handles = _handles(scene) + _style_proxies(("-", "applied (actuator)"), ("--", "commanded"))
    if any_sat:
        handles.append(Patch(fc="0.3", alpha=0.25, label="actuator saturated (shaded)"))
    return _finish(fig, handles, "Brake deflections (fraction of full travel)", scene)


def _drop_wind(scene: _Scene) -> Figure:
    fig = new_figure((9.0, 7.6))
    axes = _time_axes(fig, [f"{name} (m/s)" for name in ("north", "east", "up",
                                                         "horizontal\nspeed")])
    estimated = False
    for _, c, log in scene.items():
        sl = _thin(len(log.t))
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
    return _finish(fig, _handles(scene) + _style_proxies(*styles),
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


def _drop_solver(scene: _Scene) -> Figure:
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
    tax.set_yscale("log")
    tax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    tax.yaxis.set_major_formatter(ScalarFormatter())
    tax.yaxis.set_minor_formatter(NullFormatter())
    if marks["fallback"]:
        handles.append(Line2D([], [], ls="", marker="X", color="0.5", mec="k", ms=9,
                              label="fallback applied"))
    if marks["failure"]:
        handles.append(Line2D([], [], ls="", marker="D", color="0.3", mfc="none", mec="k",
                              ms=7, label="solver failure (max_iter, time_limit, infeasible "
                                          "or failed)"))
    return _finish(fig, handles, "Solver effort per autopilot step (solved_inaccurate: usable, "
                                 "not marked)", scene, ncol=2)


# ---------------------------------------------------------------------------- public
def _check(logs: Any, target: Any, path: Any, out_dir: Any) -> None:
    if not isinstance(logs, Mapping):
        raise PlotError(f"logs: expected a dict of label -> FlightLog, "
                        f"got {type(logs).__name__}")
    if not logs:
        raise PlotError("logs: expected at least one FlightLog, got none")
    for label, log in logs.items():
        if not isinstance(label, str):
            raise PlotError(f"logs: expected str labels, got {type(label).__name__} {label!r}")
        if not isinstance(log, FlightLog):
            raise PlotError(f"log {label!r}: expected a FlightLog, got {type(log).__name__}")
        if len(log.t) < 2 or log.x.shape != (len(log.t), 12):
            raise PlotError(f"log {label!r}: expected at least 2 plant samples of 12 states, "
                            f"got x of shape {log.x.shape}")
    if target is not None and not isinstance(target, WindowTarget | GroundTarget):
        raise PlotError(f"target: expected a WindowTarget, a GroundTarget or None, "
                        f"got {type(target).__name__}")
    if path is not None and not isinstance(path, PathDatabase):
        raise PlotError(f"path: expected a PathDatabase or None, got {type(path).__name__}")
    if not isinstance(out_dir, str | os.PathLike):
        raise PlotError(f"out_dir: expected a folder path (str or Path), "
                        f"got {type(out_dir).__name__}")


def plot_drop(
    logs: Mapping[str, FlightLog],
    out_dir: str | Path,
    *,
    target: WindowTarget | GroundTarget | None = None,
    path: PathDatabase | None = None,
    prefix: str = "",
) -> list[Path]:
    """Write the figures of one or several closed-loop drops as PNG files.

    Parameters
    ----------
    logs : mapping of str to FlightLog
        Flights from :func:`~mpc_parafoil.flight.fly`, overlaid; the keys are the legend labels
        (e.g. the autopilots), each drawn in the same colour in every figure.
    out_dir : str or Path
        Folder to write into; created if missing.
    target : WindowTarget or GroundTarget, optional
        What the drops aimed at; drawn, and scored in the legends.
    path : PathDatabase, optional
        The planned path, drawn dashed.
    prefix : str
        Put before every file name (no path separators).

    Returns
    -------
    list of Path
        In the order of :data:`DROP_FIGURE_NAMES`:

        * ``drop_3d.png``: east, north, up (m) with ground shadows, release and end points, the
          planned path, the facade and the window rectangle (or the ground target); the
          vertical is exaggerated, and so marked, when the drop is flat;
        * ``drop_top.png``: the whole drop from above at equal scale with the facade, the window
          and the mean wind (pointing downwind); for a window, the facade plane seen from
          outside with each crossing point (lateral and vertical offset from the window centre,
          m) against the window rectangle, above the last :data:`ZOOM_M` m seen from above in
          the window frame; for a ground target, the touchdowns within rings of 1, 5, 10 m;
        * ``drop_heading.png``: heading and its reference (deg, unwrapped), cross-track and
          altitude error (m) against time;
        * ``drop_controls.png``: applied ``delta_s`` and ``delta_a`` (commands dashed) against
          time, actuator saturation shaded;
        * ``drop_wind.png``: wind north, east, up and horizontal speed at the vehicle (m/s),
          the estimate dashed when the navigation was not perfect;
        * ``drop_solver.png``: wall time per autopilot step (ms, log scale) and lateral
          iterations; fallbacks and solver failures marked, the steps per status counted in
          the legend (``solved_inaccurate``, the rule for one real-time iteration, is usable
          and not marked).

    Raises
    ------
    PlotError
        If ``logs`` is not a non-empty mapping of str to flight logs of at least two samples,
        ``target`` or ``path`` is of the wrong type, ``out_dir`` is not a path, is an existing
        file or cannot be created, or ``prefix`` contains a path separator.
    """
    _check(logs, target, path, out_dir)
    try:
        folder = check_folder(out_dir, prefix)
    except OSError as exc:
        raise PlotError(f"out_dir: expected a folder that can be created, got {str(out_dir)!r}"
                        f" ({exc.strerror})") from exc
    scene = _Scene(dict(logs), target, path)
    meta: dict[str, object] = {
        "logs": {label: {"end": log.end, **log.meta} for label, log in scene.logs.items()},
        "target": target.to_dict() if target is not None else None,
        "path_waypoints": len(path.waypoints) if path is not None else 0,
    }
    makers = (_drop_3d, _drop_top, _drop_heading, _drop_controls, _drop_wind, _drop_solver)
    return [save_png(make(scene), folder / f"{prefix}{stem}.png", meta)
            for make, stem in zip(makers, DROP_FIGURE_NAMES, strict=True)]
