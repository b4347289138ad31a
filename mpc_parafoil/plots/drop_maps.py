"""The maps of a guided drop: the drop in 3-D (``drop_3d``) and from above with the target in
close-up (``drop_top``: for a window the facade plane seen from outside above the last
:data:`~.drop_scene.ZOOM_M` m, for a ground target the touchdowns within rings).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from mpc_parafoil.guidance.planner import GroundTarget
from mpc_parafoil.plots.common import new_figure, style
from mpc_parafoil.plots.drop_scene import (
    EAST,
    HORIZONTAL,
    NORTH,
    PLANNED,
    POSITION,
    TARGET,
    UP,
    ZOOM_M,
    Frame,
    Scene,
    finish,
    legend_handles,
    thin,
    window_patch,
)

__all__ = ["drop_3d", "drop_top"]

Array = npt.NDArray[np.float64]

_MIN_BOX = 0.35  # shortest side of the 3-D box, as a fraction of the longest horizontal one
_CROSSING_SIZES = (1.0, 0.7, 0.45)
"""Marker sizes of the 1st, 2nd, 3rd... controller's crossing, relative to the first: drawn
largest first, so that coinciding crossings stay visible as concentric rings."""


def _crossing_size(k: int, largest: float) -> float:
    return largest * _CROSSING_SIZES[min(k, len(_CROSSING_SIZES) - 1)]


def drop_3d(scene: Scene) -> Figure:
    fig = new_figure((9.5, 6.8))
    ax = fig.add_subplot(projection="3d")
    pts = [log.x[:, POSITION] for log in scene.logs.values()]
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
        p = log.x[thin(len(log.x)), POSITION]
        ax.plot(p[:, 1], p[:, 0], p[:, 2], color=c, lw=1.6)
        ax.plot(p[:, 1], p[:, 0], np.full(len(p), floor), color=c, lw=0.8, alpha=0.35)
        ax.plot(*log.x[0, [EAST, NORTH, UP]], "o", color=c, mfc="white", ms=7, mew=1.6)
        ax.plot(*log.x[-1, [EAST, NORTH, UP]], "x", color=c, ms=8, mew=2)
    if scene.path is not None:
        wp = scene.path.waypoints
        ax.plot(wp[:, 1], wp[:, 0], wp[:, 2], "--", color=PLANNED, lw=1.3)
    handles = legend_handles(scene, markers=True)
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
                                             facecolor=TARGET, alpha=0.9, edgecolor=TARGET))
        ax.plot([cen[1]], [cen[0]], [cen[2]], "s", color=TARGET, mfc="none", ms=9, mew=1.6)
        handles += [window_patch(tg), Patch(fc="0.6", alpha=0.4, label="facade")]
    elif isinstance(scene.target, GroundTarget):
        p = scene.target.position
        ax.plot([p[1]], [p[0]], [p[2]], "X", color=TARGET, ms=11)
        handles.append(Line2D([], [], ls="", marker="X", color=TARGET, ms=9, label="target"))
    ax.set_xlim(mid[1] - 0.5 * span[1], mid[1] + 0.5 * span[1])
    ax.set_ylim(mid[0] - 0.5 * span[0], mid[0] + 0.5 * span[0])
    ax.set_zlim(floor, floor + span[2])
    box_z = max(float(span[2]), _MIN_BOX * longest)
    ax.set_box_aspect((span[1], span[0], box_z), zoom=1.15)
    first = next(iter(scene.logs.values()))
    # look across the drop, from behind its left
    travel = first.x[-1, HORIZONTAL] - first.x[0, HORIZONTAL]
    ax.view_init(elev=20.0, azim=float(np.degrees(np.arctan2(travel[0], travel[1]))) - 125.0)
    ax.set_xlabel("east $p_E$ (m)")
    ax.set_ylabel("north $p_N$ (m)")
    ax.set_zlabel("up $p_U$ (m)")
    scale = box_z / float(span[2])
    note = f", vertical scale x{scale:.1f}" if scale > 1.05 else ""
    return finish(fig, handles, f"Drop in 3-D (shadows on the ground{note})", scene)


def _map(ax: Axes, scene: Scene) -> None:
    """East-north map of the whole drop at equal scale."""
    pts = [log.x[:, HORIZONTAL] for log in scene.logs.values()]
    for _, c, log in scene.items():
        p = log.x[thin(len(log.x))]
        ax.plot(p[:, EAST], p[:, NORTH], color=c, lw=1.5, zorder=3)
        ax.plot(log.x[0, EAST], log.x[0, NORTH], "o", color=c, mfc="white", ms=7, mew=1.6, zorder=4)
        ax.plot(log.x[-1, EAST], log.x[-1, NORTH], "x", color=c, ms=8, mew=2, zorder=4)
    if scene.path is not None:
        wp = scene.path.waypoints
        ax.plot(wp[:, 1], wp[:, 0], "--", color=PLANNED, lw=1.2, zorder=2)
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
                color=TARGET, lw=5, solid_capstyle="butt", zorder=5)
        ax.plot(cen[1], cen[0], "s", color=TARGET, mfc="none", ms=10, mew=1.6, zorder=5)
        pts.append(cen[None, :])
    elif isinstance(scene.target, GroundTarget):
        p = scene.target.position
        ax.plot(p[1], p[0], "X", color=TARGET, ms=11, zorder=5)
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


def _wind_inset(ax: Axes, scene: Scene) -> None:
    """The mean wind as an arrow pointing downwind, in the map's emptiest corner (once the
    map's limits are final)."""
    wind = scene.mean_wind()
    speed = float(np.hypot(wind[0], wind[1]))
    if speed < 0.05:
        return
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    ne = np.vstack([log.x[thin(len(log.x)), HORIZONTAL] for log in scene.logs.values()])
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


