"""Fault injection: failures of the actuators, sensors, wind and vehicle in the closed loop.

Each fault is a frozen dataclass, validated on construction; :func:`~mpc_parafoil.flight.loop.fly`
takes a sequence of them (``fly(..., faults=[...])``) and applies them through a
:class:`FaultInjector`. The planner, the autopilot and the estimator are never told: they stay on
the nominal vehicle, actuator, sensors and wind.

=================  =========================================================================
fault              what the closed loop sees
=================  =========================================================================
StuckActuator      from ``t0`` one input (``delta_s``, ``delta_a`` or one side's brake) is
                   held at a deflection, whatever is commanded
SlowActuator       the plant's actuator time constant multiplied and its rate limits divided
                   by ``factor``; the controllers keep their own (nominal) rate bounds
GPSDropout         no GPS position or velocity fix valid in ``[t0, t0 + duration)`` reaches
                   the navigation
GPSSpikes          GPS position outliers of ``size`` m (horizontal, random direction) at
                   Poisson times of ``rate_hz``, each corrupting the fixes of ``duration`` s
AHRSBias           from ``t0`` the AHRS attitude reads ``bias_deg`` (roll, pitch, yaw) off
Gust               a 1 - cosine gust added to the wind the plant flies in, not to the wind the
                   planner, the autopilot or perfect navigation are given
WrongMass          the plant's mass and inertia multiplied by ``factor``
=================  =========================================================================

With :class:`~mpc_parafoil.world.navigation.PerfectNavigation` (no sensor model) the sensor faults
act on the estimate instead, as a navigation that trusted the faulty sensor would report it:

* GPS dropout: the horizontal position is extrapolated from the last estimate before ``t0`` at
  that estimate's north-east ground velocity, and the wind is held at its value then; altitude
  (barometer), attitude and rates (AHRS) and the body velocities stay true;
* GPS spikes: the estimated position is off by the spike over ``[t_k, t_k + duration)``;
* AHRS bias: the estimated attitude is off by the bias from ``t0``.

Sign and side conventions: the model's inputs are ``delta_s`` (symmetric, in [0, 1]) and
``delta_a`` (right minus left, in [-1, 1]). A side's brake is read as ``left = delta_s -
delta_a / 2`` and ``right = delta_s + delta_a / 2`` (so ``delta_s`` is the mean of the two).
Directions of gusts are meteorological (``from_deg``: where the air comes *from*, deg clockwise
from north). Times are seconds since release.

Each fault raises the package's exception of what it corrupts, with "expected ..., got ..."
naming the field: :class:`~mpc_parafoil.errors.VehicleError` for the actuator and mass faults,
:class:`~mpc_parafoil.errors.SensorError` for the GPS and AHRS faults,
:class:`~mpc_parafoil.errors.WindError` for the gust. ``docs/robustness.md`` shows what each does
to the guided drop.

The faults are defined in :mod:`mpc_parafoil.world.fault_types` and applied by the
:class:`FaultInjector` of :mod:`mpc_parafoil.world.fault_injector`; this module hands on their
names.
"""

from __future__ import annotations

from mpc_parafoil.world.fault_injector import FaultInjector
from mpc_parafoil.world.fault_types import (
    CHANNELS,
    FAULT_KINDS,
    AHRSBias,
    Fault,
    GPSDropout,
    GPSSpikes,
    Gust,
    SlowActuator,
    StuckActuator,
    WrongMass,
    describe,
    with_seed,
)

__all__ = [
    "CHANNELS",
    "FAULT_KINDS",
    "AHRSBias",
    "Fault",
    "FaultInjector",
    "GPSDropout",
    "GPSSpikes",
    "Gust",
    "SlowActuator",
    "StuckActuator",
    "WrongMass",
    "describe",
    "with_seed",
]
