"""Faults applied in the closed loop: :class:`FaultInjector`, the hooks of
:func:`~mpc_parafoil.flight.loop.fly` (plant, actuator, wind, measurements, perfect navigation).

What each fault does, and how the sensor faults act on a perfect navigation's estimate, is in
:mod:`mpc_parafoil.world.faults`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import SimulationError
from mpc_parafoil.model.base import (
    INPUT_LOWER,
    INPUT_NAMES,
    INPUT_UPPER,
    STATE_NAMES,
    ParafoilModel,
)
from mpc_parafoil.world.actuator import Actuator, ActuatorOutput
from mpc_parafoil.world.fault_types import (
    FAULT_KINDS,
    TIME_TOL,
    AHRSBias,
    Fault,
    GPSDropout,
    GPSSpikes,
    Gust,
    SlowActuator,
    StuckActuator,
    WrongMass,
    describe,
)
from mpc_parafoil.world.measurements import Measurement, measurement_model, wrap_angle
from mpc_parafoil.world.navigation import Estimate

__all__ = ["FaultInjector"]

Array = npt.NDArray[np.float64]

_DS, _DA = INPUT_NAMES.index("delta_s"), INPUT_NAMES.index("delta_a")
_POSITION = [STATE_NAMES.index(n) for n in ("pN", "pE", "pU")]  # NEU, m
_HORIZONTAL = _POSITION[:2]
_ATTITUDE = [STATE_NAMES.index(n) for n in ("phi", "theta", "psi")]  # rad


class _StuckActuator:
    """The plant actuator with stuck inputs: the healthy actuator moves as it would without the
    fault (so the free input or the free side's servo does what it would have done), then the
    stuck inputs are overwritten in what the plant gets."""

    def __init__(self, inner: Actuator, stuck: Sequence[StuckActuator]) -> None:
        self.inner = inner
        self.spec = inner.spec
        self.dt = inner.dt
        self.stuck = tuple(stuck)
        self.reset(inner.u)

    @property
    def u(self) -> Array:
        """Deflection ``[delta_s, delta_a]`` the plant has now."""
        return self._applied.copy()

    def reset(self, u0: npt.ArrayLike = (0.0, 0.0)) -> None:
        """Set the deflection, release the stuck inputs and set the step count to zero."""
        self.inner.reset(u0)
        self._applied = self.inner.u.copy()
        self._k = 0
        self._held: dict[int, float] = {}

    def step(self, command: npt.ArrayLike) -> ActuatorOutput:
        """One plant step; step ``k`` starts at ``k dt`` s."""
        t = self._k * self.dt
        self._k += 1
        out = self.inner.step(command)
        u = out.u.copy()
        for j, fault in enumerate(self.stuck):
            if t < fault.t0 - TIME_TOL:
                continue
            if j not in self._held:
                self._held[j] = fault.deflection if fault.deflection is not None \
                    else _channel(self._applied, fault.channel)
            u = _set_channel(u, fault.channel, self._held[j])
        self._applied = np.clip(u, INPUT_LOWER, INPUT_UPPER)
        return ActuatorOutput(u=self._applied.copy(), saturated=out.saturated)


def _channel(u: Array, channel: str) -> float:
    if channel == "delta_s":
        return float(u[_DS])
    if channel == "delta_a":
        return float(u[_DA])
    return float(u[_DS] - 0.5 * u[_DA]) if channel == "left" else float(u[_DS] + 0.5 * u[_DA])


def _set_channel(u: Array, channel: str, value: float) -> Array:
    out = u.copy()
    if channel == "delta_s":
        out[_DS] = value
    elif channel == "delta_a":
        out[_DA] = value
    else:
        left, right = u[_DS] - 0.5 * u[_DA], u[_DS] + 0.5 * u[_DA]
        if channel == "left":
            left = value
        else:
            right = value
        out[_DS], out[_DA] = 0.5 * (left + right), right - left
    return out


class FaultInjector:
    """The faults of one flight, applied by :func:`~mpc_parafoil.flight.loop.fly` at its hooks.

    Parameters
    ----------
    faults : sequence of Fault
        Any number; several of a kind compose (mass and slowness factors multiply, gusts and
        attitude biases add, dropouts and spikes join, stuck inputs apply in order).
    t_max : float
        Longest flight, s (spikes are drawn up to it).

    Raises
    ------
    SimulationError
        If an entry is not a fault.
    SensorError
        If a :class:`GPSSpikes` has no seed.
    """

    def __init__(self, faults: Sequence[Fault], t_max: float) -> None:
        items = tuple(faults)
        for i, fault in enumerate(items):
            if not isinstance(fault, tuple(FAULT_KINDS.values())):
                raise SimulationError(f"faults[{i}]: expected a fault of mpc_parafoil.world.faults "
                                      f"({', '.join(c.__name__ for c in FAULT_KINDS.values())})"
                                      f", got {type(fault).__name__}")
        self.faults = items
        self._stuck = [f for f in items if isinstance(f, StuckActuator)]
        self._slow = [f for f in items if isinstance(f, SlowActuator)]
        self._dropouts = [f for f in items if isinstance(f, GPSDropout)]
        self._biases = [f for f in items if isinstance(f, AHRSBias)]
        self._gusts = [f for f in items if isinstance(f, Gust)]
        self._masses = [f for f in items if isinstance(f, WrongMass)]
        times, offsets = [], []
        for spikes in (f for f in items if isinstance(f, GPSSpikes)):
            t_k, d_k = spikes.spikes(t_max)
            times += [(t, t + spikes.duration) for t in t_k]
            offsets += list(d_k)
        self.spike_windows: list[tuple[float, float]] = times
        """``[t_k, t_k + duration)`` of every spike, s."""
        self.spike_offsets: list[Array] = offsets
        """Position offset of every spike, NEU m."""
        self._fix: tuple[float, Array, Array, Array] | None = None  # t, position, velocity, wind
        self._last: tuple[float, Array, Array, Array] | None = None

    # -------------------------------------------------------------- plant
    def plant(self, model: ParafoilModel) -> ParafoilModel:
        """The plant with every :class:`WrongMass` applied (``model`` itself when none)."""
        factor = math.prod(f.factor for f in self._masses)
        return WrongMass(factor).apply(model) if self._masses else model

    def actuator(self, actuator: Actuator) -> Any:
        """The plant actuator with the slow and stuck faults (``actuator`` itself when none)."""
        factor = math.prod(f.factor for f in self._slow)
        act = SlowActuator(factor).apply(actuator) if self._slow else actuator
        return _StuckActuator(act, self._stuck) if self._stuck else act

    def gust(self, t: float) -> Array:
        """Sum of the gusts at ``t`` (s), NEU m/s; added to the wind the plant flies in."""
        total = np.zeros(3)
        for g in self._gusts:
            total += g.at(t)
        return total

    # -------------------------------------------------------------- sensors
    def _dropout(self, t: float) -> bool:
        return any(f.active(t) for f in self._dropouts)

    def _spike(self, t: float) -> Array:
        total = np.zeros(3)
        for (a, b), d in zip(self.spike_windows, self.spike_offsets, strict=True):
            if a - TIME_TOL <= t < b - TIME_TOL:
                total += d
        return total

    def _bias(self, t: float) -> Array:
        total = np.zeros(3)
        for f in self._biases:
            if t >= f.t0 - TIME_TOL:
                total += f.bias
        return total

    def measurements(self, readings: list[Measurement]) -> list[Measurement]:
        """The readings delivered to the navigation: dropouts removed, spikes and biases added.

        Parameters
        ----------
        readings : list of Measurement
            What the sensors delivered at one step; each judged by its ``t_valid``.

        Returns
        -------
        list of Measurement
            The same order; corrupted readings are new objects with the same times and sigma.
        """
        out = []
        for m in readings:
            if m.kind.startswith("gps") and self._dropout(m.t_valid):
                continue
            if m.kind == "gps_position":
                d = self._spike(m.t_valid)
                if np.any(d):
                    m = replace(m, value=m.value + d)
            elif m.kind == "ahrs_attitude":
                b = self._bias(m.t_valid)
                if np.any(b):
                    value = m.value + b
                    value[2] = wrap_angle(value[2])
                    m = replace(m, value=value)
            out.append(m)
        return out

    def perfect_estimate(self, estimate: Estimate) -> Estimate:
        """The sensor faults as perfect navigation reports them (see the module docstring).

        Call once per navigation step, in time order.

        Parameters
        ----------
        estimate : Estimate
            The truth from :class:`~mpc_parafoil.world.navigation.PerfectNavigation`.

        Returns
        -------
        Estimate
            ``estimate`` itself when no sensor fault acts at its time.
        """
        t = estimate.t
        x, wind = estimate.x, estimate.wind
        if self._dropout(t):
            if self._fix is None:
                self._fix = self._last if self._last is not None else \
                    (t, x[_POSITION], measurement_model("gps_velocity", x), wind.copy())
            t_fix, p_fix, v_fix, w_fix = self._fix
            x = x.copy()
            x[_HORIZONTAL] = p_fix[:2] + v_fix[:2] * (t - t_fix)  # north-east of NEU vectors
            wind = w_fix.copy()
        else:
            self._fix = None
            if self._dropouts:
                self._last = (t, x[_POSITION], measurement_model("gps_velocity", x), wind.copy())
            d = self._spike(t)
            if np.any(d):
                x = x.copy()
                x[_POSITION] += d
        b = self._bias(t)
        if np.any(b):
            x = x.copy()
            x[_ATTITUDE] += b
        if x is estimate.x:
            return estimate
        return replace(estimate, x=x, wind=wind)

    def record(self, t_end: float) -> dict[str, Any]:
        """What the flight log's ``meta`` keeps: descriptions and the spike times.

        Parameters
        ----------
        t_end : float
            End of the flight, s.

        Returns
        -------
        dict
            ``faults`` (one-line description) and ``gps_spike_times`` (s, up to ``t_end``).
        """
        return {"faults": describe(self.faults),
                "gps_spike_times": [a for a, _ in self.spike_windows if a <= t_end]}
