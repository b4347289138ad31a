"""Headless figures of the performance tables of :mod:`mpc_parafoil.analysis.polar`: the speed
polar, the glides against symmetric brake and the steady turns against asymmetric brake.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from mpc_parafoil.analysis.polar import GlidePolar, TurnPerformance
from mpc_parafoil.plots.common import (
    PlotError,
    check_folder,
    log_scale,
    new_figure,
    save_png,
    style,
)

__all__ = ["POLAR_FIGURE_NAMES", "plot_polar"]

Array = npt.NDArray[np.float64]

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
            log_scale(ax)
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
        Straight glides over symmetric brake, from :func:`~mpc_parafoil.analysis.polar.glide_polar`.
    turns : TurnPerformance or None
        Steady turns over asymmetric brake, from
        :func:`~mpc_parafoil.analysis.polar.turn_performance`, of the same vehicle and formulation;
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
        If ``polar`` is not a :class:`~mpc_parafoil.analysis.polar.GlidePolar`, ``turns`` is neither
        ``None`` nor a :class:`~mpc_parafoil.analysis.polar.TurnPerformance` of the same model,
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
