"""What every figure of a guided drop draws: the logs, the target, the window's frame, legends.

:class:`Scene` holds the flight logs of one or several autopilots with the target and the
planned path (and, for a window, each flight's crossing of the facade plane in the window's
:class:`Frame`); :mod:`.drop_maps` and :mod:`.drop_histories` draw from it, :mod:`.flight`
writes the files.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from mpc_parafoil.flight.flightlog import FlightLog
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.planner import GroundTarget, WindowTarget
from mpc_parafoil.model import STATE_NAMES

__all__ = [
    "COLOURS",
    "DEG",
    "EAST",
    "HORIZONTAL",
    "MOST_POINTS",
    "NORTH",
    "PLANNED",
    "POSITION",
    "TARGET",
    "UP",
    "YAW",
    "ZOOM_M",
    "Frame",
    "Scene",
    "finish",
    "legend_handles",
    "thin",
    "window_patch",
]

Array = npt.NDArray[np.float64]

# one colour per autopilot; red is the target's, grey the planned path's
COLOURS = ("C0", "C1", "C2", "C4", "C5", "C6", "C8", "C9")
TARGET = "C3"
PLANNED = "0.35"
MOST_POINTS = 4000  # a line of a plant-rate log is thinned to about this many points
DEG = 180.0 / math.pi
ZOOM_M = 30.0
"""Depth of the close-up before the target, m."""

# the log's states by name: NEU position (pN, pE, pU in this order), horizontal, heading
NORTH, EAST, UP = (STATE_NAMES.index(n) for n in ("pN", "pE", "pU"))
POSITION = slice(NORTH, UP + 1)
HORIZONTAL = slice(NORTH, EAST + 1)
YAW = STATE_NAMES.index("psi")


def thin(n: int) -> slice:
    """Every k-th sample so that about :data:`MOST_POINTS` remain (the last kept)."""
    step = max(1, math.ceil(n / MOST_POINTS))
    return slice((n - 1) % step, None, step)


def _dense(waypoints: Array, step: float = 0.5) -> Array:
    """A polyline resampled every ``step`` m or closer (vertices kept), ``(M, 3)``."""
    wp = np.asarray(waypoints, dtype=float)
    out = [wp[:1]]
    for a, b in itertools.pairwise(wp):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / step))
        out.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
    return np.vstack(out)


class Frame:
    """The window's frame: distance in front of the facade, lateral and vertical offsets."""

    def __init__(self, target: WindowTarget) -> None:
        self.target = target
        self.centre = np.asarray(target.centre, dtype=float)
        self.normal = np.asarray(target.normal, dtype=float)  # [N, E], outwards
        self.right = np.array([self.normal[1], -self.normal[0]])  # right, looking in

    def coords(self, points: Array) -> Array:
        """``(M, 3)`` distance in front, lateral and vertical offset of NEU points, m."""
        rel = np.asarray(points, dtype=float)[:, POSITION] - self.centre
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
class Scene:
    """What every figure draws: the logs, the target, the path, and the window geometry."""

    logs: dict[str, FlightLog]
    target: WindowTarget | GroundTarget | None
    path: PathDatabase | None
    frame: Frame | None = None
    cross: dict[str, tuple[Array, bool, Array]] = field(default_factory=dict)
    planned: Array = field(default_factory=lambda: np.zeros((0, 3)))  # window frame

    def __post_init__(self) -> None:
        if isinstance(self.target, WindowTarget):
            self.frame = Frame(self.target)
            self.cross = {k: self.frame.crossing(log.x) for k, log in self.logs.items()}
            if self.path is not None:
                self.planned = self.frame.crossing(_dense(self.path.waypoints))[2]

    def items(self) -> list[tuple[str, str, FlightLog]]:
        """``(label, colour, log)`` in drawing order."""
        return [(label, COLOURS[k % len(COLOURS)], log)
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
            miss = float(np.hypot(*(log.x[-1, HORIZONTAL] - self.target.position[:2])))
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


def legend_handles(scene: Scene, *, notes: bool = False, markers: bool = False) -> list[Any]:
    """Legend entries: one per autopilot, then the planned path and the release/end markers."""
    out: list[Any] = [Line2D([], [], color=c, lw=2.0,
                             label=f"{label}: {scene.outcome(label)}" if notes else label)
                      for label, c, _ in scene.items()]
    if markers:
        if scene.path is not None:
            out.append(Line2D([], [], ls="--", color=PLANNED, label="planned path"))
        out += [Line2D([], [], ls="", marker="o", color="0.3", mfc="white", label="release"),
                Line2D([], [], ls="", marker="x", color="0.3", mew=2, label="end of run")]
    return out


def finish(fig: Figure, handles: Sequence[Any], what: str, scene: Scene,
            ncol: int | None = None) -> Figure:
    fig.legend(handles=list(handles), loc="outside lower center", fontsize="small",
               frameon=False, ncol=ncol or min(len(handles), 4))
    fig.suptitle(f"{what}\n{scene.caption()}", fontsize="medium")
    return fig


def window_patch(tg: WindowTarget, **kw: Any) -> Patch:
    return Patch(fc=TARGET, ec=TARGET, label=f"window {tg.width:g} m x {tg.height:g} m, "
                                               f"normal {tg.normal_deg % 360.0:g} deg", **kw)
