"""The Slegers-Costello reduced lateral model from flight logs: gain, time constant, delay.

The heading MPC (:class:`~mpc_parafoil.control.lmpc.LinearMPC`) rests on the yaw-rate response to
the asymmetric brake. :func:`fit_lateral` fits it directly from logs as first order plus dead
time,

.. math:: T \\dot r(t) = -r(t) + K \\delta_a(t - \\tau_d) + r_0,

on the measured body yaw rate ``r`` against the commanded ``delta_a`` (exact discretization over
each row; ``K`` in rad/s per unit ``delta_a``, ``T`` and ``tau_d`` in s, ``r_0`` the offset of
gyro bias and rigging asymmetry). The delay is chosen on the row grid by least squares, ``K``,
``T`` and ``r_0`` by Gauss-Newton (scipy ``least_squares``) at each delay.

:func:`lateral_linear_model` turns a fit into the 4-state model ``[phi, psi, p, r]`` the MPC
takes: ``r`` as fitted with the delay folded into the lag (``T + tau_d``, the first-order model
with the same steady gain and the same mean delay), ``psi' = r``, and the roll of the
coordinated turn ``phi -> V r / g`` followed critically damped at that lag; ``V`` is the log's
mean airspeed (ground speed when no airspeed is logged). The MPC's default weights do not use
``phi``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares

from mpc_parafoil.analysis.linearize import LinearModel
from mpc_parafoil.errors import IdentificationError
from mpc_parafoil.identification.logfile import FlightLogData

__all__ = ["LateralFit", "fit_lateral", "lateral_linear_model", "lateral_mpc", "simulate_rate"]

Array = npt.NDArray[np.float64]
GRAVITY = 9.81  # m/s^2, for the coordinated-turn roll only


@dataclass(frozen=True)
class LateralFit:
    """First-order-plus-dead-time yaw-rate response to ``delta_a``.

    Attributes
    ----------
    gain : float
        Steady yaw rate per unit ``delta_a``, rad/s.
    time_constant : float
        Lag, s.
    delay : float
        Dead time, s.
    offset : float
        Steady yaw rate at ``delta_a = 0``, rad/s.
    rms : float
        RMS of the yaw-rate error of the fit, rad/s.
    airspeed : float
        Mean airspeed (or ground speed) of the logs, m/s.
    samples : int
        Yaw-rate samples used.
    """

    gain: float
    time_constant: float
    delay: float
    offset: float
    rms: float
    airspeed: float
    samples: int


def simulate_rate(t: Array, da: Array, gain: float, time_constant: float, delay: float,
                  offset: float, r0: float) -> Array:
    """The model's yaw rate at ``t`` (s) for commands ``da`` held over each row, from ``r0``."""
    shifted = np.interp(t - delay, t, da, left=da[0])
    r = np.empty_like(t)
    r[0] = r0
    a = np.exp(-np.diff(t) / max(time_constant, 1e-6))
    drive = gain * shifted[:-1] + offset
    for k in range(len(t) - 1):
        r[k + 1] = a[k] * r[k] + (1.0 - a[k]) * drive[k]
    return r


def _fit_at(logs: Sequence[FlightLogData], delay: float, x0: Array) -> tuple[Array, float, int]:
    def resid(p: Array) -> Array:
        out = []
        for log in logs:
            r = log.channel("r")
            ok = np.isfinite(r)
            first = float(r[ok][0])
            model = simulate_rate(log.t, log.commands[:, 1], p[0], p[1], delay, p[2], first)
            out.append(model[ok] - r[ok])
        return np.concatenate(out)

    sol = least_squares(resid, x0, bounds=([-np.inf, 1e-3, -np.inf], [np.inf, 30.0, np.inf]))
    res = sol.fun
    return sol.x, float(np.sqrt(np.mean(res**2))), int(res.size)


def fit_lateral(logs: Sequence[FlightLogData], max_delay: float = 1.0) -> LateralFit:
    """Fit :class:`LateralFit` to the yaw rate of ``logs`` (see the module).

    Raises
    ------
    IdentificationError
        If no log has yaw-rate samples or ``delta_a`` never moves.
    """
    use = [log for log in logs if np.isfinite(log.channel("r")).sum() > 10]
    if not use:
        raise IdentificationError("lateral fit: expected logs with yaw-rate samples (column "
                                  "'r'), got none")
    if max(float(np.ptp(log.commands[:, 1])) for log in use) < 1e-6:
        raise IdentificationError("lateral fit: expected a log in which delta_a changes, got "
                                  "constant commands")
    dt = float(np.median(np.diff(use[0].t)))
    best: tuple[float, Array, float, int] | None = None
    x0 = np.array([0.5, 0.5, 0.0])
    for k in range(int(max_delay / dt) + 1):
        p, rms, n = _fit_at(use, k * dt, x0)
        if best is None or rms < best[2]:
            best = (k * dt, p, rms, n)
        x0 = p
    assert best is not None
    delay, p, rms, n = best
    speeds = []
    for log in use:
        a = log.channel("airspeed")
        if np.isfinite(a).any():
            speeds.append(float(np.nanmean(a)))
        else:
            speeds.append(float(np.nanmean(np.hypot(log.channel("vN"), log.channel("vE")))))
    return LateralFit(gain=float(p[0]), time_constant=float(p[1]), delay=float(delay),
                      offset=float(p[2]), rms=rms, airspeed=float(np.mean(speeds)), samples=n)


def lateral_linear_model(fit: LateralFit, vehicle: str = "identified") -> LinearModel:
    """The continuous ``[phi, psi, p, r]`` model of a fit, for ``LinearMPC(lateral=...)``."""
    te = fit.time_constant + fit.delay
    if not (math.isfinite(te) and te > 0.0):
        raise IdentificationError(f"lateral model: expected a positive lag, got {te!r} s")
    k_phi = fit.airspeed / GRAVITY
    A = np.array([[0.0, 0.0, 1.0, 0.0],
                  [0.0, 0.0, 0.0, 1.0],
                  [-1.0 / te**2, 0.0, -2.0 / te, k_phi / te**2],
                  [0.0, 0.0, 0.0, -1.0 / te]])
    B = np.array([[0.0], [0.0], [0.0], [fit.gain / te]])
    return LinearModel(A=A, B=B, E=np.zeros((4, 3)), state_names=("phi", "psi", "p", "r"),
                       input_names=("delta_a",), x0=np.zeros(4), u0=np.zeros(1),
                       xdot0=np.zeros(4), axes="body", formulation="identified",
                       vehicle=vehicle, meta={"gain": fit.gain, "time_constant": fit.time_constant,
                                              "delay": fit.delay, "airspeed": fit.airspeed})


def lateral_mpc(fit: LateralFit, model: object, settings: object = None) -> object:
    """A :class:`~mpc_parafoil.control.lmpc.LinearMPC` designed on the fitted lateral model.

    Parameters
    ----------
    fit : LateralFit
        The fit.
    model : ParafoilModel
        The design model the controller is attached to (its lateral model is not used).
    settings : LinearMPCSettings, optional
        The MPC's settings.
    """
    from mpc_parafoil.control.lmpc import LinearMPC

    return LinearMPC(model, settings, lateral=lateral_linear_model(fit))  # type: ignore[arg-type]
