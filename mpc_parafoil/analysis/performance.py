"""What a model can fly, computed once per model: trims, polars, turns, RK4 step limit, stall.

:func:`performance` returns the model's :class:`Performance`, made on the first call and kept
on the model itself (``ParafoilModel.memo``): the drop, the autopilots, the controllers and the
simulator of one model share one set of trims instead of each re-deriving its own. Every item
is computed on first use, by the same functions with the same arguments as before
(:func:`~mpc_parafoil.analysis.trim.trim`, :func:`~mpc_parafoil.analysis.polar.glide_polar`,
:func:`~mpc_parafoil.analysis.polar.turn_performance`,
:func:`~mpc_parafoil.analysis.stiffness.rk4_step_limit`), so the numbers are theirs. The glide
envelope of the planner is built from :attr:`polar` and :attr:`turns` one layer up
(:class:`~mpc_parafoil.guidance.envelope.GlideEnvelope`).

The cached results are shared: treat their arrays as read-only.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import cached_property

import numpy as np
import numpy.typing as npt

from mpc_parafoil.analysis.polar import GlidePolar, TurnPerformance, glide_polar, turn_performance
from mpc_parafoil.analysis.stiffness import StepLimit, rk4_step_limit
from mpc_parafoil.analysis.trim import TrimPoint, trim
from mpc_parafoil.errors import TrimError
from mpc_parafoil.model import ParafoilModel

__all__ = ["STALL_FRACTION", "Performance", "performance"]

STALL_FRACTION = 0.5
"""Default stall threshold as a fraction of the airspeed of the trimmed straight glide at full
symmetric brake, the slowest steady flight (the vehicle files give no stall speed)."""


class Performance:
    """The performance of one model, each item computed once, on first use.

    Parameters
    ----------
    model : ParafoilModel
        The model (any formulation).
    """

    def __init__(self, model: ParafoilModel) -> None:
        self.model = model
        self._trims: dict[tuple[float, float], TrimPoint] = {}
        self._polars: dict[tuple[float, ...] | None, GlidePolar] = {}
        self._limits: dict[tuple[tuple[float, float], ...], StepLimit] = {}

    def trim(self, delta_s: float, delta_a: float = 0.0) -> TrimPoint:
        """The steady glide or turn at these brakes (:func:`~mpc_parafoil.analysis.trim.trim`).

        Parameters
        ----------
        delta_s, delta_a : float
            Symmetric and asymmetric brake.
        """
        key = (float(delta_s), float(delta_a))
        if key not in self._trims:
            self._trims[key] = trim(self.model, delta_s, delta_a)
        return self._trims[key]

    def polar(self, brakes: npt.ArrayLike | None = None) -> GlidePolar:
        """The glide polar over ``brakes`` (default:
        :func:`~mpc_parafoil.analysis.polar.glide_polar`'s).

        Parameters
        ----------
        brakes : sequence of float, optional
            Symmetric brakes, strictly increasing.
        """
        key = None if brakes is None else tuple(np.asarray(brakes, dtype=float).tolist())
        if key not in self._polars:
            self._polars[key] = (glide_polar(self.model) if brakes is None
                                 else glide_polar(self.model, brakes))
        return self._polars[key]

    @cached_property
    def turns(self) -> TurnPerformance:
        """Turn performance at zero symmetric brake
        (:func:`~mpc_parafoil.analysis.polar.turn_performance`)."""
        return turn_performance(self.model)

    @cached_property
    def speed_polar(self) -> GlidePolar:
        """The polar at 21 brakes from 0 to 1 (the autopilots' speed table)."""
        return self.polar(np.linspace(0.0, 1.0, 21))

    def step_limit(self, brakes: Iterable[tuple[float, float]]) -> StepLimit:
        """The RK4 stability limit over the trims at ``brakes``
        (:func:`~mpc_parafoil.analysis.stiffness.rk4_step_limit`).

        Parameters
        ----------
        brakes : iterable of (delta_s, delta_a)
            The trims whose modes bound the step.
        """
        key = tuple((float(a), float(b)) for a, b in brakes)
        if key not in self._limits:
            self._limits[key] = rk4_step_limit(self.model, key)
        return self._limits[key]

    @cached_property
    def stall_reference(self) -> tuple[float, str]:
        """``(threshold m/s, how it was set)``: :data:`STALL_FRACTION` times the trimmed glide
        airspeed at full brake (at zero brake when there is no full-brake trim; 0, no stall
        check, when there is neither)."""
        for brake in (1.0, 0.0):
            try:
                v = self.trim(brake, 0.0).airspeed
            except TrimError:
                continue
            return (STALL_FRACTION * v, f"{STALL_FRACTION:g} x the {v:.3f} m/s trimmed glide "
                                        f"at delta_s = {brake:g}")
        return (0.0, "no stall check: no trimmed glide at full or zero brake")

    @property
    def stall_airspeed(self) -> float:
        """The default stall threshold, m/s (see :attr:`stall_reference`)."""
        return self.stall_reference[0]


def performance(model: ParafoilModel) -> Performance:
    """The :class:`Performance` of ``model``, made once and kept on the model.

    Parameters
    ----------
    model : ParafoilModel
        The model.
    """
    perf = model.memo.get("performance")
    if perf is None:
        perf = model.memo["performance"] = Performance(model)
    return perf
