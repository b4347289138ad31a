"""Every figure, headless (Agg): open-loop runs (:mod:`.open_loop`), polars (:mod:`.polar`),
plans (:mod:`.plan`), guided drops (:mod:`.flight`), with the helpers they share
(:mod:`.common`).

The names are imported on first use, so that importing the package costs no Matplotlib.
"""

from __future__ import annotations

from mpc_parafoil._lazy import exports

_HOMES = {
    **{n: "mpc_parafoil.plots.open_loop" for n in (
        "FIGURE_NAMES", "plot_comparison", "plot_trajectory", "plot_wind")},
    **{n: "mpc_parafoil.plots.polar" for n in ("POLAR_FIGURE_NAMES", "plot_polar")},
    **{n: "mpc_parafoil.plots.plan" for n in ("PLAN_FIGURE_NAMES", "plot_plan")},
    **{n: "mpc_parafoil.plots.flight" for n in ("DROP_FIGURE_NAMES", "ZOOM_M", "plot_drop")},
    "PlotError": "mpc_parafoil.plots.common",
}
__all__ = sorted(_HOMES)
__getattr__ = exports(__name__, _HOMES)
