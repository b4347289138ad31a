"""Figures of an identification: measured channels against the model, headless (Agg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

from mpc_parafoil.identification.logfile import FlightLogData
from mpc_parafoil.identification.parametric import CHANNELS

__all__ = ["plot_fit"]

_SHOW = (("pN", "m", 1.0), ("pE", "m", 1.0), ("pU", "m", 1.0), ("vU", "m/s", 1.0),
         ("psi", "deg", 180 / np.pi), ("r", "deg/s", 180 / np.pi))


def plot_fit(log: FlightLogData, model_y: npt.NDArray[np.float64], path: Path,
             title: str) -> Path:
    """Measured (dots) against model (line) for position, sink, heading and yaw rate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(_SHOW), 1, figsize=(8, 11), sharex=True)
    for ax, (name, unit, k) in zip(axes, _SHOW, strict=True):
        j = CHANNELS.index(name)
        meas, mod = log.y[:, j] * k, model_y[:, j] * k
        if name == "psi":
            ok = np.isfinite(meas)
            wrapped = np.full_like(meas, np.nan)
            wrapped[ok] = np.unwrap(meas[ok] / k) * k
            meas, mod = wrapped, np.unwrap(model_y[:, j]) * k
        ax.plot(log.t, meas, ".", ms=1.5, color="0.5", label="measured")
        ax.plot(log.t, mod, "-", lw=1.0, color="C0", label="model")
        ax.set_ylabel(f"{name} ({unit})")
    axes[0].legend(loc="best", fontsize=8)
    axes[0].set_title(title, fontsize=9)
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
