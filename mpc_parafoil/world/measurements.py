"""Navigation measurements: the reading type and the noise-free measurement model ``h(x)``.

A :class:`Measurement` is one delivered reading (kind, validity and delivery times, value, claimed
1-sigma, frame and units). :func:`measurement_model` is the noise-free ``h(x)`` of each kind in
:data:`MEASUREMENT_KINDS`, numeric or symbolic (CasADi), shared by the simulated sensors of
:mod:`mpc_parafoil.world.sensors` (which add noise, bias and latency to it) and the estimators of
:mod:`mpc_parafoil.world.navigation` (which linearize it); :func:`wrap_angle` wraps headings and
heading innovations to ``[-pi, pi)``. :mod:`mpc_parafoil.world.sensors` re-exports these names. See
``docs/navigation.md``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import SensorError
from mpc_parafoil.frames import dcm_body_from_ned, neu_from_ned
from mpc_parafoil.world._sensor_common import NX, _fail, _scalar, _state

__all__ = [
    "MEASUREMENT_KINDS",
    "Measurement",
    "MeasurementKind",
    "measurement_model",
    "wrap_angle",
]

Array = npt.NDArray[np.float64]
MeasurementKind = Literal[
    "gps_position", "gps_velocity", "ahrs_attitude", "ahrs_rates", "baro_altitude"
]
MEASUREMENT_KINDS: tuple[str, ...] = (
    "gps_position", "gps_velocity", "ahrs_attitude", "ahrs_rates", "baro_altitude"
)


# --------------------------------------------------------------------------- measurements
@dataclass(frozen=True, eq=False)
class Measurement:
    """One delivered sensor reading.

    Attributes
    ----------
    kind : {"gps_position", "gps_velocity", "ahrs_attitude", "ahrs_rates", "baro_altitude"}
        What was measured.
    t_valid : float
        Time the reading refers to, s.
    t_available : float
        Time it is delivered, s: ``t_valid + latency``.
    value : (n,) array
        The reading, in ``units`` and ``frame``; read-only.
    sigma : (n,) array
        1-sigma white noise the sensor claims for each component (for the estimator's ``R``), same
        units; read-only. It is the configured value even for a ``perfect`` sensor, and it does not
        include the gyro bias.
    frame : str
        Frame and component order of ``value``.
    units : str
        Units of ``value`` and ``sigma``.

    Notes
    -----
    Compared by identity (``eq=False``): two readings with equal numbers are still two readings.
    """

    kind: MeasurementKind
    t_valid: float
    t_available: float
    value: Array
    sigma: Array
    frame: str
    units: str

    def __post_init__(self) -> None:
        if self.kind not in MEASUREMENT_KINDS:
            raise _fail("Measurement", "kind", f"one of {MEASUREMENT_KINDS}", self.kind)
        try:
            value = np.array(self.value, dtype=float).reshape(-1)
            sigma = np.array(self.sigma, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise SensorError(f"Measurement: expected numeric value and sigma, got {exc}") from exc
        if value.shape != sigma.shape:
            raise SensorError(f"Measurement: expected value and sigma of the same shape, got "
                              f"{value.shape} and {sigma.shape}")
        t_valid = _scalar("Measurement", "t_valid", self.t_valid, "s")
        t_available = _scalar("Measurement", "t_available", self.t_available, "s")
        if t_available < t_valid:
            raise _fail("Measurement", "t_available", f"a time >= t_valid = {t_valid} s",
                        self.t_available)
        value.flags.writeable = False
        sigma.flags.writeable = False
        object.__setattr__(self, "value", value)
        object.__setattr__(self, "sigma", sigma)
        object.__setattr__(self, "t_valid", t_valid)
        object.__setattr__(self, "t_available", t_available)


def wrap_angle(angle: float | Array) -> float | Array:
    """Wrap an angle to ``[-pi, pi)``, rad; values already in range are returned unchanged.

    Parameters
    ----------
    angle : float or array
        Angle(s), rad.

    Returns
    -------
    float or array
        The same angle(s) in ``[-pi, pi)``; bit-identical where the input was in range.
    """
    a = np.asarray(angle, dtype=float)
    wrapped = np.where((a >= -math.pi) & (a < math.pi), a, np.mod(a + math.pi, 2 * math.pi)
                       - math.pi)
    return float(wrapped) if wrapped.ndim == 0 else wrapped


def _symbolic_model(kind: str, x: Any) -> Any:
    if kind == "gps_position":
        return x[0:3]
    if kind == "gps_velocity":
        return neu_from_ned(dcm_body_from_ned(x[3], x[4], x[5]).T @ x[6:9])
    if kind == "ahrs_attitude":
        return x[3:6]
    if kind == "ahrs_rates":
        return x[9:12]
    return x[2]


@functools.cache
def _model_function(kind: str) -> ca.Function:
    x = ca.SX.sym("x", NX)
    return ca.Function(f"h_{kind}", [x], [_symbolic_model(kind, x)], ["x"], ["y"])


def measurement_model(kind: str, x: Any) -> Any:
    """Noise-free measurement ``h(x)`` of a kind: the function the sensors add noise to.

    Parameters
    ----------
    kind : str
        One of :data:`MEASUREMENT_KINDS`.
    x : (12,) array or CasADi SX/MX column
        State ``[pN, pE, pU, phi, theta, psi, u, v, w, p, q, r]``.

    Returns
    -------
    (n,) array or CasADi expression
        Numbers for numbers, a CasADi expression for a CasADi symbol. ``gps_position`` is ``x[0:3]``
        (NEU, m); ``gps_velocity`` is ``[1, 1, -1] * (C_bi.T @ [u, v, w])`` (NEU, m/s);
        ``ahrs_attitude`` is ``x[3:6]`` with ``psi`` *not* wrapped; ``ahrs_rates`` is ``x[9:12]``
        without gyro bias; ``baro_altitude`` is ``[pU]`` without the barometer bias.

    Raises
    ------
    SensorError
        If ``kind`` is unknown or ``x`` is not a finite 12-vector.
    """
    if kind not in MEASUREMENT_KINDS:
        raise SensorError(f"measurement_model: expected kind in {MEASUREMENT_KINDS}, got {kind!r}")
    if isinstance(x, ca.SX | ca.MX):
        if x.shape != (NX, 1):
            raise SensorError(f"measurement_model: expected a {NX} x 1 state, got {x.shape}")
        return _symbolic_model(kind, x)
    return _model_function(kind).call([_state(x, "measurement_model")])[0].full().reshape(-1)
