"""What every figure module of :mod:`mpc_parafoil.plots` shares: :class:`PlotError`, the
resolution, a headless figure, the axes style (and its log scale with plain numbers), the
output-folder check and PNG writing with the figure's description in its metadata.
"""

from __future__ import annotations

import json
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

from mpc_parafoil.errors import MpcParafoilError

__all__ = ["DPI", "PlotError", "check_folder", "log_scale", "new_figure", "save_png", "style"]

DPI = 120
"""Resolution of every written figure, dots per inch."""


class PlotError(MpcParafoilError, ValueError):
    """A figure request is malformed (no trajectories, bad folder or file prefix)."""


def check_folder(out_dir: str | Path, prefix: str) -> Path:
    """Validate a file prefix and create the output folder."""
    if "/" in prefix or "\\" in prefix or prefix in (".", ".."):
        raise PlotError(f"prefix: expected a file-name fragment without path separators, "
                        f"got {prefix!r}")
    folder = Path(out_dir)
    if folder.exists() and not folder.is_dir():
        raise PlotError(f"out_dir: expected a folder, got the existing file {str(folder)!r}")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def new_figure(size: tuple[float, float]) -> Figure:
    """A constrained-layout figure of ``size`` inches on the Agg canvas (no pyplot)."""
    fig = Figure(figsize=size, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def style(ax: Axes) -> None:
    """The package's grid and ticks on ``ax``."""
    ax.grid(True, which="major", alpha=0.4)
    ax.minorticks_on()
    ax.grid(True, which="minor", alpha=0.12)
    ax.margins(x=0.0)


def save_png(fig: Figure, path: Path, description: dict[str, object]) -> Path:
    """Write a figure as PNG with ``description`` as JSON in its ``Description`` field."""
    fig.savefig(path, dpi=DPI, metadata={"Description": json.dumps(description, default=str),
                                         "Software": "mpc_parafoil"})
    return path


def log_scale(ax: Axes) -> None:
    """A logarithmic y axis labelled with plain numbers at 1, 2 and 5 times powers of ten."""
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
