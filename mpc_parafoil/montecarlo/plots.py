"""Headless figures of a study (Agg canvas, no pyplot), written to its output folder.

``drops`` studies: ``miss_scatter.png`` (window-frame crossing points against the 1 m x 1 m
window; touchdowns around a ground target), ``cep_hit_rate.png`` (CEP50 and CEP90 with bootstrap
intervals and the window hit rate with Wilson intervals, per controller and cell),
``control_effort.png`` (mean ``|delta_a|`` and brake rate per drop), ``solve_time.png``
(distribution of the per-drop mean and worst solve times) and, for a tuning study with a
``[choose]`` table, ``pareto.png`` (error against compute time, Pareto front, chosen point).
``simulate`` studies: for each case the overlays of :func:`~mpc_parafoil.plots.plot_comparison`
(the seed's figures 4.10-4.15 layout) and ``<case>_inputs.png`` (the seed's input figures).
Every PNG carries the study name and the command line in its ``Description`` field.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

from mpc_parafoil.montecarlo.schema import Study

__all__ = ["STUDY_FIGURES", "plot_study"]

STUDY_FIGURES: tuple[str, ...] = ("miss_scatter", "cep_hit_rate", "control_effort",
                                  "solve_time", "pareto")
"""Stems of the figures of a ``drops`` study (``pareto`` only with ``[choose]``)."""

_DPI = 120
_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def _save(fig: Figure, path: Path, study: Study, summary: dict[str, Any]) -> Path:
    FigureCanvasAgg(fig)
    meta = {"study": study.name, "command": summary.get("command", ""),
            "fingerprint": study.fingerprint()}
    fig.savefig(path, dpi=_DPI, metadata={"Description": json.dumps(meta)})
    return path


def _colour(study: Study, label: str) -> str:
    return _COLOURS[study.labels.index(label) % len(_COLOURS)]


def _num(row: dict[str, Any], key: str) -> float:
    v = row.get(key)
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else math.nan


def _cell_label(values: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                     for k, v in values.items()) or "all"


def _short_label(values: dict[str, Any]) -> str:
    return "/".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values.values())


def _scatter_limit(points: list[float]) -> float:
    finite = np.abs(np.asarray([p for p in points if math.isfinite(p)]))
    if finite.size == 0:
        return 2.0
    return float(max(1.5, 1.2 * np.quantile(finite, 0.9)))


def _window_panel(ax: Axes, study: Study, rows: list[dict[str, Any]]) -> None:
    lim = _scatter_limit([_num(r, k) for r in rows
                          for k in ("window_lateral_error_m", "window_vertical_error_m")])
    ax.add_patch(Rectangle((-0.5, -0.5), 1.0, 1.0, fill=False, lw=2.0, ec="k",
                           label="window 1 m x 1 m"))
    for label in study.labels:
        mine = [r for r in rows if r["controller"] == label]
        x = np.array([_num(r, "window_lateral_error_m") for r in mine])
        y = np.array([_num(r, "window_vertical_error_m") for r in mine])
        hit = np.array([bool(r.get("through_window")) for r in mine], dtype=bool)
        outside = int(np.sum((np.abs(x) > lim) | (np.abs(y) > lim)))
        c = _colour(study, label)
        ax.scatter(np.clip(x[hit], -lim, lim), np.clip(y[hit], -lim, lim), s=14, color=c,
                   label=f"{label}: {int(hit.sum())}/{len(mine)} through"
                         + (f", {outside} off scale" if outside else ""))
        ax.scatter(np.clip(x[~hit], -lim, lim), np.clip(y[~hit], -lim, lim), s=14,
                   facecolors="none", edgecolors=c)
    ax.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal",
           xlabel="lateral error, right of the approach (m)", ylabel="vertical error (m)",
           title="window: facade-plane crossings (hollow: missed)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")


def _ground_panel(ax: Axes, study: Study, rows: list[dict[str, Any]]) -> None:
    lim = _scatter_limit([_num(r, k) for r in rows for k in ("ground_cross_m", "ground_along_m")])
    for radius in (1.0, 5.0, 10.0):
        if radius < lim:
            ax.add_patch(Circle((0, 0), radius, fill=False, ls=":", ec="0.4"))
    for label in study.labels:
        mine = [r for r in rows if r["controller"] == label]
        x = np.clip([_num(r, "ground_cross_m") for r in mine], -lim, lim)
        y = np.clip([_num(r, "ground_along_m") for r in mine], -lim, lim)
        ax.scatter(x, y, s=14, color=_colour(study, label), label=f"{label} ({len(mine)})")
    ax.plot([0], [0], "k+", ms=12)
    ax.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal",
           xlabel="cross-track, right of the approach (m)", ylabel="along-track, beyond (m)",
           title="ground: touchdowns (rings 1, 5, 10 m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")


def _miss_scatter(study: Study, rows: list[dict[str, Any]]) -> Figure:
    ok = [r for r in rows if r.get("status") == "ok"]
    window = [r for r in ok if r.get("target") == "window"]
    ground = [r for r in ok if r.get("target") == "ground"]
    panels = [p for p in ((_window_panel, window), (_ground_panel, ground)) if p[1]] or \
        [(_window_panel, window)]
    fig = Figure(figsize=(6.0 * len(panels), 6.0))
    for k, (draw, subset) in enumerate(panels):
        draw(fig.add_subplot(1, len(panels), k + 1), study, subset)
    fig.suptitle(f"{study.name}: miss scatter ({len(ok)} drops flown)")
    return fig


def _per_cell(study: Study, summary: dict[str, Any]) -> Figure:
    cells = summary["cells"]
    n_cells = study.n_cells
    width = 0.8 / max(1, len(study.labels))
    fig = Figure(figsize=(max(7.0, 0.9 * n_cells * len(study.labels) + 2), 7.0))
    ax_cep, ax_hit = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
    for j, label in enumerate(study.labels):
        mine = [c for c in cells if c["controller"] == label]
        x = np.arange(n_cells) + (j - (len(study.labels) - 1) / 2) * width
        c = _colour(study, label)
        for key, marker in (("cep50", "o"), ("cep90", "^")):
            y = np.array([m[f"{key}_m"] for m in mine], float)
            lo = np.array([m[f"{key}_ci95"][0] for m in mine], float)
            hi = np.array([m[f"{key}_ci95"][1] for m in mine], float)
            ax_cep.errorbar(x, y, yerr=[np.maximum(y - lo, 0), np.maximum(hi - y, 0)],
                            fmt=marker, color=c, capsize=3, label=f"{label} {key.upper()}")
        p = np.array([m["hit_rate"] for m in mine], float)
        lo = np.array([m["hit_rate_ci95"][0] for m in mine], float)
        hi = np.array([m["hit_rate_ci95"][1] for m in mine], float)
        ax_hit.bar(x, np.nan_to_num(p), width=width, color=c, alpha=0.7, label=label)
        ax_hit.errorbar(x, p, yerr=[np.maximum(p - lo, 0), np.maximum(hi - p, 0)], fmt="none",
                        ecolor="k", capsize=3)
    names = [_cell_label(cells[k * len(study.labels)]["values"]) for k in range(n_cells)]
    for ax in (ax_cep, ax_hit):
        ax.set_xticks(np.arange(n_cells), names, rotation=20, ha="right", fontsize=7)
        ax.grid(alpha=0.3, axis="y")
    ax_cep.set(ylabel="miss distance (m)", yscale="log",
               title="CEP50 and CEP90 (95 % bootstrap intervals)")
    ax_cep.legend(fontsize=7, ncol=2)
    ax_hit.set(ylabel="window hit rate", ylim=(0, 1.05),
               title="through the window (95 % Wilson intervals)")
    ax_hit.legend(fontsize=7)
    fig.suptitle(study.name)
    fig.tight_layout()
    return fig


def _effort(study: Study, rows: list[dict[str, Any]]) -> Figure:
    ok = [r for r in rows if r.get("status") == "ok"]
    fig = Figure(figsize=(8.0, 6.0))
    for k, (key, what) in enumerate((("effort_da", "mean |delta_a| per drop"),
                                     ("effort_rate", "RMS brake rate per drop (1/s)"))):
        ax = fig.add_subplot(2, 1, k + 1)
        data = [[_num(r, key) for r in ok if r["controller"] == label] for label in study.labels]
        data = [[v for v in d if math.isfinite(v)] or [math.nan] for d in data]
        parts = ax.boxplot(data, patch_artist=True)
        ax.set_xticks(np.arange(1, len(study.labels) + 1), list(study.labels))
        for patch, label in zip(parts["boxes"], study.labels, strict=True):
            patch.set_facecolor(_colour(study, label))
            patch.set_alpha(0.5)
        ax.set(ylabel=what)
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle(f"{study.name}: control effort")
    fig.tight_layout()
    return fig


def _solve_time(study: Study, rows: list[dict[str, Any]]) -> Figure:
    ok = [r for r in rows if r.get("status") == "ok"]
    fig = Figure(figsize=(8.0, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    values = [_num(r, k) for r in ok for k in ("mean_solve_time_ms", "max_solve_time_ms")]
    finite = [v for v in values if math.isfinite(v) and v > 0]
    if finite:
        bins = np.geomspace(min(finite) * 0.9, max(finite) * 1.1, 40).tolist()
        for label in study.labels:
            c = _colour(study, label)
            mean = [_num(r, "mean_solve_time_ms") for r in ok if r["controller"] == label]
            worst = [_num(r, "max_solve_time_ms") for r in ok if r["controller"] == label]
            ax.hist([v for v in mean if v > 0], bins=bins, color=c, alpha=0.5,
                    label=f"{label}: mean per drop")
            ax.hist([v for v in worst if v > 0], bins=bins, color=c, histtype="step", lw=1.5,
                    label=f"{label}: worst per drop")
        ax.set_xscale("log")
    ax.set(xlabel="controller wall time per step (ms)", ylabel="drops",
           title=f"{study.name}: solve-time distribution (wall clock, this machine)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig


METRIC_LABELS: dict[str, str] = {
    "cep50_m": "CEP50 (m)", "cep90_m": "CEP90 (m)", "mean_miss_m": "mean miss distance (m)",
    "cross_track_rms_m": "cross-track error, RMS (m)", "mean_solve_time_ms":
    "mean solve time per step (ms)",
}
"""Axis labels of the summary metrics (``[choose] metric`` and the solve time)."""

_LABEL_OFFSETS = ((4, 3, "left", "bottom"), (4, -3, "left", "top"),
                  (-4, 3, "right", "bottom"), (-4, -3, "right", "top"))


def _place_labels(fig: Figure, ax: Axes, points: list[tuple[float, float, str, str]]) -> None:
    """Label points in the given order, each at the first of four offsets where it overlaps no
    label placed before it and no marker; a label that fits nowhere is left out (the cell is
    in ``report.md``)."""
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw_without_rendering()
    marks = [ax.transData.transform((x, y)) for x, y, _, _ in points]
    taken: list[Any] = []
    for x, y, text, colour in points:
        for dx, dy, ha, va in _LABEL_OFFSETS:
            label = ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points",
                                fontsize=6.5, color=colour, ha=ha, va=va)
            box = label.get_window_extent(renderer).expanded(1.12, 1.25)
            inside = ax.get_window_extent(renderer)
            clear = (all(not box.overlaps(t) for t in taken)
                     and not any(box.contains(mx, my) for mx, my in marks)
                     and inside.contains(box.x0, box.y0) and inside.contains(box.x1, box.y1))
            if clear:
                taken.append(box)
                break
            label.remove()


def _pareto(study: Study, summary: dict[str, Any]) -> Figure:
    choice = summary["choice"]
    metric = choice["metric"]
    cells = summary["cells"]
    front = {(p["cell"], p["controller"]) for p in choice["pareto"]}
    fig = Figure(figsize=(8.0, 6.4), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    x = np.array([c["mean_solve_time_ms"] for c in cells], float)
    y = np.array([c[metric] for c in cells], float)
    ax.scatter(x, y, s=18, color="0.6", label="cells (labels: values of the grid axes)",
               zorder=2)
    on_front = sorted((c for c in cells if (c["cell"], c["controller"]) in front),
                      key=lambda c: c["mean_solve_time_ms"])
    ax.plot([c["mean_solve_time_ms"] for c in on_front], [c[metric] for c in on_front], "-o",
            color="#1f77b4", ms=5, label="Pareto front", zorder=3)
    chosen = choice["chosen"]
    if chosen is not None:
        ax.plot([chosen["mean_solve_time_ms"]], [chosen[metric]], "*", color="#d62728", ms=18,
                label=f"chosen: {_cell_label(chosen['values'])}", zorder=4)
    limit = choice["max_mean_solve_time_ms"]
    if limit is not None:
        ax.axvline(limit, color="#d62728", ls=":", label=f"budget {limit:g} ms")
    axes = " / ".join(k.split(".")[-1] for k in (cells[0]["values"] if cells else {}))
    ax.set(xscale="log", xlabel=METRIC_LABELS["mean_solve_time_ms"],
           ylabel=METRIC_LABELS.get(metric, metric),
           title=f"{study.name}: {METRIC_LABELS.get(metric, metric)} against compute time")
    ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.grid(alpha=0.3)
    # the legend under the axes, never over a point
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncols=2,
               fontsize=7, title=f"labels: {axes}", title_fontsize=7)
    # the front first, so that its labels win the space; the chosen cell first of all
    def rank(c: dict[str, Any]) -> int:
        key = (c["cell"], c["controller"])
        return 0 if chosen is not None and key == (chosen["cell"], chosen["controller"]) \
            else 1 if key in front else 2

    ordered = sorted((c for c, xi, yi in zip(cells, x, y, strict=True)
                      if math.isfinite(xi) and math.isfinite(yi)), key=rank)
    _place_labels(fig, ax, [(c["mean_solve_time_ms"], c[metric], _short_label(c["values"]),
                             "#1f77b4" if rank(c) < 2 else "0.35") for c in ordered])
    return fig


def _inputs_figure(case: Any, traj: Any) -> Figure:
    fig = Figure(figsize=(8.0, 4.0))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(traj.t, traj.u[:, 0], label="symmetric brake $\\delta_s$")
    ax.plot(traj.t, traj.u[:, 1], "--", label="asymmetric brake $\\delta_a$")
    seed = f" (seed fig. {case.figures[0]})" if case.figures else ""
    ax.set(xlabel="time (s)", ylabel="deflection (normalised)", ylim=(-1.05, 1.05),
           title=f"{case.name}: control input{seed}")
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def _simulate_figures(study: Study, summary: dict[str, Any], out: Path) -> list[Path]:
    from mpc_parafoil.montecarlo.tasks import fly_simulate, study_tasks
    from mpc_parafoil.plots import plot_comparison

    written: list[Path] = []
    tasks = study_tasks(study)
    for cell, case in enumerate(study.cases):
        trajs = {}
        for task in (t for t in tasks if t.cell == cell):
            trajs[f"{task.label} ({dict(task.simulate)['vehicle']})"] = fly_simulate(task)[1]
        first = next(iter(trajs.values()))
        written.append(_save(_inputs_figure(case, first), out / f"{case.name}_inputs.png",
                             study, summary))
        written += plot_comparison(trajs, out, prefix=f"{case.name}_")
    return written


def plot_study(study: Study, rows: Sequence[dict[str, Any]], summary: dict[str, Any],
               out: str | Path) -> list[Path]:
    """Write the figures of a study.

    Parameters
    ----------
    study : Study
    rows : sequence of dict
        One per drop.
    summary : dict
        From :func:`~mpc_parafoil.montecarlo.summary.summarize` (with ``command``).
    out : str or Path
        Existing output folder.

    Returns
    -------
    list of Path
        The files written (module docstring).
    """
    folder = Path(out)
    if study.kind == "simulate":
        return _simulate_figures(study, summary, folder)
    rows = list(rows)
    written = [
        _save(_miss_scatter(study, rows), folder / "miss_scatter.png", study, summary),
        _save(_per_cell(study, summary), folder / "cep_hit_rate.png", study, summary),
        _save(_effort(study, rows), folder / "control_effort.png", study, summary),
        _save(_solve_time(study, rows), folder / "solve_time.png", study, summary),
    ]
    if summary.get("choice"):
        written.append(_save(_pareto(study, summary), folder / "pareto.png", study, summary))
    return written
