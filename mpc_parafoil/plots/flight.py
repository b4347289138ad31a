"""Headless figures of closed-loop drops: one or several autopilots flown to the same target.

:func:`plot_drop` overlays the :class:`~mpc_parafoil.flight.loop.FlightLog` of each autopilot (one
colour per autopilot, the same in every figure) and writes six PNG files: the drop in 3-D, the
drop from above with the target in close-up (for a window, a front view of the facade plane
with each crossing point against the window rectangle, above a plan view of the last 30 m),
the heading and the path errors, the brake deflections, the wind, and the solver's effort.

Window offsets follow :meth:`~mpc_parafoil.guidance.planner.WindowTarget.crossing`: lateral
positive to the right seen from outside looking in, vertical positive up, both from the window
centre, where the flown path first crosses the facade plane from outside.

The figures are drawn as those of :mod:`mpc_parafoil.plots` (Agg canvas, no pyplot, constrained
layout, 120 dpi) and carry each log's ``meta``, end and target in their PNG ``Description``.
What they share is in :mod:`.drop_scene`; the maps are drawn by :mod:`.drop_maps`, the time
histories by :mod:`.drop_histories`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mpc_parafoil.flight.flightlog import FlightLog
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.planner import GroundTarget, WindowTarget
from mpc_parafoil.model import STATE_NAMES
from mpc_parafoil.plots.common import PlotError, check_folder, save_png
from mpc_parafoil.plots.drop_histories import drop_controls, drop_heading, drop_solver, drop_wind
from mpc_parafoil.plots.drop_maps import drop_3d, drop_top
from mpc_parafoil.plots.drop_scene import ZOOM_M, Scene

__all__ = ["DROP_FIGURE_NAMES", "ZOOM_M", "plot_drop"]

DROP_FIGURE_NAMES: tuple[str, ...] = (
    "drop_3d", "drop_top", "drop_heading", "drop_controls", "drop_wind", "drop_solver",
)
"""File stems (without prefix and ``.png``) written by :func:`plot_drop`, in order."""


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
        if len(log.t) < 2 or log.x.shape != (len(log.t), len(STATE_NAMES)):
            raise PlotError(f"log {label!r}: expected at least 2 plant samples of "
                            f"{len(STATE_NAMES)} states, got x of shape {log.x.shape}")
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
        Flights from :func:`~mpc_parafoil.flight.loop.fly`, overlaid; the keys are the legend labels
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
    scene = Scene(dict(logs), target, path)
    meta: dict[str, object] = {
        "logs": {label: {"end": log.end, **log.meta} for label, log in scene.logs.items()},
        "target": target.to_dict() if target is not None else None,
        "path_waypoints": len(path.waypoints) if path is not None else 0,
    }
    makers = (drop_3d, drop_top, drop_heading, drop_controls, drop_wind, drop_solver)
    return [save_png(make(scene), folder / f"{prefix}{stem}.png", meta)
            for make, stem in zip(makers, DROP_FIGURE_NAMES, strict=True)]
