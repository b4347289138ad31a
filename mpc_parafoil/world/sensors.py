"""Simulated navigation sensors: GPS, AHRS and barometer, with schedules, latency and gyro bias.

Each sensor samples the *true* state on its own schedule ``t_k = k / rate_hz`` (k = 0, 1, ...),
adds white Gaussian noise (seed section 4.5) and, for the AHRS, a random-walk gyro bias, and
delivers the measurement ``latency`` seconds later. A :class:`SensorSuite` drives the three from the
simulation loop::

    suite = SensorSuite.default(seed=1)
    for t, x in zip(traj.t, traj.x):
        for m in suite.sample(t, x):   # what becomes available at t
            ...                        # m.kind, m.t_valid, m.value, m.sigma

Timing (``TIME_TOL = 1e-9`` s absorbs floating-point time grids): a sensor samples at the first
call with ``t >= t_k - TIME_TOL`` (``t_valid`` = that call's ``t``; at most one sample per call),
and a reading is delivered at the first call with ``t >= t_valid + latency - TIME_TOL``. A GPS
sample whose ``t_valid`` is in a dropout window ``[t_start, t_end)`` is not taken.

Randomness: a suite spawns one :class:`numpy.random.SeedSequence` child per *slot* (GPS 0, AHRS 1,
barometer 2), so adding or leaving out a sensor does not change the others' noise; ``reset()``
rebuilds the generators, so the same seed gives the same numbers. See ``docs/navigation.md``.

The reading type :class:`~mpc_parafoil.world.measurements.Measurement` and the noise-free model
:func:`~mpc_parafoil.world.measurements.measurement_model` that the sensors add noise to live in
:mod:`mpc_parafoil.world.measurements`; this module re-exports them, with ``MEASUREMENT_KINDS``,
``MeasurementKind`` and ``wrap_angle``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import SensorError
from mpc_parafoil.world._sensor_common import _is_real, _state, _validate
from mpc_parafoil.world.measurements import (
    MEASUREMENT_KINDS,
    Measurement,
    MeasurementKind,
    measurement_model,
    wrap_angle,
)

__all__ = [
    "AHRS",
    "GPS",
    "MEASUREMENT_KINDS",
    "TIME_TOL",
    "AHRSConfig",
    "Baro",
    "BaroConfig",
    "GPSConfig",
    "Measurement",
    "MeasurementKind",
    "SensorSuite",
    "measurement_model",
    "wrap_angle",
]

Array = npt.NDArray[np.float64]
SeedLike = int | np.random.SeedSequence

TIME_TOL = 1e-9  # s, tolerance on schedule, delivery and dropout times

_DEG = math.pi / 180.0

# frame and unit text attached to every measurement of a kind
_FRAME: dict[str, tuple[str, str]] = {
    "gps_position": ("NEU position [pN, pE, pU]", "m"),
    "gps_velocity": ("NEU inertial velocity [vN, vE, vU]", "m/s"),
    "ahrs_attitude": ("3-2-1 Euler angles [phi, theta, psi], body from NED; psi in [-pi, pi)",
                      "rad"),
    "ahrs_rates": ("body rates [p, q, r], x fwd / y starboard / z down", "rad/s"),
    "baro_altitude": ("altitude up [pU]", "m"),
}


# --------------------------------------------------------------------------- settings
@dataclass(frozen=True)
class GPSConfig:
    """Settings of a GPS receiver reporting position and velocity, north-east-up.

    Attributes
    ----------
    sigma_position : tuple of 3 float
        1-sigma white noise on ``[pN, pE, pU]``, m. Default ``(2, 2, 3)``: horizontal 2 m from
        REFERENCES section 4; vertical 3 m assumed (GPS vertical error is typically ~1.5x the
        horizontal). A scalar applies to all three axes.
    sigma_velocity : tuple of 3 float
        1-sigma white noise on the NEU inertial velocity, m/s. Default ``(0.1, 0.1, 0.2)``:
        horizontal 0.1 m/s from REFERENCES section 4; vertical 0.2 m/s assumed.
    rate_hz : float
        Sampling rate, Hz. Default 5 Hz, assumed (a typical single-band receiver navigation rate).
    latency : float
        Delay from ``t_valid`` to delivery, s. Default 0.5 s, the seed's GPS (REFERENCES section 1).
    dropouts : tuple of (float, float)
        Windows ``[t_start, t_end)``, s, sorted and non-overlapping, in which no sample is taken
        (judged by ``t_valid``). Default none.

    Notes
    -----
    Noise is independent between samples and axes; real receivers have errors correlated over
    seconds to minutes, which this model leaves out.
    """

    sigma_position: tuple[float, float, float] = (2.0, 2.0, 3.0)
    sigma_velocity: tuple[float, float, float] = (0.1, 0.1, 0.2)
    rate_hz: float = 5.0
    latency: float = 0.5
    dropouts: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        _validate(self, {"sigma_position": ("vec3", "m"), "sigma_velocity": ("vec3", "m/s"),
                         "rate_hz": ("positive", "Hz"), "latency": ("nonneg", "s"),
                         "dropouts": ("dropouts", "s")})


@dataclass(frozen=True)
class AHRSConfig:
    """Settings of an attitude and heading reference system (attitude and body rates).

    All angles are stored in radians; the defaults are written in degrees and converted.

    Attributes
    ----------
    sigma_attitude : tuple of 3 float
        1-sigma white noise on ``[phi, theta, psi]``, rad. Default ``(0.1, 0.1, 0.5)`` deg, from
        REFERENCES section 4. A scalar applies to all three angles.
    sigma_rates : tuple of 3 float
        1-sigma white noise on ``[p, q, r]``, rad/s. Default 0.1 deg/s on each axis, from
        REFERENCES section 4 (equivalent to an angle random walk of 0.1 deg/s / sqrt(20 Hz)
        = 0.022 deg/sqrt(s), plausible for a MEMS gyro).
    rate_hz : float
        Sampling rate of attitude and rates together, Hz. Default 20 Hz, REFERENCES section 4.
    gyro_bias_sigma0 : float
        1-sigma of the initial gyro bias on each axis, rad/s. Default 0.2 deg/s, assumed: the
        residual of a consumer MEMS gyro after a turn-on calibration (0.1-0.5 deg/s).
    gyro_bias_random_walk : float
        Gyro bias random-walk density, rad/s/sqrt(s): the bias variance grows by
        ``gyro_bias_random_walk**2 * dt`` per ``dt``. Default 0.001 deg/s/sqrt(s), assumed: the
        pessimistic side of consumer MEMS parts (bias instability of order 10 deg/h plus
        temperature drift during a descent), about 0.01 deg/s after 100 s.
    latency : float
        Delay from ``t_valid`` to delivery, s. Default 0 (assumed).
    """

    sigma_attitude: tuple[float, float, float] = (0.1 * _DEG, 0.1 * _DEG, 0.5 * _DEG)
    sigma_rates: tuple[float, float, float] = (0.1 * _DEG, 0.1 * _DEG, 0.1 * _DEG)
    rate_hz: float = 20.0
    gyro_bias_sigma0: float = 0.2 * _DEG
    gyro_bias_random_walk: float = 0.001 * _DEG
    latency: float = 0.0

    def __post_init__(self) -> None:
        _validate(self, {"sigma_attitude": ("vec3", "rad"), "sigma_rates": ("vec3", "rad/s"),
                         "rate_hz": ("positive", "Hz"), "gyro_bias_sigma0": ("nonneg", "rad/s"),
                         "gyro_bias_random_walk": ("nonneg", "rad/s/sqrt(s)"),
                         "latency": ("nonneg", "s")})


@dataclass(frozen=True)
class BaroConfig:
    """Settings of a barometric altimeter reporting altitude up.

    Attributes
    ----------
    sigma : float
        1-sigma white noise, m. Default 0.5 m, assumed (an MS5611-class sensor at 10 Hz).
    rate_hz : float
        Sampling rate, Hz. Default 10 Hz, assumed.
    bias : float
        Constant altitude offset, m (reference-pressure error). Default 0.
    latency : float
        Delay from ``t_valid`` to delivery, s. Default 0 (assumed).
    """

    sigma: float = 0.5
    rate_hz: float = 10.0
    bias: float = 0.0
    latency: float = 0.0

    def __post_init__(self) -> None:
        _validate(self, {"sigma": ("nonneg", "m"), "rate_hz": ("positive", "Hz"),
                         "bias": ("finite", "m"), "latency": ("nonneg", "s")})


# --------------------------------------------------------------------------- call checks
def _time(t: Any, t_last: float | None, owner: str) -> float:
    if not _is_real(t) or not math.isfinite(float(t)) or float(t) < 0.0:
        raise SensorError(f"{owner}: expected a finite time t >= 0 s, got {t!r}")
    tf = float(t)
    if t_last is not None and tf <= t_last:
        raise SensorError(f"{owner}: expected strictly increasing t, got {tf} s after {t_last} s")
    return tf


def _seed_sequence(seed: Any, owner: str) -> np.random.SeedSequence:
    """A fresh SeedSequence equal to ``seed`` (an int >= 0 or a SeedSequence, which is copied)."""
    if isinstance(seed, np.random.SeedSequence):
        return np.random.SeedSequence(seed.entropy, spawn_key=seed.spawn_key,
                                      pool_size=seed.pool_size)
    if isinstance(seed, numbers.Integral) and not isinstance(seed, bool) and int(seed) >= 0:
        return np.random.SeedSequence(int(seed))
    raise SensorError(f"{owner}.seed: expected an int >= 0 or a numpy SeedSequence, got {seed!r}")


# --------------------------------------------------------------------------- sensors
class _Sensor:
    """Schedule, delivery queue and generator shared by all sensors."""

    name: ClassVar[str]
    config_type: ClassVar[type]

    def __init__(self, config: Any, seed: SeedLike, *, perfect: bool = False) -> None:
        if not isinstance(config, self.config_type):
            raise SensorError(f"{self.name}.config: expected a {self.config_type.__name__}, got "
                              f"{type(config).__name__}")
        self._config: Any = config
        self._seed = _seed_sequence(seed, self.name)
        self._perfect = bool(perfect)
        self.reset()

    @property
    def config(self) -> Any:
        """The settings the sensor was built from."""
        return self._config

    @property
    def perfect(self) -> bool:
        """True if the sensor reports exact values (no noise, no bias) on its normal schedule."""
        return self._perfect

    @property
    def pending(self) -> tuple[Measurement, ...]:
        """Readings taken but not yet delivered, oldest first."""
        return tuple(self._queue)

    def reset(self) -> None:
        """Return to the initial random state, an empty queue and the schedule's start."""
        self._rng = np.random.default_rng(self._seed)
        self._next_k = 0
        self._t_last: float | None = None
        self._queue: list[Measurement] = []
        self._reset_state()

    def sample(self, t: float, x: Array) -> list[Measurement]:
        """Readings that become available at ``t``, given the true state ``x`` at ``t``.

        Parameters
        ----------
        t : float
            Time, s; >= 0 and strictly greater than at the previous call since the last reset.
        x : (12,) array
            True state ``[pN, pE, pU, phi, theta, psi, u, v, w, p, q, r]`` at ``t``.

        Returns
        -------
        list of Measurement
            Possibly empty, oldest ``t_valid`` first.

        Raises
        ------
        SensorError
            If ``t`` is not finite, negative or not increasing, or ``x`` is not a finite 12-vector.
        """
        tf = _time(t, self._t_last, f"{self.name}.sample")
        return self._sample(tf, _state(x, f"{self.name}.sample"))

    def _sample(self, t: float, x: Array) -> list[Measurement]:
        self._t_last = t
        rate = self._config.rate_hz
        if t >= self._next_k / rate - TIME_TOL:
            self._queue.extend(self._measure(t, x))
            k = math.floor((t + TIME_TOL) * rate) + 1
            while (k - 1) / rate > t + TIME_TOL:
                k -= 1
            while k / rate <= t + TIME_TOL:
                k += 1
            self._next_k = k
        ready = [m for m in self._queue if t >= m.t_available - TIME_TOL]
        if ready:
            self._queue = [m for m in self._queue if t < m.t_available - TIME_TOL]
        return ready

    def _noise(self, sigma: Sequence[float]) -> Array:
        if self._perfect:
            return np.zeros(len(sigma))
        return np.asarray(sigma) * self._rng.standard_normal(len(sigma))

    def _reading(self, kind: str, t: float, value: Array, sigma: Sequence[float]) -> Measurement:
        frame, units = _FRAME[kind]
        return Measurement(kind, t, t + self._config.latency, value,  # type: ignore[arg-type]
                           np.asarray(sigma, dtype=float), frame, units)

    def _reset_state(self) -> None:
        """Draw the sensor's initial internal state (none by default)."""

    def _measure(self, t: float, x: Array) -> list[Measurement]:  # pragma: no cover - abstract
        raise NotImplementedError


