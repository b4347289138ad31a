"""The data side of the output-error problem: segments, weights and the initial guess.

Each log is cut into shooting segments of about ``segment_s`` seconds (never across logs). The
start state of every segment is initialized from the log itself (position, velocity, attitude
and rates at that row, interpolated over missing samples; body velocity from the GPS ground
velocity minus the wind guess), which is what makes multiple shooting converge from a poor
parameter guess. The wind guess of a log is the centre of the circle its horizontal ground
velocity draws in a turn (``|v - w| = V_air``, a linear least-squares fit); zero when the log
does not turn enough to tell.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import IdentificationError
from mpc_parafoil.frames import dcm_body_from_ned
from mpc_parafoil.identification.logfile import FlightLogData
from mpc_parafoil.identification.parametric import CHANNELS
from mpc_parafoil.model.vehicle import Vehicle

__all__ = ["DEFAULT_SIGMA", "Segment", "initial_states", "make_segments", "wind_guess"]

Array = npt.NDArray[np.float64]
_DEG = np.pi / 180.0
#: Starting 1-sigma of each channel (the defaults of mpc_parafoil.world.sensors; airspeed assumed).
DEFAULT_SIGMA = np.array([2.0, 2.0, 3.0, 0.1, 0.1, 0.2, 0.1 * _DEG, 0.1 * _DEG, 0.5 * _DEG,
                          0.1 * _DEG, 0.1 * _DEG, 0.1 * _DEG, 0.3])
_PSI = CHANNELS.index("psi")


@dataclass(frozen=True)
class Segment:
    """Rows ``start .. stop`` (inclusive) of log ``log``; ``stop - start`` steps."""

    log: int
    start: int
    stop: int


def make_segments(logs: Sequence[FlightLogData], segment_s: float) -> list[Segment]:
    """Cut each log into segments of about ``segment_s`` seconds (the last one absorbs the rest).

    Raises
    ------
    IdentificationError
        If a log is shorter than one second.
    """
    out: list[Segment] = []
    for i, log in enumerate(logs):
        if log.t[-1] - log.t[0] < 1.0:
            raise IdentificationError(f"{log.name}: expected a log of at least 1 s, got "
                                      f"{log.t[-1] - log.t[0]:.3g} s")
        dt = float(np.median(np.diff(log.t)))
        rows = max(1, round(segment_s / dt))
        starts = list(range(0, log.n - 1, rows))
        if len(starts) > 1 and log.n - 1 - starts[-1] < rows // 2:
            starts.pop()  # a short tail joins the previous segment
        stops = [*starts[1:], log.n - 1]
        out.extend(Segment(i, a, b) for a, b in zip(starts, stops, strict=True))
    return out


def _interp(t: Array, values: Array, at: Array) -> Array:
    ok = np.isfinite(values)
    if not np.any(ok):
        return np.zeros_like(at)
    return np.interp(at, t[ok], values[ok])


def wind_guess(log: FlightLogData) -> Array:
    """Horizontal wind guess, NEU m/s (the up component is 0), from the ground-velocity circle."""
    vn, ve = log.channel("vN"), log.channel("vE")
    ok = np.isfinite(vn) & np.isfinite(ve)
    if ok.sum() < 10:
        return np.zeros(3)
    v = np.column_stack([vn[ok], ve[ok]])
    heading = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
    if np.ptp(heading) < np.pi:  # less than half a turn: the centre is not determined
        return np.zeros(3)
    A = np.column_stack([2.0 * v, np.ones(len(v))])
    sol, *_ = np.linalg.lstsq(A, (v**2).sum(axis=1), rcond=None)
    return np.array([sol[0], sol[1], 0.0])


def initial_states(log: FlightLogData, rows: Sequence[int], wind: Array,
                   vehicle: Vehicle) -> Array:
    """Start states ``z = [x (12); delta_s; delta_a]`` at ``rows`` from the log's measurements.

    The brake deflections come from running the vehicle's actuator on the commands from the
    first row (deflection = command there).
    """
    from mpc_parafoil.world.actuator import Actuator

    t = log.t
    at = t[list(rows)]
    ch = {c: log.channel(c) for c in CHANNELS}
    psi = ch["psi"].copy()
    ok = np.isfinite(psi)
    psi[ok] = np.unwrap(psi[ok])
    vals = {c: _interp(t, psi if c == "psi" else ch[c], at) for c in CHANNELS}
    act = Actuator(vehicle.actuator, float(np.median(np.diff(t))), log.commands[0])
    defl = np.empty((log.n, 2))
    defl[0] = act.u
    for k in range(1, max(rows) + 1):
        defl[k] = act.step(log.commands[k - 1]).u
    Z = np.zeros((len(at), 14))
    for j, k in enumerate(rows):
        phi, theta, psi_k = vals["phi"][j], vals["theta"][j], vals["psi"][j]
        v_ned = np.array([vals["vN"][j] - wind[0], vals["vE"][j] - wind[1],
                          -(vals["vU"][j] - wind[2])])
        c_bi = np.asarray(dcm_body_from_ned(phi, theta, psi_k), dtype=float)
        v_air = c_bi @ v_ned
        if not v_air[0] > 1.0:  # no usable velocity: a nominal glide
            v_air = np.array([7.0, 0.0, 2.0])
        w_ned = np.array([wind[0], wind[1], -wind[2]])
        Z[j, :12] = [vals["pN"][j], vals["pE"][j], vals["pU"][j], phi, theta, psi_k,
                     *(v_air + c_bi @ w_ned), vals["p"][j], vals["q"][j], vals["r"][j]]
        Z[j, 12:] = defl[k]
    return Z