def _front(ax: Axes, scene: Scene, frame: Frame, lat_half: float) -> None:
    """The facade plane seen from outside: crossing points against the window."""
    tg = frame.target
    w, h = tg.width, tg.height
    ax.add_patch(Rectangle((-0.5 * w, -0.5 * h), w, h, fc=TARGET, alpha=0.12, ec="none"))
    ax.add_patch(Rectangle((-0.5 * w, -0.5 * h), w, h, fc="none", ec=TARGET, lw=2.0))
    ax.plot([0.0], [0.0], "+", color=TARGET, ms=12, mew=1.2)
    ax.plot(scene.planned[:, 1], scene.planned[:, 2], "--", color=PLANNED, lw=1.0)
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


def _plan_zoom(ax: Axes, scene: Scene, frame: Frame) -> None:
    """The last :data:`ZOOM_M` m seen from above, flying up the page into the facade."""
    ax.axhspan(-0.12 * ZOOM_M, 0.0, fc="0.88", ec="none", hatch="//", zorder=0)
    ax.axhline(0.0, color="0.2", lw=1.3, zorder=1)
    half = 0.5 * frame.target.width
    ax.plot([-half, half], [0.0, 0.0], "-", color=TARGET, lw=6, solid_capstyle="butt",
            zorder=5)
    ax.plot(scene.planned[:, 1], scene.planned[:, 0], "--", color=PLANNED, lw=1.2, zorder=2)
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


def _ground_zoom(ax: Axes, scene: Scene, target: GroundTarget) -> None:
    """Around a ground target, north-east offsets at equal scale."""
    p0 = target.position[:2]
    misses = [1.0]
    for _, c, log in scene.items():
        rel = log.x[:, HORIZONTAL] - p0
        near = np.hypot(rel[:, 0], rel[:, 1]) <= ZOOM_M
        ax.plot(np.where(near, rel[:, 1], np.nan), rel[:, 0], color=c, lw=1.5, zorder=3)
        ax.plot(rel[-1, 1], rel[-1, 0], "x", color=c, ms=10, mew=2.2, zorder=6)
        misses.append(float(np.hypot(*rel[-1])))
    if scene.path is not None:
        wp = scene.path.waypoints[:, :2] - p0
        ax.plot(wp[:, 1], wp[:, 0], "--", color=PLANNED, lw=1.2, zorder=2)
    t = np.linspace(0.0, 2.0 * np.pi, 120)
    for r, ls in ((1.0, "-"), (5.0, ":"), (10.0, ":")):
        ax.plot(r * np.sin(t), r * np.cos(t), ls, color=TARGET, lw=1.0, alpha=0.7)
        ax.annotate(f"{r:g} m", (r * 0.707, r * 0.707), color=TARGET, fontsize="x-small")
    ax.plot(0.0, 0.0, "X", color=TARGET, ms=11, zorder=5)
    half = min(max(1.25 * max(misses), 6.0), ZOOM_M)
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal", adjustable="box")
    ax.set(xlabel="east of the target (m)", ylabel="north of the target (m)")
    style(ax)
    ax.set_title("around the target (x: end of run)", fontsize="medium")


def drop_top(scene: Scene) -> Figure:
    handles = legend_handles(scene, notes=scene.target is not None, markers=True)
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
                    window_patch(scene.frame.target, alpha=0.5),
                    Patch(fc="0.88", hatch="//", label="building")]
        what = "Drop from above, and the window crossing"
    elif isinstance(scene.target, GroundTarget):
        fig = new_figure((13.0, 6.6))
        m, zoom = fig.subplots(1, 2)
        _ground_zoom(zoom, scene, scene.target)
        handles.append(Line2D([], [], ls="", marker="X", color=TARGET, ms=9, label="target"))
        what = "Drop from above, and the touchdown"
    else:
        fig = new_figure((8.0, 7.6))
        m = fig.subplots()
        what = "Drop from above"
    _map(m, scene)
    finish(fig, handles, what, scene, ncol=3)
    fig.draw_without_rendering()  # settle the layout and the equal-aspect limits
    _wind_inset(m, scene)
    if front is not None:  # the plan view under the front view, on the same lateral scale
        zoom.set_xlim(front.get_xlim())
        front.sharex(zoom)
        front.set_autoscaley_on(True)  # the equal aspect now sets the vertical range
    return fig