class GPS(_Sensor):
    """GPS receiver: NEU position and velocity with white noise, latency and dropouts.

    Parameters
    ----------
    config : GPSConfig
        Noise, rate, latency and dropout windows.
    seed : int or numpy.random.SeedSequence
        Seed of the sensor's own generator.
    perfect : bool
        Report exact values (no noise) with the same timing. Default False.

    Notes
    -----
    Each sample draws 3 position then 3 velocity standard normals, in that order.
    """

    name = "GPS"
    config_type = GPSConfig

    def _measure(self, t: float, x: Array) -> list[Measurement]:
        cfg: GPSConfig = self._config
        if any(a - TIME_TOL <= t < b - TIME_TOL for a, b in cfg.dropouts):
            return []
        pos = measurement_model("gps_position", x) + self._noise(cfg.sigma_position)
        vel = measurement_model("gps_velocity", x) + self._noise(cfg.sigma_velocity)
        return [self._reading("gps_position", t, pos, cfg.sigma_position),
                self._reading("gps_velocity", t, vel, cfg.sigma_velocity)]


class AHRS(_Sensor):
    r"""AHRS: Euler angles and body rates, with a random-walk gyro bias on the rates.

    .. math::

        \omega_m(t_k) = \omega(t_k) + b(t_k) + \sigma_\omega n_k, \qquad
        b(t_k) = b(t_{k-1}) + q \sqrt{t_k - t_{k-1}}\, m_k, \qquad
        b(0) = \sigma_{b0} m_0

    with ``n_k, m_k`` independent standard normal 3-vectors, ``q = gyro_bias_random_walk`` and
    ``t_{-1} = 0``, so ``Var b(t) = sigma_b0**2 + q**2 t``. The attitude is the true
    ``[phi, theta, psi]`` plus white noise, with the *noisy* ``psi`` wrapped to ``[-pi, pi)``
    (``phi`` and ``theta`` are not wrapped); an estimator should wrap its heading innovation,
    ``wrap_angle(z_psi - psi_hat)``.

    Parameters
    ----------
    config : AHRSConfig
        Noise, bias, rate and latency.
    seed : int or numpy.random.SeedSequence
        Seed of the sensor's own generator.
    perfect : bool
        Report exact values (no noise, zero bias; ``psi`` still wrapped) with the same timing.
        Default False.

    Notes
    -----
    The initial bias is drawn at construction and at :meth:`reset`; each sample then draws 3 bias
    increments, 3 attitude and 3 rate standard normals, in that order.
    """

    name = "AHRS"
    config_type = AHRSConfig

    @property
    def bias(self) -> Array:
        """The true gyro bias at the last sample (the initial bias before any), rad/s, body axes."""
        return self._bias.copy()

    def _reset_state(self) -> None:
        cfg: AHRSConfig = self._config
        self._bias = self._noise((cfg.gyro_bias_sigma0,) * 3)
        self._t_bias = 0.0

    def _measure(self, t: float, x: Array) -> list[Measurement]:
        cfg: AHRSConfig = self._config
        dt = max(t - self._t_bias, 0.0)
        self._bias = self._bias + self._noise((cfg.gyro_bias_random_walk * math.sqrt(dt),) * 3)
        self._t_bias = t
        att = measurement_model("ahrs_attitude", x) + self._noise(cfg.sigma_attitude)
        att[2] = wrap_angle(att[2])
        rates = measurement_model("ahrs_rates", x) + self._bias + self._noise(cfg.sigma_rates)
        return [self._reading("ahrs_attitude", t, att, cfg.sigma_attitude),
                self._reading("ahrs_rates", t, rates, cfg.sigma_rates)]


