"""Glide-slope hold: a PI loop on the altitude error to the path, driving the symmetric brake.

Being above the planned path means the glide is too flat: more brake steepens it (above the
best-glide brake, glide ratio falls with brake, see the glide polar). The law is

.. math::
    \\delta_s = \\delta_{s0} + k_p e + k_i \\int e\\,dt, \\qquad e = h - h_{path}(\\text{along})

with conditional integration (the integrator stops while the output is saturated in the
direction the error pushes it), so the loop does not wind up when the path asks for more than
the brake can give.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpc_parafoil._checks import is_finite, short_repr
from mpc_parafoil.control.base import SolveStatus, StepResult
from mpc_parafoil.errors import SolverError

__all__ = ["GlideSlopeHold", "GlideSlopeSettings"]


@dataclass(frozen=True)
class GlideSlopeSettings:
    """Gains and limits of the glide-slope loop.

    Attributes
    ----------
    kp : float
        Proportional gain, 1/m (brake per metre above the path).
    ki : float
        Integral gain, 1/(m s).
    trim_brake : float
        Brake at zero error (the planner's design brake).
    min_brake, max_brake : float
        Output limits (keep some authority at both ends).
    """

    kp: float = 0.05
    ki: float = 0.004
    trim_brake: float = 0.5
    min_brake: float = 0.0
    max_brake: float = 1.0

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "trim_brake", "min_brake", "max_brake"):
            value = getattr(self, name)
            if not (is_finite(value) and value >= 0.0):
                raise SolverError(f"GlideSlopeSettings.{name}: expected a finite value >= 0, "
                                  f"got {short_repr(value)}")
        if not self.min_brake <= self.trim_brake <= self.max_brake <= 1.0:
            raise SolverError(
                f"GlideSlopeSettings: expected 0 <= min_brake <= trim_brake <= max_brake <= 1, "
                f"got {self.min_brake}, {self.trim_brake}, {self.max_brake}"
            )


class GlideSlopeHold:
    """The PI loop (see the module docstring).

    Parameters
    ----------
    settings : GlideSlopeSettings, optional
        Gains and limits.
    """

    def __init__(self, settings: GlideSlopeSettings | None = None) -> None:
        self.settings = settings or GlideSlopeSettings()
        self.integral = 0.0

    def reset(self) -> None:
        """Clear the integrator."""
        self.integral = 0.0

    def step(self, altitude_error: float, dt: float) -> StepResult:
        """One step: brake command from the altitude error (m, positive above the path).

        Parameters
        ----------
        altitude_error : float
            Vehicle altitude minus path altitude, m.
        dt : float
            Time since the last step, s.
        """
        if not (math.isfinite(altitude_error) and math.isfinite(dt) and dt > 0):
            raise SolverError(f"glide slope step: expected a finite error and dt > 0, got "
                              f"{altitude_error}, {dt}")
        s = self.settings
        raw = s.trim_brake + s.kp * altitude_error + s.ki * (self.integral + altitude_error * dt)
        u = float(np.clip(raw, s.min_brake, s.max_brake))
        pushing_out = (raw > s.max_brake and altitude_error > 0) or \
            (raw < s.min_brake and altitude_error < 0)
        if not pushing_out:
            self.integral += altitude_error * dt
        return StepResult(u=np.array([u]), status=SolveStatus.NOT_AN_OPTIMIZER,
                          plan=np.array([[u]]), info={"saturated": raw != u})
