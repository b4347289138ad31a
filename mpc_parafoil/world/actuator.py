"""Brake actuator model: saturation, rate limit and first-order lag, per input channel.

Each step of length ``dt`` takes the commanded ``[delta_s, delta_a]`` to the deflection the plant
sees:

1. saturation to the input box (``delta_s`` in [0, 1], ``delta_a`` in [-1, 1]);
2. first-order lag towards the saturated command, exact over the step:
   ``step = (target - y) (1 - exp(-dt / tau))`` (``tau = 0``: the whole difference);
3. rate limit: ``|step| <= rate_limit dt``.

Parameters come from the vehicle file's ``[actuator]`` section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import SimulationError
from mpc_parafoil.model import INPUT_LOWER, INPUT_UPPER
from mpc_parafoil.model.vehicle import ActuatorSpec

__all__ = ["Actuator", "ActuatorOutput"]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class ActuatorOutput:
    """What the actuator did in one step.

    Attributes
    ----------
    u : (2,) array
        Deflection applied to the plant over the step.
    saturated : (2,) bool array
        Per channel: the command was outside the input box or the rate limit was active.
    """

    u: Array
    saturated: npt.NDArray[np.bool_]


class Actuator:
    """Stateful actuator of both brake channels.

    Parameters
    ----------
    spec : ActuatorSpec
        Time constant and rate limits (vehicle file ``[actuator]``).
    dt : float
        Step, s.
    u0 : (2,) array
        Initial deflection.
    """

    def __init__(self, spec: ActuatorSpec, dt: float, u0: npt.ArrayLike = (0.0, 0.0)) -> None:
        if not (math.isfinite(dt) and dt > 0.0):
            raise SimulationError(f"actuator dt: expected a positive step in s, got {dt}")
        self.spec = spec
        self.dt = float(dt)
        self._alpha = 1.0 if spec.time_constant == 0.0 else -math.expm1(-dt / spec.time_constant)
        self._max_step = np.array([spec.rate_limit_ds, spec.rate_limit_da]) * dt
        self.reset(u0)

    def reset(self, u0: npt.ArrayLike = (0.0, 0.0)) -> None:
        """Set the deflection (clipped to the input box).

        Parameters
        ----------
        u0 : (2,) array
            Deflection ``[delta_s, delta_a]``.
        """
        u = np.asarray(u0, dtype=float).ravel()
        if u.size != 2 or not np.all(np.isfinite(u)):
            raise SimulationError(f"actuator u0: expected 2 finite values, got {u.tolist()}")
        self.u = np.clip(u, INPUT_LOWER, INPUT_UPPER)

    def step(self, command: npt.ArrayLike) -> ActuatorOutput:
        """Advance one step towards ``command`` and return the deflection over the step.

        Parameters
        ----------
        command : (2,) array
            Commanded ``[delta_s, delta_a]`` (may lie outside the box: it is saturated).
        """
        c = np.asarray(command, dtype=float).ravel()
        if c.size != 2 or not np.all(np.isfinite(c)):
            raise SimulationError(f"actuator command: expected 2 finite values, got {c.tolist()}")
        target = np.clip(c, INPUT_LOWER, INPUT_UPPER)
        want = (target - self.u) * self._alpha
        move = np.clip(want, -self._max_step, self._max_step)
        saturated = (target != c) | (np.abs(want) > self._max_step)
        self.u = self.u + move
        return ActuatorOutput(u=self.u.copy(), saturated=saturated)
