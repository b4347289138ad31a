"""The faults of a closed-loop flight: what can fail, each a frozen dataclass validated on
construction.

The table of what each fault does, and the sign and side conventions, are in
:mod:`mpc_parafoil.world.faults`, which hands these names on;
:mod:`mpc_parafoil.world.fault_injector` applies them in the loop.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, ClassVar, Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import is_finite, is_integer, short_repr
from mpc_parafoil.errors import (
    MpcParafoilError,
    SensorError,
    VehicleError,
    WindError,
)
from mpc_parafoil.model import ParafoilModel, build_model
from mpc_parafoil.model.vehicle import Matrix3, Vehicle
from mpc_parafoil.world.actuator import Actuator

__all__ = [
    "CHANNELS",
    "FAULT_KINDS",
    "SPIKE_STREAM",
    "TIME_TOL",
    "AHRSBias",
    "Channel",
    "Fault",
    "GPSDropout",
    "GPSSpikes",
    "Gust",
    "SlowActuator",
    "StuckActuator",
    "WrongMass",
    "describe",
    "with_seed",
]

Array = npt.NDArray[np.float64]
Channel = Literal["delta_s", "delta_a", "left", "right"]
CHANNELS: tuple[str, ...] = ("delta_s", "delta_a", "left", "right")
"""Inputs a :class:`StuckActuator` can hold: the symmetric or asymmetric brake, or one side."""

TIME_TOL = 1e-9  # s, tolerance on fault start and end times against the plant's time grid
SPIKE_STREAM = 101
"""Spawn key under the drop seed of the spike generator when :class:`GPSSpikes` has no seed."""


def _number(error: type[MpcParafoilError], where: str, value: Any, expected: str,
            ok: Any = lambda v: True, *, allow_inf: bool = False) -> float:
    """``value`` as a float if it is a real number passing ``ok``, else ``error``."""
    infinite = allow_inf and isinstance(value, float) and math.isinf(value)
    if not (is_finite(value) or infinite) or not ok(float(value)):
        raise error(f"{where}: expected {expected}, got {short_repr(value)}")
    return float(value)


def _set(obj: Any, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


class _Fault:
    """What every fault has: a ``kind`` name (study files) and a one-line description."""

    kind: ClassVar[str]

    def describe(self) -> str:
        """``kind(field=value, ...)``, e.g. ``gps_dropout(t0=12, duration=8)``."""
        parts = []
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if isinstance(value, float):
                text = f"{value:g}"
            elif isinstance(value, tuple):
                text = "(" + ", ".join(f"{v:g}" for v in value) + ")"
            else:
                text = str(value)
            parts.append(f"{f.name}={text}")
        return f"{self.kind}({', '.join(parts)})"


# ----------------------------------------------------------------------------- actuator
@dataclass(frozen=True)
class StuckActuator(_Fault):
    """One brake input stuck at a deflection from a time on.

    Attributes
    ----------
    channel : {"delta_s", "delta_a", "left", "right"}
        The symmetric brake, the asymmetric brake (right minus left), or one side's brake
        (``left = delta_s - delta_a / 2``, ``right = delta_s + delta_a / 2``). The other input,
        or the other side's servo, moves as the healthy actuator would.
    t0 : float
        Time from which the input is stuck, s (>= 0): the deflection applied over every plant
        step starting at or after ``t0``.
    deflection : float or None
        Where it is stuck, dimensionless: in [0, 1] for ``delta_s`` and a side, in [-1, 1] for
        ``delta_a``; the input jumps there at ``t0``. ``None`` (default): frozen where it is at
        ``t0``.

    Notes
    -----
    The applied input is saturated to the input box afterwards, so a side stuck far from the
    other may not be reached exactly in ``delta_s`` and ``delta_a`` together.
    """

    kind: ClassVar[str] = "stuck_actuator"
    channel: Channel
    t0: float
    deflection: float | None = None

    def __post_init__(self) -> None:
        if self.channel not in CHANNELS:
            raise VehicleError(f"StuckActuator.channel: expected one of {list(CHANNELS)}, got "
                               f"{short_repr(self.channel)}")
        _set(self, "t0", _number(VehicleError, "StuckActuator.t0", self.t0,
                                 "a finite time >= 0 s", lambda v: v >= 0.0))
        if self.deflection is not None:
            low = -1.0 if self.channel == "delta_a" else 0.0
            _set(self, "deflection", _number(
                VehicleError, "StuckActuator.deflection", self.deflection,
                f"a deflection in [{low:g}, 1] for channel {self.channel!r} (or None: frozen "
                f"where it is)", lambda v: low <= v <= 1.0))


@dataclass(frozen=True)
class SlowActuator(_Fault):
    """The plant's brake actuators slower than the vehicle file (and the controllers) say.

    Attributes
    ----------
    factor : float
        The time constant is multiplied and both rate limits are divided by it (>= 1; 1 is the
        nominal actuator). A zero time constant stays zero.
    """

    kind: ClassVar[str] = "slow_actuator"
    factor: float

    def __post_init__(self) -> None:
        _set(self, "factor", _number(VehicleError, "SlowActuator.factor", self.factor,
                                     "a finite factor >= 1 (slower than modelled)",
                                     lambda v: v >= 1.0))

    def apply(self, actuator: Actuator) -> Actuator:
        """A new actuator with the slowed specification, at the same step and deflection.

        Parameters
        ----------
        actuator : Actuator
            The nominal plant actuator.

        Returns
        -------
        Actuator
        """
        s = actuator.spec
        spec = replace(s, time_constant=s.time_constant * self.factor,
                       rate_limit_ds=s.rate_limit_ds / self.factor,
                       rate_limit_da=s.rate_limit_da / self.factor)
        return Actuator(spec, actuator.dt, actuator.u)


# ----------------------------------------------------------------------------- sensors
@dataclass(frozen=True)
class GPSDropout(_Fault):
    """No GPS fix for a while: the navigation must coast.

    Attributes
    ----------
    t0 : float
        Start of the dropout, s (>= 0).
    duration : float
        Length, s (> 0); fixes valid in ``[t0, t0 + duration)`` are withheld (with their
        latency, the last one before the dropout still arrives after ``t0``).
    """

    kind: ClassVar[str] = "gps_dropout"
    t0: float
    duration: float

    def __post_init__(self) -> None:
        _set(self, "t0", _number(SensorError, "GPSDropout.t0", self.t0, "a finite time >= 0 s",
                                 lambda v: v >= 0.0))
        _set(self, "duration", _number(SensorError, "GPSDropout.duration", self.duration,
                                       "a duration > 0 s (inf: to the end)", lambda v: v > 0.0,
                                       allow_inf=True))

    def active(self, t: float) -> bool:
        """Whether ``t`` (s) is inside the dropout."""
        return self.t0 - TIME_TOL <= t < self.t0 + self.duration - TIME_TOL


@dataclass(frozen=True)
class GPSSpikes(_Fault):
    r"""GPS position outliers at random (seeded) times.

    Spike times form a Poisson process of rate ``rate_hz`` on ``[t_start, t_end)``: from
    ``t = t_start``, draw ``t += Exponential(1 / rate_hz)`` then a direction ``chi ~ U[0, 2 pi)``,
    until ``t >= t_end``. Spike ``k`` adds

    .. math:: \Delta p_k = s\,[\cos\chi_k,\ \sin\chi_k,\ 0] \quad \text{(NEU, m)}

    to every GPS position fix valid in ``[t_k, t_k + duration)``; velocity fixes are untouched.

    Attributes
    ----------
    size : float
        Horizontal size ``s`` of each outlier, m (> 0).
    rate_hz : float
        Mean number of spikes per second, 1/s (> 0).
    seed : int or None
        Seed of the spike generator (>= 0). ``None``: derived from the drop's seed when flown by
        :func:`~mpc_parafoil.flight.drop.run_drop` (:func:`with_seed`);
        :func:`~mpc_parafoil.flight.loop.fly` needs one.
    t_start, t_end : float
        Window of the spikes, s (``t_end`` may be ``inf``).
    duration : float
        How long each spike corrupts the fixes, s (> 0). Default 0.2 s: one fix of the default
        5 Hz receiver.
    """

    kind: ClassVar[str] = "gps_spikes"
    size: float
    rate_hz: float
    seed: int | None = None
    t_start: float = 0.0
    t_end: float = math.inf
    duration: float = 0.2

    def __post_init__(self) -> None:
        _set(self, "size", _number(SensorError, "GPSSpikes.size", self.size,
                                   "a finite size > 0 m", lambda v: v > 0.0))
        _set(self, "rate_hz", _number(SensorError, "GPSSpikes.rate_hz", self.rate_hz,
                                      "a finite rate > 0 1/s", lambda v: v > 0.0))
        if self.seed is not None and not (is_integer(self.seed) and self.seed >= 0):
            raise SensorError(f"GPSSpikes.seed: expected an int >= 0 or None, got "
                              f"{short_repr(self.seed)}")
        if self.seed is not None:
            _set(self, "seed", int(self.seed))
        _set(self, "t_start", _number(SensorError, "GPSSpikes.t_start", self.t_start,
                                      "a finite time >= 0 s", lambda v: v >= 0.0))
        _set(self, "t_end", _number(SensorError, "GPSSpikes.t_end", self.t_end,
                                    f"a time > t_start = {self.t_start:g} s (inf: no end)",
                                    lambda v: v > self.t_start, allow_inf=True))
        _set(self, "duration", _number(SensorError, "GPSSpikes.duration", self.duration,
                                       "a finite duration > 0 s", lambda v: v > 0.0))

    def spikes(self, t_max: float) -> tuple[Array, Array]:
        """The spikes before ``min(t_end, t_max)``.

        Parameters
        ----------
        t_max : float
            Last time of interest, s (the flight's ``t_max``); the draws do not depend on it, so a
            longer ``t_max`` only appends spikes.

        Returns
        -------
        times : (k,) array
            Spike times ``t_k``, s, increasing.
        offsets : (k, 3) array
            Position offsets, NEU m (vertical zero), each of norm ``size``.

        Raises
        ------
        SensorError
            If the fault has no seed.
        """
        if self.seed is None:
            raise SensorError("GPSSpikes.seed: expected a seed to draw the spikes from (set "
                              "one, or fly through run_drop, which derives it from the drop's "
                              "seed), got None")
        rng = np.random.default_rng(self.seed)
        end = min(self.t_end, t_max)
        times: list[float] = []
        offsets: list[list[float]] = []
        t = self.t_start
        while True:
            t += float(rng.exponential(1.0 / self.rate_hz))
            chi = float(rng.uniform(0.0, 2.0 * math.pi))
            if t >= end:
                break
            times.append(t)
            offsets.append([self.size * math.cos(chi), self.size * math.sin(chi), 0.0])
        return np.array(times), np.array(offsets).reshape(-1, 3)


@dataclass(frozen=True)
class AHRSBias(_Fault):
    """An attitude bias step: from ``t0`` the AHRS attitude reads off by a constant angle.

    Attributes
    ----------
    t0 : float
        Time of the step, s (>= 0).
    bias_deg : (3,) tuple of float
        Bias on ``[phi, theta, psi]`` (roll, pitch, yaw: 3-2-1 Euler angles, body from NED),
        deg, each within +-90 deg. The measured heading is wrapped to ``[-pi, pi)`` as the
        AHRS's own.
    """

    kind: ClassVar[str] = "ahrs_bias"
    t0: float
    bias_deg: tuple[float, float, float]

    def __post_init__(self) -> None:
        _set(self, "t0", _number(SensorError, "AHRSBias.t0", self.t0, "a finite time >= 0 s",
                                 lambda v: v >= 0.0))
        b = self.bias_deg
        if not isinstance(b, tuple | list) or len(b) != 3 or not all(
                is_finite(v) and abs(float(v)) <= 90.0 for v in b):
            raise SensorError(f"AHRSBias.bias_deg: expected 3 finite angles [roll, pitch, yaw] "
                              f"within +-90 deg, got {short_repr(b)}")
        _set(self, "bias_deg", (float(b[0]), float(b[1]), float(b[2])))

    @property
    def bias(self) -> Array:
        """The bias ``[phi, theta, psi]``, rad."""
        return np.radians(np.array(self.bias_deg))


# ----------------------------------------------------------------------------- wind
@dataclass(frozen=True)
class Gust(_Fault):
    r"""A discrete 1 - cosine gust beyond what the planner and the controllers were told.

    .. math::

        w(t) = \frac{a}{2}\left(1 - \cos\frac{2\pi (t - t_0)}{T}\right)
        \quad (t_0 \le t \le t_0 + T), \qquad
        a = V\,[-\cos\psi_w,\ -\sin\psi_w,\ 0] + [0,\ 0,\ w_\mathrm{up}]

    (NEU, m/s, ``psi_w = from_deg``), added to the wind the plant flies in. Perfect navigation
    reports the wind without it; an estimator sees it only through its effect on the flight.

    Attributes
    ----------
    start : float
        Start time ``t_0``, s (>= 0).
    length_s : float
        Duration ``T``, s (> 0).
    speed : float
        Peak horizontal speed ``V`` at mid-gust, m/s (>= 0).
    from_deg : float
        Direction the gust blows from, deg clockwise from north, in [0, 360].
    up : float
        Peak vertical air velocity, m/s, positive up. Default 0.
    """

    kind: ClassVar[str] = "gust"
    start: float
    length_s: float
    speed: float
    from_deg: float
    up: float = 0.0

    def __post_init__(self) -> None:
        checks = (("start", "a finite time >= 0 s", lambda v: v >= 0.0),
                  ("length_s", "a finite duration > 0 s", lambda v: v > 0.0),
                  ("speed", "a finite speed >= 0 m/s", lambda v: v >= 0.0),
                  ("from_deg", "a direction in [0, 360] deg", lambda v: 0.0 <= v <= 360.0),
                  ("up", "a finite vertical speed in m/s", lambda v: True))
        for name, expected, ok in checks:
            _set(self, name, _number(WindError, f"Gust.{name}", getattr(self, name), expected,
                                     ok))

    @property
    def amplitude(self) -> Array:
        """Peak air velocity ``a``, NEU m/s."""
        psi = math.radians(self.from_deg)
        return np.array([-self.speed * math.cos(psi), -self.speed * math.sin(psi), self.up])

    def at(self, t: float, position: npt.ArrayLike = (0.0, 0.0, 0.0)) -> Array:
        """The gust's air velocity at time ``t`` (s), NEU m/s (uniform in space).

        Parameters
        ----------
        t : float
            Time, s.
        position : (3,) array
            Ignored (the gust is uniform).

        Returns
        -------
        (3,) array
        """
        s = float(t) - self.start
        if s < 0.0 or s > self.length_s:
            return np.zeros(3)
        return 0.5 * (1.0 - math.cos(2.0 * math.pi * s / self.length_s)) * self.amplitude


# ----------------------------------------------------------------------------- vehicle
@dataclass(frozen=True)
class WrongMass(_Fault):
    """The plant heavier or lighter than the vehicle the controllers were designed on.

    Every mass element is scaled by ``factor``: the total mass, the inertia about the mass
    centre and, for two-body vehicles, the canopy body's mass and inertia (``[joint]``); the
    mass centre and the geometry stay, and so does the apparent mass (the air around the canopy)
    and the joint's springs and dampers. In a steady glide the angle of attack is unchanged and
    the airspeed and sink rate grow as ``sqrt(factor)``.

    Attributes
    ----------
    factor : float
        Mass ratio plant / nominal (> 0, at most 10).
    """

    kind: ClassVar[str] = "wrong_mass"
    factor: float

    def __post_init__(self) -> None:
        _set(self, "factor", _number(VehicleError, "WrongMass.factor", self.factor,
                                     "a mass ratio in (0, 10]", lambda v: 0.0 < v <= 10.0))

    def vehicle(self, vehicle: Vehicle) -> Vehicle:
        """The scaled vehicle (name suffixed ``*mass<factor>``).

        Parameters
        ----------
        vehicle : Vehicle
            The nominal vehicle.

        Returns
        -------
        Vehicle
        """
        f = self.factor
        changes: dict[str, Any] = {
            "name": f"{vehicle.name}*mass{f:g}",
            "mass": replace(vehicle.mass, mass=vehicle.mass.mass * f,
                            inertia=_scaled(vehicle.mass.inertia, f),
                            components=(None if vehicle.mass.components is None
                                        else vehicle.mass.components.scaled(f)))}
        if vehicle.joint is not None:
            changes["joint"] = replace(vehicle.joint, canopy_mass=vehicle.joint.canopy_mass * f,
                                       canopy_inertia=_scaled(vehicle.joint.canopy_inertia, f))
        return vehicle.replace(**changes)

    def apply(self, model: ParafoilModel) -> ParafoilModel:
        """The same formulation and options built on the scaled vehicle.

        Parameters
        ----------
        model : ParafoilModel
            The nominal plant.

        Returns
        -------
        ParafoilModel
        """
        return build_model(self.vehicle(model.vehicle), model.formulation, model.options)


def _scaled(m: Matrix3, f: float) -> Matrix3:
    (a, b, c), (d, e, g), (h, i, j) = m
    return ((f * a, f * b, f * c), (f * d, f * e, f * g), (f * h, f * i, f * j))


Fault = StuckActuator | SlowActuator | GPSDropout | GPSSpikes | AHRSBias | Gust | WrongMass
FAULT_KINDS: dict[str, type] = {cls.kind: cls for cls in (
    StuckActuator, SlowActuator, GPSDropout, GPSSpikes, AHRSBias, Gust, WrongMass)}
"""Fault classes by their ``kind`` (the ``kind`` key of a study's ``[[faults]]`` entries)."""


def describe(faults: Sequence[Fault]) -> str:
    """One line naming every fault with its settings (``"none"`` for no fault).

    Parameters
    ----------
    faults : sequence of Fault

    Returns
    -------
    str
        The faults' :meth:`describe` joined with ``" + "``.
    """
    return " + ".join(f.describe() for f in faults) or "none"


def with_seed(faults: Sequence[Fault], seed: int) -> tuple[Fault, ...]:
    """The faults with every unseeded :class:`GPSSpikes` given a seed derived from ``seed``.

    The spike seed of the fault at position ``k`` is the first word of ``SeedSequence(seed,
    spawn_key=(SPIKE_STREAM, k))``, a stream of its own: the sensors' noise (children 0-2 of the
    same seed) is not disturbed.

    Parameters
    ----------
    faults : sequence of Fault
    seed : int
        The drop's seed (>= 0).

    Returns
    -------
    tuple of Fault
    """
    out: list[Fault] = []
    for k, fault in enumerate(faults):
        if isinstance(fault, GPSSpikes) and fault.seed is None:
            sequence = np.random.SeedSequence(seed, spawn_key=(SPIKE_STREAM, k))
            fault = replace(fault, seed=int(sequence.generate_state(1)[0]))
        out.append(fault)
    return tuple(out)
