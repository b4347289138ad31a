"""Headless figures of simulated flights and of the performance tables.

:func:`plot_trajectory` draws one flight as the seed report's figures 4.10 to 4.15 (position,
body velocity, Euler angles, body rates, angle of attack, airspeed against time) plus a ground
track with the altitude profile; :func:`plot_comparison` overlays several flights on the same
figures, e.g. ``seed6`` on the seed's vehicle next to ``rigid6`` on the corrected one.
:func:`plot_polar` draws the tables of :mod:`mpc_parafoil.polar`: the speed polar, the glides
against symmetric brake and the steady turns against asymmetric brake. :func:`plot_plan` draws
a planned path of :mod:`mpc_parafoil.guidance.planner` from above and as an altitude profile.

Everything is drawn on :class:`matplotlib.figure.Figure` objects with the Agg canvas: no pyplot,
no global state, no display needed. Figures are written as PNG files to an explicit folder; each
file carries its metadata (vehicle, formulation, step, method, swept inputs) in its PNG
``Description`` field.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

from mpc_parafoil.guidance.planner import Plan, WindowTarget
from mpc_parafoil.plots.common import (
    PlotError,
    check_folder,
    new_figure,
    save_png,
    style,
)
from mpc_parafoil.polar import GlidePolar, TurnPerformance
from mpc_parafoil.trajectory import Trajectory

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


def _state(index: int, scale: float = 1.0) -> Callable[[Trajectory], Array]:
    return lambda traj: scale * traj.x[:, index]


def _air(index: int, scale: float = 1.0) -> Callable[[Trajectory], Array]:
    return lambda traj: scale * traj.air[:, index]


_DEG = float(np.rad2deg(1.0))

_TIME_FIGURES: tuple[_TimeFigure, ...] = (
    _TimeFigure("fig4_10_position", "4.10", "Position, north-east-up", (
        _Panel("north $p_N$", "m", _state(0)),
        _Panel("east $p_E$", "m", _state(1)),
        _Panel("up $p_U$", "m", _state(2)),
    )),
    _TimeFigure("fig4_11_body_velocity", "4.11", "Velocity in body axes", (
        _Panel("forward $u$", "m/s", _state(6)),
        _Panel("starboard $v$", "m/s", _state(7)),
        _Panel("down $w$", "m/s", _state(8)),
    )),
    _TimeFigure("fig4_12_euler_angles", "4.12", "Euler angles", (
        _Panel(r"roll $\phi$", "deg", _state(3, _DEG)),
        _Panel(r"pitch $\theta$", "deg", _state(4, _DEG)),
        _Panel(r"yaw $\psi$", "deg", _state(5, _DEG)),
    )),
    _TimeFigure("fig4_13_angular_rates", "4.13", "Body angular rates", (
        _Panel("roll rate $p$", "deg/s", _state(9, _DEG)),
        _Panel("pitch rate $q$", "deg/s", _state(10, _DEG)),
        _Panel("yaw rate $r$", "deg/s", _state(11, _DEG)),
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
    step = np.hypot(np.diff(traj.x[:, 0]), np.diff(traj.x[:, 1]))
    return np.concatenate([[0.0], np.cumsum(step)])


def _ground_track_figure(trajs: Mapping[str, Trajectory], caption: str) -> Figure:
    fig = new_figure((10.0, 4.8))
    track, profile = fig.subplots(1, 2, width_ratios=(1.0, 1.25))
    for index, (label, traj) in enumerate(trajs.items()):
        color = f"C{index % 10}"
        north, east, up = traj.x[:, 0], traj.x[:, 1], traj.x[:, 2]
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
        The flight, e.g. from :func:`~mpc_parafoil.simulate.simulate`.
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


# ---------------------------------------------------------------------------- performance
POLAR_FIGURE_NAMES: tuple[str, ...] = ("polar_speed", "polar_brake", "turn_performance")
"""File stems written by :func:`plot_polar` (the last only when turns are given), in order."""


def _nice_glide_ratios(low: float, high: float, most: int) -> Array:
    """Round glide ratios in ``[low, high]``, at most about ``most`` of them, for guide lines."""
    span = max(high - low, 1e-6)
    step = float(10.0 ** np.floor(np.log10(span)))
    for mult in (0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 2.5, 5.0, 10.0):
        if span / (mult * step) <= most:
            step *= mult
            break
    values = np.arange(np.ceil(low / step) * step, high + 1e-9 * step, step)
    return values[values > 0.0]


def _draw_polar(ax: Axes, polar: GlidePolar, turns: TurnPerformance | None,
                h_lim: tuple[float, float], s_lim: tuple[float, float], *, detail: bool) -> None:
    """Draw the polar into ``ax`` over the window ``h_lim`` x ``s_lim`` (sink growing down)."""
    h, sink, ds, g = polar.horizontal_speed, polar.sink_rate, polar.delta_s, polar.glide_ratio
    best, low_sink = int(np.argmax(g)), int(np.argmin(sink))
    (h0, h1), (s0, s1) = h_lim, s_lim
    # lines of constant glide ratio through the origin, labelled where they leave the window
    g_low, g_high = h0 / s1, (h1 / s0 if s0 > 0.0 else 2.0 * float(g.max()))
    for ratio in _nice_glide_ratios(g_low, g_high, 8 if detail else 3):
        ax.plot([0.0, h1], [0.0, h1 / ratio], color="0.55", lw=0.8, ls=":", zorder=1)
        seg = (max(h0, ratio * s0), min(h1, ratio * s1))
        if detail and seg[1] > seg[0]:
            hl = seg[0] + 0.93 * (seg[1] - seg[0])
            ax.annotate(f"{ratio:g}", (hl, hl / ratio), ha="center", va="center",
                        color="0.35", fontsize="x-small",
                        bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none"})
    ax.plot([0.0, h1], [0.0, h1 / g[best]], color="C3", lw=1.0, ls="--", zorder=2,
            label=f"best glide {g[best]:.3g} at $\\delta_s$ = {ds[best]:g}")
    ax.plot(h, sink, "o-" if detail else "-", color="C0", lw=1.6, ms=5, zorder=3,
            label="straight glides (labels: $\\delta_s$)")
    if turns is not None:
        ax.plot(turns.horizontal_speed, turns.sink_rate, ".", color="C1", ms=5, zorder=3,
                label=f"steady turns at $\\delta_s$ = {turns.delta_s:g}, "
                      f"$|\\delta_a| \\leq$ {np.max(np.abs(turns.delta_a)):g}")
    if detail:
        ax.plot(h[low_sink], sink[low_sink], "s", color="C2", ms=10, mfc="none", mew=1.6,
                zorder=4, label=f"minimum sink {sink[low_sink]:.3g} m/s at $\\delta_s$ = "
                                f"{ds[low_sink]:g}")
        for hk, sk, dk in zip(h, sink, ds, strict=True):  # labels above the curve
            ax.annotate(f"{dk:g}", (hk, sk), textcoords="offset points", xytext=(0, 8),
                        ha="center", fontsize="x-small", color="C0")
    ax.set_xlim(h0, h1)
    ax.set_ylim(s1, s0)  # sink rate grows downward, as on a classic speed polar


def _speed_polar_figure(polar: GlidePolar, turns: TurnPerformance | None,
                        caption: str) -> Figure:
    fig = new_figure((10.0, 5.6))
    ax, overview = fig.subplots(1, 2, width_ratios=(2.4, 1.0))
    h = np.concatenate([polar.horizontal_speed, turns.horizontal_speed if turns else []])
    s = np.concatenate([polar.sink_rate, turns.sink_rate if turns else []])
    pad_h = 0.08 * max(float(np.ptp(h)), 0.1 * float(h.max()))
    pad_s = 0.12 * max(float(np.ptp(s)), 0.1 * float(s.max()))
    h_lim = (float(h.min()) - pad_h, float(h.max()) + pad_h)
    s_lim = (float(s.min()) - 1.5 * pad_s, float(s.max()) + pad_s)
    _draw_polar(ax, polar, turns, h_lim, s_lim, detail=True)
    ax.set_xlabel("horizontal speed (m/s)")
    ax.set_ylabel("sink rate (m/s, down)")
    ax.set_title("dotted: constant glide ratio (labelled)", fontsize="small", color="0.35")
    style(ax)
    ax.margins(0.0)
    ax.legend(loc="lower left", fontsize="small", framealpha=0.9)
    # the whole polar from the origin, where the lines of constant glide ratio start
    _draw_polar(overview, polar, turns, (0.0, 1.08 * float(h.max())),
                (0.0, 1.15 * float(s.max())), detail=False)
    overview.add_patch(Rectangle((h_lim[0], s_lim[0]), h_lim[1] - h_lim[0],
                                 s_lim[1] - s_lim[0], fill=False, ec="0.3", lw=0.8))
    overview.set_xlabel("horizontal speed (m/s)")
    overview.set_title("from the origin (box: left view)", fontsize="small", color="0.35")
    overview.grid(True, alpha=0.3)
    fig.suptitle(f"Speed polar (still air)\n{caption}", fontsize="medium")
    return fig


def _panel_grid(
    x: Array, xlabel: str,
    panels: Sequence[tuple[str, Sequence[tuple[str, Array]]]],
    title: str, log_panels: Sequence[int] = (),
) -> Figure:
    fig = new_figure((9.0, 6.4))
    axes = fig.subplots(2, 2, sharex=True).ravel()
    for k, (ax, (ylabel, curves)) in enumerate(zip(axes, panels, strict=True)):
        for label, y in curves:
            ax.plot(x, y, "o-", lw=1.4, ms=3.5, label=label)
        if len(curves) > 1:
            ax.legend(fontsize="small")
        ax.set_ylabel(ylabel)
        style(ax)
        if k in log_panels:  # plain numbers at 1, 2, 5 times powers of ten
            ax.set_yscale("log")
            ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
            ax.yaxis.set_major_formatter(ScalarFormatter())
            ax.yaxis.set_minor_formatter(NullFormatter())
    for ax in axes[2:]:
        ax.set_xlabel(xlabel)
    fig.suptitle(title, fontsize="medium")
    return fig


def plot_polar(
    polar: GlidePolar,
    turns: TurnPerformance | None,
    out_dir: str | Path,
    prefix: str = "",
) -> list[Path]:
    """Write the glide polar and the steady-turn envelope as PNG files.

    Parameters
    ----------
    polar : GlidePolar
        Straight glides over symmetric brake, from :func:`~mpc_parafoil.polar.glide_polar`.
    turns : TurnPerformance or None
        Steady turns over asymmetric brake, from
        :func:`~mpc_parafoil.polar.turn_performance`, of the same vehicle and formulation;
        ``None`` when the formulation has none (``seed6``), which skips the turn figure.
    out_dir : str or Path
        Folder to write into; created if missing.
    prefix : str
        Put before every file name (no path separators).

    Returns
    -------
    list of Path
        The files written, in the order of :data:`POLAR_FIGURE_NAMES`: ``polar_speed.png``
        (sink rate against horizontal speed with lines of constant glide ratio through the
        origin, points labelled with ``delta_s``; the turns' points overlaid),
        ``polar_brake.png`` (glide ratio; airspeed, horizontal speed and sink rate in m/s;
        pitch and angle of attack in deg, against ``delta_s``) and, with ``turns``,
        ``turn_performance.png`` (turn rate in deg/s, bank in deg, radius in m on a log scale,
        sideslip in deg, against ``delta_a``).

    Raises
    ------
    PlotError
        If ``polar`` is not a :class:`~mpc_parafoil.polar.GlidePolar`, ``turns`` is neither
        ``None`` nor a :class:`~mpc_parafoil.polar.TurnPerformance` of the same model,
        ``out_dir`` is an existing file or ``prefix`` contains a path separator.
    """
    if not isinstance(polar, GlidePolar):
        raise PlotError(f"polar: expected a GlidePolar, got {type(polar).__name__}")
    if turns is not None:
        if not isinstance(turns, TurnPerformance):
            raise PlotError(f"turns: expected a TurnPerformance or None, "
                            f"got {type(turns).__name__}")
        if (turns.vehicle, turns.formulation) != (polar.vehicle, polar.formulation):
            raise PlotError(f"turns: expected turns of {polar.vehicle} ({polar.formulation}) "
                            f"as the polar, got {turns.vehicle} ({turns.formulation})")
    folder = check_folder(out_dir, prefix)
    caption = f"{polar.vehicle}, {polar.formulation}"
    meta: dict[str, object] = {"vehicle": polar.vehicle, "formulation": polar.formulation,
                               "delta_s": polar.delta_s.tolist()}
    figures = [
        _speed_polar_figure(polar, turns, caption),
        _panel_grid(polar.delta_s, r"symmetric brake $\delta_s$", (
            ("glide ratio", (("", polar.glide_ratio),)),
            ("speed (m/s)", (("airspeed", polar.airspeed),
                             ("horizontal", polar.horizontal_speed),
                             ("sink", polar.sink_rate))),
            (r"pitch $\theta$ (deg)", (("", np.rad2deg(polar.theta)),)),
            (r"angle of attack $\alpha$ (deg)", (("", np.rad2deg(polar.alpha)),)),
        ), f"Straight glides against symmetric brake\n{caption}"),
    ]
    if turns is not None:
        radius = np.where(np.isfinite(turns.turn_radius), turns.turn_radius, np.nan)
        figures.append(_panel_grid(turns.delta_a, r"asymmetric brake $\delta_a$ (+ turns right)", (
            ("turn rate (deg/s)", (("", np.rad2deg(turns.turn_rate)),)),
            (r"bank $\phi$ (deg)", (("", np.rad2deg(turns.bank)),)),
            ("turn radius (m)", (("", radius),)),
            (r"sideslip $\beta$ (deg)", (("", np.rad2deg(turns.sideslip)),)),
        ), f"Steady turns at $\\delta_s$ = {turns.delta_s:g}\n{caption}", log_panels=(2,)))
        meta["turn_delta_s"] = turns.delta_s
        meta["delta_a"] = turns.delta_a.tolist()
    return [save_png(fig, folder / f"{prefix}{stem}.png", meta)
            for fig, stem in zip(figures, POLAR_FIGURE_NAMES, strict=False)]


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


# ---------------------------------------------------------------------------- planned paths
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
