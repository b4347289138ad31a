"""Headless figures of simulated flights and of the performance tables.

:func:`plot_trajectory` draws one flight as the seed report's figures 4.10 to 4.15 (position,
body velocity, Euler angles, body rates, angle of attack, airspeed against time) plus a ground
track with the altitude profile; :func:`plot_comparison` overlays several flights on the same
figures, e.g. ``seed6`` on the seed's vehicle next to ``rigid6`` on the corrected one.
:func:`plot_polar` draws the tables of :mod:`mpc_parafoil.analysis.polar`: the speed polar, the
glides against symmetric brake and the steady turns against asymmetric brake. :func:`plot_plan`
draws a planned path of :mod:`mpc_parafoil.guidance.planner` from above and as an altitude profile.
The polar and plan figures live in :mod:`.polar` and :mod:`.plan`; this module hands their names on.

Everything is drawn on :class:`matplotlib.figure.Figure` objects with the Agg canvas: no pyplot,
no global state, no display needed. Figures are written as PNG files to an explicit folder; each
file carries its metadata (vehicle, formulation, step, method, swept inputs) in its PNG
``Description`` field.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure

from mpc_parafoil.model import STATE_NAMES
from mpc_parafoil.plots.common import (
    PlotError,
    check_folder,
    new_figure,
    save_png,
    style,
)
from mpc_parafoil.plots.plan import PLAN_FIGURE_NAMES, plot_plan
from mpc_parafoil.plots.polar import POLAR_FIGURE_NAMES, plot_polar
from mpc_parafoil.simulation.trajectory import Trajectory

__all__ = [
    "FIGURE_NAMES",
    "PLAN_FIGURE_NAMES",
    "POLAR_FIGURE_NAMES",
    "PlotError",
    "plot_comparison",
    "plot_plan",
    "plot_polar",
    "plot_trajectory",
    "plot_wind",
]

Array = npt.NDArray[np.float64]

_WIDE = (8.0, 6.4)
_SHORT = (8.0, 3.6)


@dataclass(frozen=True)
class _Panel:
    """One axes of a figure: a quantity against time."""

    label: str
    unit: str
    values: Callable[[Trajectory], Array]


@dataclass(frozen=True)
class _TimeFigure:
    """One of the seed's time-history figures."""

    stem: str
    seed_figure: str
    title: str
    panels: tuple[_Panel, ...]


def _state(name: str, scale: float = 1.0) -> Callable[[Trajectory], Array]:
    index = STATE_NAMES.index(name)
    return lambda traj: scale * traj.x[:, index]


def _air(index: int, scale: float = 1.0) -> Callable[[Trajectory], Array]:
    return lambda traj: scale * traj.air[:, index]


_DEG = float(np.rad2deg(1.0))
_NORTH, _EAST, _UP = (STATE_NAMES.index(n) for n in ("pN", "pE", "pU"))

_TIME_FIGURES: tuple[_TimeFigure, ...] = (
    _TimeFigure("fig4_10_position", "4.10", "Position, north-east-up", (
        _Panel("north $p_N$", "m", _state("pN")),
        _Panel("east $p_E$", "m", _state("pE")),
        _Panel("up $p_U$", "m", _state("pU")),
    )),
    _TimeFigure("fig4_11_body_velocity", "4.11", "Velocity in body axes", (
        _Panel("forward $u$", "m/s", _state("u")),
        _Panel("starboard $v$", "m/s", _state("v")),
        _Panel("down $w$", "m/s", _state("w")),
    )),
    _TimeFigure("fig4_12_euler_angles", "4.12", "Euler angles", (
        _Panel(r"roll $\phi$", "deg", _state("phi", _DEG)),
        _Panel(r"pitch $\theta$", "deg", _state("theta", _DEG)),
        _Panel(r"yaw $\psi$", "deg", _state("psi", _DEG)),
    )),
    _TimeFigure("fig4_13_angular_rates", "4.13", "Body angular rates", (
        _Panel("roll rate $p$", "deg/s", _state("p", _DEG)),
        _Panel("pitch rate $q$", "deg/s", _state("q", _DEG)),
        _Panel("yaw rate $r$", "deg/s", _state("r", _DEG)),
    )),
    _TimeFigure("fig4_14_angle_of_attack", "4.14", "Canopy angle of attack", (
        _Panel(r"angle of attack $\alpha$", "deg", _air(1, _DEG)),
    )),
    _TimeFigure("fig4_15_airspeed", "4.15", "Canopy airspeed", (
        _Panel("airspeed $V_a$", "m/s", _air(0)),
    )),
)

GROUND_TRACK = "ground_track"

