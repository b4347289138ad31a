"""Open-loop inputs of a simulation: :class:`ControlSchedule` and the accepted forms of controls.

Controls may be a constant ``(delta_s, delta_a)``, a :class:`ControlSchedule` (piecewise
constant in time) or a callback ``u(t, x) -> (2,)``; :func:`control_function` turns any of them
into ``u(t, x)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import SimulationError
from mpc_parafoil.model.base import ParafoilModel

__all__ = ["ControlSchedule", "ControlsLike", "control_function"]

Array = npt.NDArray[np.float64]
ControlsLike = Any  # (2,) | ControlSchedule | Callable[[float, Array], ArrayLike]


@dataclass(frozen=True)
class ControlSchedule:
    """Piecewise-constant inputs: ``values[i]`` applies from ``times[i]`` until ``times[i+1]``.

    Attributes
    ----------
    times : (K,) array
        Strictly increasing switch times, s; ``times[0]`` must be 0.
    values : (K, 2) array
        ``[delta_s, delta_a]`` from each switch time on.
    """

    times: Array
    values: Array

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float).ravel()
        v = np.asarray(self.values, dtype=float).reshape(-1, 2) if np.size(self.values) else None
        if t.size == 0 or v is None or v.shape[0] != t.size:
            raise SimulationError(
                f"ControlSchedule: expected K times and K x 2 values, got {t.size} times and "
                f"values of shape {np.shape(self.values)}"
            )
        if t[0] != 0.0 or np.any(np.diff(t) <= 0.0):
            raise SimulationError(
                f"ControlSchedule.times: expected strictly increasing from 0 s, got {t.tolist()}"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise SimulationError("ControlSchedule: expected finite times and values")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "values", v)

    @classmethod
    def steps(cls, *segments: tuple[float, float, float]) -> ControlSchedule:
        """Build from ``(t_start, delta_s, delta_a)`` triples (zero input before the first)."""
        times = [0.0]
        values = [[0.0, 0.0]]
        for t0, ds, da in sorted(segments):
            if t0 == 0.0:
                values[0] = [ds, da]
            else:
                times.append(float(t0))
                values.append([ds, da])
        return cls(np.array(times), np.array(values))

    def __call__(self, t: float | Array) -> Array:
        idx = np.searchsorted(self.times, np.asarray(t, dtype=float) + 1e-12, side="right") - 1
        return self.values[np.clip(idx, 0, len(self.times) - 1)]


def control_function(
    controls: ControlsLike, model: ParafoilModel
) -> tuple[Callable[[float, Array], Array], ControlSchedule | None]:
    """Any accepted form of controls as ``u(t, x) -> (2,)``, plus the schedule when the controls
    depend on time only.

    Parameters
    ----------
    controls : (2,) array, ControlSchedule or callable
        Constant ``(delta_s, delta_a)``, a schedule in time, or ``u(t, x) -> (2,)``.
    model : ParafoilModel
        The plant (its input count and box).

    Returns
    -------
    (callable, ControlSchedule or None)
        ``u(t, x)`` and the schedule (``None`` for a callback).

    Raises
    ------
    SimulationError
        If constant or scheduled inputs have the wrong size or leave the input box.
    """
    if isinstance(controls, ControlSchedule):
        sched = controls
    elif callable(controls):
        return (lambda t, x: np.asarray(controls(t, x), dtype=float).ravel()), None
    else:
        u = np.asarray(controls, dtype=float).ravel()
        if u.size != model.nu:
            raise SimulationError(f"controls: expected {model.nu} values (delta_s, delta_a), "
                                  f"got {u.size}")
        sched = ControlSchedule(np.array([0.0]), u.reshape(1, -1))
    lo, hi = model.input_lower, model.input_upper
    if np.any(sched.values < lo - 1e-12) or np.any(sched.values > hi + 1e-12):
        raise SimulationError(
            f"controls: expected delta_s in [{lo[0]}, {hi[0]}] and delta_a in [{lo[1]}, {hi[1]}], "
            f"got {sched.values.tolist()}"
        )
    return (lambda t, x: sched(t)), sched
