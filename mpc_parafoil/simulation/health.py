"""Health checks of a simulated state: divergence, the Euler-angle pitch singularity, the stall.

:class:`HealthChecks` judges the states of one model (``docs/robustness.md``), in this order:

* ``diverged``: a non-finite state, a body velocity above :data:`DIVERGENCE_SPEED` or a body
  rate above :data:`DIVERGENCE_RATE` (the velocity and rate states are found by their units);
* ``pitch_singularity``: an Euler pitch angle (:data:`PITCH_STATES`) within
  :data:`PITCH_MARGIN_DEG` of +-90 deg, where the 3-2-1 Euler rates are singular;
* ``stall``: the canopy airspeed (``model.air_data``, in the held wind) below a threshold.

:class:`~mpc_parafoil.simulation.simulate.Simulator` runs them on every new sample and hands on
:class:`Health` and the limits.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.model.base import ParafoilModel

__all__ = [
    "DIVERGENCE_RATE",
    "DIVERGENCE_SPEED",
    "PITCH_MARGIN_DEG",
    "PITCH_STATES",
    "Health",
    "HealthChecks",
]

Array = npt.NDArray[np.float64]

DIVERGENCE_SPEED = 300.0  # m/s, any body velocity component: no parafoil flies this fast
DIVERGENCE_RATE = 100.0  # rad/s, any body rate: a numerical blow-up, not a flight
PITCH_MARGIN_DEG = 1.0
"""deg: a pitch angle with ``|theta| >= 90 - PITCH_MARGIN_DEG`` ends the run
(``pitch_singularity``); there ``1 / cos(theta)`` in the Euler rates exceeds 57."""
PITCH_STATES: tuple[str, ...] = ("theta", "theta_p")
"""The 3-2-1 Euler pitch angles among the formulations' states (``ninedof``: canopy and
payload)."""


@dataclass(frozen=True)
class Health:
    """The outcome of the health checks of one state (:meth:`Simulator.health`).

    Attributes
    ----------
    status : str
        ``"ok"``, or the run-ending status: ``"diverged"``, ``"pitch_singularity"`` or
        ``"stall"`` (checked in that order).
    reason : str
        What failed, with the numbers (empty when ``ok``).
    """

    status: str = "ok"
    reason: str = ""

    @property
    def ok(self) -> bool:
        """Whether every check passed."""
        return self.status == "ok"


class HealthChecks:
    """The health checks of the states of one model.

    Parameters
    ----------
    model : ParafoilModel
        Whose states are judged (state names and units).
    stall_airspeed : float
        Canopy airspeed below which a state is ``stall``, m/s; 0 switches the check off.
    stall_note : str
        Where the threshold comes from, for the reason of a stall.
    air : casadi.Function
        ``model.air_data`` (or its compiled twin) for one state: ``(x, wind) -> airspeed, ...``.
    air_history : callable
        ``(X (M, nx), W (M, 3)) -> (M, 3)`` airspeed, alpha, beta of a block of states.
    """

    def __init__(self, model: ParafoilModel, stall_airspeed: float, stall_note: str,
                 air: ca.Function, air_history: Callable[[Array, Array], Array]) -> None:
        self.model = model
        self.stall_airspeed = stall_airspeed
        self.stall_note = stall_note
        self._air = air
        self._air_history = air_history
        # divergence is judged on the velocity and rate columns, found by their units
        self._speed_cols = [i for i, s in enumerate(model.state_units) if s == "m/s"]
        self._rate_cols = [i for i, s in enumerate(model.state_units) if s == "rad/s"]
        self._pitch_cols = [model.state_names.index(n) for n in PITCH_STATES
                            if n in model.state_names]
        self._pitch_limit = float(np.deg2rad(90.0 - PITCH_MARGIN_DEG))
        self._limits = [(np.array(cols), limit) for cols, limit in (
            (self._speed_cols, DIVERGENCE_SPEED), (self._rate_cols, DIVERGENCE_RATE)) if cols]

    def diverged(self, x: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """Divergence flags, one per row: a non-finite state, a velocity state above
        ``DIVERGENCE_SPEED`` (m/s) or a rate above ``DIVERGENCE_RATE`` (rad/s).

        Parameters
        ----------
        x : (nx,) or (M, nx) array
            States of the model; velocity and rate columns are those in m/s and rad/s.
        """
        block = np.atleast_2d(np.asarray(x, dtype=float))
        with np.errstate(invalid="ignore", over="ignore"):
            bad = ~np.all(np.isfinite(block), axis=1)
            for cols, limit in ((self._speed_cols, DIVERGENCE_SPEED),
                                (self._rate_cols, DIVERGENCE_RATE)):
                if cols:
                    bad |= np.abs(block[:, cols]).max(axis=1) > limit
        return np.asarray(bad, dtype=bool)

    def first_failure(self, block: Array, wind: Array) -> tuple[int, str, str] | None:
        """The first row of ``block`` (M, nx) failing a check, in the held wind (3,):
        ``(row, status, reason)``, or None.

        Parameters
        ----------
        block : (M, nx) array
            States of the model (SI units, rad); may be non-finite.
        wind : (3,) array
            Wind at the vehicle, north-east-up, m/s.
        """
        if len(block) == 1 and self._row_ok(block[0], wind):
            return None
        with np.errstate(invalid="ignore", over="ignore"):
            bad = self.diverged(block)
            pitch = np.zeros(len(block), dtype=bool)
            if self._pitch_cols:
                pitch = np.abs(block[:, self._pitch_cols]).max(axis=1) >= self._pitch_limit
            stall = np.zeros(len(block), dtype=bool)
            if self.stall_airspeed > 0.0:
                if len(block) == 1:  # one call of the Function, not of a map
                    airspeed = np.array([float(self._air(block[0], wind)[0])])
                else:
                    winds = np.broadcast_to(wind, (len(block), 3))
                    airspeed = self._air_history(block, winds)[:, 0]
                stall = airspeed < self.stall_airspeed
            hits = np.flatnonzero(bad | pitch | stall)
            if hits.size == 0:
                return None
            i = int(hits[0])
            if bad[i]:
                return i, "diverged", self._divergence(block[i])
            if pitch[i]:
                return i, "pitch_singularity", self._singularity(block[i])
            return i, "stall", (f"canopy airspeed {airspeed[i]:.3f} m/s below the stall "
                                f"threshold {self.stall_airspeed:.3f} m/s ({self.stall_note})")

    def _divergence(self, x: Array) -> str:
        """Why a diverged state diverged: its non-finite states, or the furthest beyond a limit."""
        names = self.model.state_names
        if not np.all(np.isfinite(x)):
            cols = [names[j] for j in np.flatnonzero(~np.isfinite(x))]
            return f"non-finite state ({', '.join(cols)})"
        over = [(abs(x[c]) / limit, c, limit, unit) for cols, limit, unit in (
            (self._speed_cols, DIVERGENCE_SPEED, "m/s"),
            (self._rate_cols, DIVERGENCE_RATE, "rad/s")) for c in cols]
        _, j, limit, unit = max(over)  # the column furthest beyond its limit
        return f"|{names[j]}| = {abs(x[j]):.4g} {unit} above {limit:g} {unit}"

    def _singularity(self, x: Array) -> str:
        """The pitch angle nearest the Euler-angle singularity, with its margin."""
        j = max(self._pitch_cols, key=lambda c: abs(x[c]))
        return (f"|{self.model.state_names[j]}| = {np.rad2deg(abs(x[j])):.3f} deg, within "
                f"{PITCH_MARGIN_DEG:g} deg of the Euler-angle singularity at 90 deg")

    def _row_ok(self, x: Array, wind: Array) -> bool:
        """The checks of :meth:`first_failure` for one finite-or-not state, fast when it passes."""
        a = np.abs(x)
        if not np.isfinite(a).all():
            return False
        for idx, limit in self._limits:
            if a[idx].max() > limit:
                return False
        if self._pitch_cols and a[self._pitch_cols].max() >= self._pitch_limit:
            return False
        return self.stall_airspeed <= 0.0 or float(self._air(x, wind)[0]) >= self.stall_airspeed