FIGURE_NAMES: tuple[str, ...] = (*(f.stem for f in _TIME_FIGURES), GROUND_TRACK)
"""File stems (without prefix and ``.png``) written by :func:`plot_trajectory`, in order."""


def _caption(traj: Trajectory) -> str:
    """One line naming where a trajectory came from."""
    meta = traj.meta
    parts = [str(meta.get("vehicle", "unknown vehicle")), str(meta.get("formulation", "?"))]
    if meta.get("munk_moment"):
        parts.append("Munk moment on")
    if "method" in meta and "dt" in meta:
        parts.append(f"{meta['method']} dt = {float(meta['dt']):g} s")
    parts.append(f"status {traj.status}")
    return ", ".join(parts)


def _label(traj: Trajectory) -> str:
    meta = traj.meta
    return f"{meta.get('formulation', '?')} ({meta.get('vehicle', '?')})"


def _check_request(
    trajs: Mapping[str, Trajectory], out_dir: str | Path, prefix: str
) -> Path:
    if not trajs:
        raise PlotError("trajectories: expected at least one Trajectory, got none")
    for label, traj in trajs.items():
        if not isinstance(traj, Trajectory):
            raise PlotError(f"trajectory {label!r}: expected a Trajectory, "
                            f"got {type(traj).__name__}")
        if len(traj) < 2:
            raise PlotError(f"trajectory {label!r}: expected at least 2 samples, got {len(traj)}")
    return check_folder(out_dir, prefix)


def _save(fig: Figure, path: Path, trajs: Mapping[str, Trajectory]) -> Path:
    return save_png(
        fig, path, {label: {"status": t.status, **t.meta} for label, t in trajs.items()}
    )


def _time_figure(spec: _TimeFigure, trajs: Mapping[str, Trajectory], caption: str) -> Figure:
    n = len(spec.panels)
    fig = new_figure(_WIDE if n > 1 else _SHORT)
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    several = len(trajs) > 1
    for ax, panel in zip(axes, spec.panels, strict=True):
        for label, traj in trajs.items():
            ax.plot(traj.t, panel.values(traj), lw=1.4, label=label)
        ax.set_ylabel(f"{panel.label} ({panel.unit})")
        style(ax)
    axes[-1].set_xlabel("time since release (s)")
    if several:
        fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center",
                   ncol=min(len(trajs), 3), fontsize="small", frameon=False)
    fig.suptitle(f"Fig. {spec.seed_figure}  {spec.title}\n{caption}", fontsize="medium")
    return fig


def _horizontal_distance(traj: Trajectory) -> Array:
    """Distance flown over the ground since release, m (cumulative along the track)."""
    step = np.hypot(np.diff(traj.x[:, _NORTH]), np.diff(traj.x[:, _EAST]))
    return np.concatenate([[0.0], np.cumsum(step)])


def _ground_track_figure(trajs: Mapping[str, Trajectory], caption: str) -> Figure:
    fig = new_figure((10.0, 4.8))
    track, profile = fig.subplots(1, 2, width_ratios=(1.0, 1.25))
    for index, (label, traj) in enumerate(trajs.items()):
        color = f"C{index % 10}"
        north, east, up = traj.x[:, _NORTH], traj.x[:, _EAST], traj.x[:, _UP]
        track.plot(east, north, color=color, lw=1.4, label=label)
        track.plot(east[0], north[0], "o", color=color, ms=6, mfc="white")
        track.plot(east[-1], north[-1], "x", color=color, ms=8, mew=2)
        distance = _horizontal_distance(traj)
        profile.plot(distance, up, color=color, lw=1.4, label=label)
        profile.plot(distance[0], up[0], "o", color=color, ms=6, mfc="white")
        profile.plot(distance[-1], up[-1], "x", color=color, ms=8, mew=2)
    # proxy entries for the markers, drawn once in neutral grey
    track.plot([], [], "o", color="0.4", mfc="white", label="release")
    track.plot([], [], "x", color="0.4", mew=2, label="end of run")
    track.set_aspect("equal", adjustable="datalim")
    track.set_xlabel("east $p_E$ (m)")
    track.set_ylabel("north $p_N$ (m)")
    track.set_title("ground track", fontsize="medium")
    handles, labels = track.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 4),
               fontsize="small", frameon=False)
    profile.set_xlabel("horizontal distance flown (m)")
    profile.set_ylabel("altitude $p_U$ (m)")
    profile.set_title("altitude profile", fontsize="medium")
    for ax in (track, profile):
        ax.grid(True, alpha=0.4)
    fig.suptitle(f"Ground track and altitude profile\n{caption}", fontsize="medium")
    return fig