class Baro(_Sensor):
    """Barometric altimeter: altitude up plus a constant bias and white noise.

    Parameters
    ----------
    config : BaroConfig
        Noise, bias, rate and latency.
    seed : int or numpy.random.SeedSequence
        Seed of the sensor's own generator.
    perfect : bool
        Report the exact altitude (no noise, no bias) with the same timing. Default False.
    """

    name = "Baro"
    config_type = BaroConfig

    def _measure(self, t: float, x: Array) -> list[Measurement]:
        cfg: BaroConfig = self._config
        alt = measurement_model("baro_altitude", x)
        if not self._perfect:
            alt = alt + cfg.bias + self._noise((cfg.sigma,))
        return [self._reading("baro_altitude", t, alt, (cfg.sigma,))]


class SensorSuite:
    """The sensors of one vehicle, sampled together once per simulation step.

    Parameters
    ----------
    gps : GPS or None
        GPS receiver, or None for none.
    ahrs : AHRS or None
        AHRS, or None for none.
    baro : Baro or None
        Barometric altimeter, or None for none.

    Raises
    ------
    SensorError
        If a sensor has the wrong type or all three are None.
    """

    _SLOTS: ClassVar[tuple[tuple[str, type[_Sensor]], ...]] = (
        ("gps", GPS), ("ahrs", AHRS), ("baro", Baro))

    def __init__(self, gps: GPS | None = None, ahrs: AHRS | None = None,
                 baro: Baro | None = None) -> None:
        given = {"gps": gps, "ahrs": ahrs, "baro": baro}
        for name, cls in self._SLOTS:
            if given[name] is not None and not isinstance(given[name], cls):
                raise SensorError(f"SensorSuite.{name}: expected a {cls.__name__} or None, got "
                                  f"{type(given[name]).__name__}")
        if all(s is None for s in given.values()):
            raise SensorError("SensorSuite: expected at least one sensor, got none")
        self._gps, self._ahrs, self._baro = gps, ahrs, baro
        self._t_last: float | None = None

    @classmethod
    def from_configs(cls, gps: GPSConfig | None = None, ahrs: AHRSConfig | None = None,
                     baro: BaroConfig | None = None, *, seed: SeedLike,
                     perfect: bool = False) -> SensorSuite:
        """Build the sensors from settings, each with its own generator spawned from ``seed``.

        Parameters
        ----------
        gps : GPSConfig or None
            GPS settings, or None for no GPS.
        ahrs : AHRSConfig or None
            AHRS settings, or None for no AHRS.
        baro : BaroConfig or None
            Barometer settings, or None for no barometer.
        seed : int or numpy.random.SeedSequence
            Suite seed; child ``i`` of ``SeedSequence(seed).spawn(3)`` seeds slot ``i``
            (GPS 0, AHRS 1, barometer 2) whether or not the other slots are filled.
        perfect : bool
            Build every sensor with ``perfect=True`` (exact values, same timing). Default False.

        Returns
        -------
        SensorSuite
            The suite, reset.
        """
        children = _seed_sequence(seed, "SensorSuite").spawn(len(cls._SLOTS))
        configs = {"gps": gps, "ahrs": ahrs, "baro": baro}
        sensors = {name: (None if configs[name] is None
                          else sensor_cls(configs[name], children[i], perfect=perfect))
                   for i, (name, sensor_cls) in enumerate(cls._SLOTS)}
        return cls(**sensors)  # type: ignore[arg-type]

    @classmethod
    def default(cls, seed: SeedLike, *, perfect: bool = False) -> SensorSuite:
        """GPS, AHRS and barometer with default settings.

        Parameters
        ----------
        seed : int or numpy.random.SeedSequence
            Suite seed, as in :meth:`from_configs`.
        perfect : bool
            Exact values with the same timing. Default False.

        Returns
        -------
        SensorSuite
            The suite, reset.
        """
        return cls.from_configs(GPSConfig(), AHRSConfig(), BaroConfig(), seed=seed,
                                perfect=perfect)

    @property
    def gps(self) -> GPS | None:
        """The GPS receiver, if any."""
        return self._gps

    @property
    def ahrs(self) -> AHRS | None:
        """The AHRS, if any."""
        return self._ahrs

    @property
    def baro(self) -> Baro | None:
        """The barometric altimeter, if any."""
        return self._baro

    @property
    def sensors(self) -> tuple[GPS | AHRS | Baro, ...]:
        """The sensors present, in slot order (GPS, AHRS, barometer)."""
        return tuple(s for s in (self._gps, self._ahrs, self._baro) if s is not None)

    def reset(self) -> None:
        """Return every sensor to its initial random state, empty queues and schedule start."""
        self._t_last = None
        for s in self.sensors:
            s.reset()

    def sample(self, t: float, x: Array) -> list[Measurement]:
        """Readings that become available at ``t``, given the true state ``x`` at ``t``.

        Call once per simulation step, at strictly increasing ``t``.

        Parameters
        ----------
        t : float
            Time, s; >= 0 and strictly greater than at the previous call since the last reset.
        x : (12,) array
            True state ``[pN, pE, pU, phi, theta, psi, u, v, w, p, q, r]`` at ``t``.

        Returns
        -------
        list of Measurement
            Possibly empty, sorted by ``t_valid`` (stable: slot order, then position before
            velocity and attitude before rates, among equal times).

        Raises
        ------
        SensorError
            If ``t`` is not finite, negative or not increasing, or ``x`` is not a finite 12-vector.
        """
        tf = _time(t, self._t_last, "SensorSuite.sample")
        xa = _state(x, "SensorSuite.sample")
        self._t_last = tf
        out: list[Measurement] = []
        for s in self.sensors:
            out.extend(s.sample(tf, xa))
        out.sort(key=lambda m: m.t_valid)
        return out

    def truth_bias(self) -> Array:
        """The AHRS's true gyro bias at its last sample, rad/s, body axes ``[p, q, r]``.

        Returns
        -------
        (3,) array
            A copy; zeros for a perfect AHRS.

        Raises
        ------
        SensorError
            If the suite has no AHRS.
        """
        if self._ahrs is None:
            raise SensorError("SensorSuite.truth_bias: expected a suite with an AHRS, got none")
        return self._ahrs.bias