def _write_all(
    trajs: Mapping[str, Trajectory], folder: Path, prefix: str, caption: str
) -> list[Path]:
    written = []
    for spec in _TIME_FIGURES:
        fig = _time_figure(spec, trajs, caption)
        written.append(_save(fig, folder / f"{prefix}{spec.stem}.png", trajs))
    fig = _ground_track_figure(trajs, caption)
    written.append(_save(fig, folder / f"{prefix}{GROUND_TRACK}.png", trajs))
    return written


def plot_trajectory(
    traj: Trajectory,
    out_dir: str | Path,
    *,
    prefix: str = "",
    title: str | None = None,
) -> list[Path]:
    """Write the seed's figures 4.10-4.15 and a ground track of one flight as PNG files.

    Parameters
    ----------
    traj : Trajectory
        The flight, e.g. from :func:`~mpc_parafoil.simulation.simulate.simulate`.
    out_dir : str or Path
        Folder to write into; created if missing.
    prefix : str
        Put before every file name (no path separators).
    title : str, optional
        Second title line of every figure; by default vehicle, formulation, integrator and
        status from ``traj.meta``.

    Returns
    -------
    list of Path
        The files written, in the order of :data:`FIGURE_NAMES`: ``fig4_10_position.png``
        (north, east, up in m), ``fig4_11_body_velocity.png`` (u, v, w in m/s),
        ``fig4_12_euler_angles.png`` (roll, pitch, yaw in deg), ``fig4_13_angular_rates.png``
        (p, q, r in deg/s), ``fig4_14_angle_of_attack.png`` (deg), ``fig4_15_airspeed.png``
        (m/s) and ``ground_track.png`` (east against north at equal scale, and altitude against
        the horizontal distance flown).

    Raises
    ------
    PlotError
        If ``traj`` is not a trajectory of at least two samples, ``out_dir`` is an existing
        file or ``prefix`` contains a path separator.
    """
    trajs = {_label(traj): traj}
    folder = _check_request(trajs, out_dir, prefix)
    return _write_all(trajs, folder, prefix, title if title is not None else _caption(traj))


def plot_comparison(
    trajs: Mapping[str, Trajectory],
    out_dir: str | Path,
    prefix: str = "compare_",
    *,
    title: str | None = None,
) -> list[Path]:
    """Overlay several flights on the figures of :func:`plot_trajectory`.

    Parameters
    ----------
    trajs : mapping of str to Trajectory
        Flights to overlay; the keys are the legend labels, in drawing order.
    out_dir : str or Path
        Folder to write into; created if missing.
    prefix : str
        Put before every file name (no path separators), so that the overlays can sit beside
        the single-flight figures.
    title : str, optional
        Second title line of every figure; by default the labels joined by ``vs`` (a diverged
        flight marked so).

    Returns
    -------
    list of Path
        The files written, in the order of :data:`FIGURE_NAMES`.

    Raises
    ------
    PlotError
        If ``trajs`` is empty or holds anything but trajectories of at least two samples,
        ``out_dir`` is an existing file or ``prefix`` contains a path separator.
    """
    folder = _check_request(trajs, out_dir, prefix)
    caption = title if title is not None else " vs ".join(
        f"{label} [{t.status}]" if t.failed else label for label, t in trajs.items()
    )
    return _write_all(dict(trajs), folder, prefix, caption)


def plot_wind(traj: Trajectory, out_dir: str | Path, *, prefix: str = "") -> Path:
    """Write ``wind.png``: the wind the flight went through, north / east / up and speed.

    Parameters
    ----------
    traj : Trajectory
        The flight (its ``wind`` column is the wind held over each step, NEU m/s).
    out_dir : str or Path
        Folder to write into; created if missing.
    prefix : str
        Put before the file name (no path separators).

    Returns
    -------
    Path
        The file written.
    """
    trajs = {_label(traj): traj}
    folder = _check_request(trajs, out_dir, prefix)
    fig = new_figure(_WIDE)
    axes = fig.subplots(4, 1, sharex=True)
    names = ("north", "east", "up")
    for i, ax in enumerate(axes[:3]):
        ax.plot(traj.t, traj.wind[:, i], lw=1.2)
        ax.set_ylabel(f"{names[i]} (m/s)")
        style(ax)
    speed = np.hypot(traj.wind[:, 0], traj.wind[:, 1])
    axes[3].plot(traj.t, speed, lw=1.2, color="k")
    axes[3].set_ylabel("horizontal\nspeed (m/s)")
    style(axes[3])
    axes[3].set_xlabel("time since release (s)")
    fig.suptitle(f"Wind at the vehicle (velocity of the air, north-east-up)\n{_caption(traj)}",
                 fontsize="medium")
    return _save(fig, folder / f"{prefix}wind.png", trajs)
