"""What a flight recorded and how it scores: :class:`FlightLog`, :class:`FlightEnd`, the
:class:`FlightRecorder` that builds the log sample by sample, and :func:`flight_metrics`.

The closed loop itself is :func:`mpc_parafoil.flight.loop.fly`; this module knows nothing of
plants, estimators or autopilots beyond the values it is handed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np
import numpy.typing as npt

from mpc_parafoil.control.base import Fallback
from mpc_parafoil.simulation.trajectory import FAILURE_STATUSES

__all__ = ["FlightEnd", "FlightLog", "FlightRecorder", "facade_distance", "flight_metrics"]

Array = npt.NDArray[np.float64]


class FlightEnd(StrEnum):
    """Why a flight ended (a ``str``: compares and serializes as its value)."""

    GROUND = "ground"
    FACADE = "facade"
    TIME = "time"
    DIVERGED = "diverged"
    PITCH_SINGULARITY = "pitch_singularity"
    STALL = "stall"

    @property
    def failed(self) -> bool:
        """Whether the flight ended on a failed health check (no miss distance)."""
        return self.value in FAILURE_STATUSES


@dataclass
class FlightLog:
    """Everything a flight recorded (plant-rate, navigation-rate and autopilot-rate series).

    Attributes
    ----------
    t, x, u_cmd, u, wind, saturated : arrays
        Plant-rate time (s), true state (12 columns: the plant's ``rigid6`` view when the plant
        has another state vector), held command, applied deflection, wind (NEU m/s) and
        actuator saturation flags per channel.
    est_t, est_x, est_wind : arrays
        Navigation-rate time, estimated state and wind.
    ctrl_t : array
        Autopilot-rate time.
    solve_time, iterations : arrays
        Per autopilot step: wall time of both channels' controllers (s), lateral iterations.
    status, fallback : list of str
        Per autopilot step: lateral solver status and fallback kind.
    references : dict of arrays
        Per autopilot step, the named references of :class:`AutopilotOutput`.
    end : FlightEnd
        Why the flight ended: ``ground``, ``facade``, ``time``, or a failure of
        :data:`~mpc_parafoil.simulation.trajectory.FAILURE_STATUSES` (``diverged``,
        ``pitch_singularity``, ``stall``), after which the log stops at the last good sample.
    meta : dict
        Autopilot, vehicle, seeds and settings, for the record.
    plant_x : array or None
        Plant-rate full plant state, ``(N, plant.nx)``, when the plant's state vector is not
        the design model's (``ninedof`` flown by a ``rigid6`` design); ``None`` otherwise, when
        ``x`` is the plant state.
    end_reason : str
        ``end`` in words, with the numbers and the time.
    """

    t: Array
    x: Array
    u_cmd: Array
    u: Array
    wind: Array
    saturated: npt.NDArray[np.bool_]
    est_t: Array
    est_x: Array
    est_wind: Array
    ctrl_t: Array
    solve_time: Array
    iterations: Array
    status: list[str]
    fallback: list[str]
    references: dict[str, Array]
    end: FlightEnd
    meta: dict[str, Any] = field(default_factory=dict)
    plant_x: Array | None = None
    end_reason: str = ""


class FlightRecorder:
    """Collects a flight's samples and builds its :class:`FlightLog`.

    Plant-rate samples (:meth:`plant`), navigation-rate estimates (:meth:`navigation`) and
    autopilot steps (:meth:`control`) are appended as they come; :meth:`log` stacks them.
    """

    def __init__(self) -> None:
        self.t: list[float] = []
        self.x: list[Array] = []
        self.plant_x: list[Array] = []
        self.u_cmd: list[Array] = []
        self.u: list[Array] = []
        self.wind: list[Array] = []
        self.saturated: list[Any] = []
        self.est_t: list[float] = []
        self.est_x: list[Array] = []
        self.est_wind: list[Array] = []
        self.ctrl_t: list[float] = []
        self.solve_time: list[float] = []
        self.iterations: list[int] = []
        self.status: list[str] = []
        self.fallback: list[str] = []
        self.references: dict[str, list[float]] = {}

    def plant(self, t: float, x: Array, xp: Array, u_cmd: Array, u: Array, wind: Array,
              saturated: Any) -> None:
        """One plant-rate sample: time (s), the design model's view of the state, the plant
        state, the held command, the applied deflection, the plant's wind (NEU m/s) and the
        actuator's saturation flags (copies are kept of ``x``, ``xp`` and ``u_cmd``)."""
        self.t.append(t)
        self.x.append(x.copy())
        self.plant_x.append(xp.copy())
        self.u_cmd.append(u_cmd.copy())
        self.u.append(u)
        self.wind.append(wind)
        self.saturated.append(saturated)

    def navigation(self, t: float, x: Array, wind: Array) -> None:
        """One navigation-rate estimate: time (s), state and wind (NEU m/s)."""
        self.est_t.append(t)
        self.est_x.append(x)
        self.est_wind.append(wind)

    def control(self, t: float, output: Any) -> None:
        """One autopilot step (an :class:`~mpc_parafoil.flight.loop.AutopilotOutput`) at ``t`` s."""
        lat, lon = output.lateral, output.longitudinal
        self.ctrl_t.append(t)
        self.solve_time.append(lat.solve_time + (lon.solve_time if lon is not lat else 0.0))
        self.iterations.append(lat.iterations)
        self.status.append(lat.status.value)
        fb = lat.fallback if lat.fallback is not Fallback.NONE else lon.fallback
        self.fallback.append(fb.value)
        for key, value in output.references.items():
            self.references.setdefault(key, []).append(float(value))

    def log(self, end: FlightEnd, reason: str, meta: dict[str, Any],
            plant_nx: int | None) -> FlightLog:
        """The :class:`FlightLog` of what was recorded.

        Parameters
        ----------
        end : FlightEnd
            Why the flight ended; ``reason`` says it in words.
        reason : str
            The end in words, with the numbers and the time.
        meta : dict
            Autopilot, vehicle, rates, for the record.
        plant_nx : int or None
            The plant's states when they are not the design model's (``plant_x`` kept), else
            ``None``.
        """
        n_ref = len(self.ctrl_t)
        return FlightLog(
            t=np.array(self.t), x=np.array(self.x), u_cmd=np.array(self.u_cmd),
            u=np.array(self.u), wind=np.array(self.wind),
            saturated=np.array(self.saturated, dtype=bool).reshape(-1, 2),
            est_t=np.array(self.est_t), est_x=np.array(self.est_x).reshape(-1, 12),
            est_wind=np.array(self.est_wind).reshape(-1, 3), ctrl_t=np.array(self.ctrl_t),
            solve_time=np.array(self.solve_time), iterations=np.array(self.iterations),
            status=self.status, fallback=self.fallback,
            references={k: np.array(v[:n_ref]) for k, v in self.references.items()},
            end=end, meta=meta,
            plant_x=(np.array(self.plant_x).reshape(-1, plant_nx) if plant_nx is not None
                     else None),
            end_reason=reason,
        )


def facade_distance(position: Array, target: Any) -> float:
    """Signed horizontal distance in front of a window's facade (positive outside), m."""
    n = math.radians(target.normal_deg)
    n_hat = np.array([math.cos(n), math.sin(n)])
    return float((position[:2] - np.asarray(target.centre, float)[:2]) @ n_hat)


def _crossing(log: FlightLog, target: Any) -> tuple[Array, bool]:
    """Where the path crosses the facade plane (interpolated), and whether it did."""
    d = np.array([facade_distance(p, target) for p in log.x])
    idx = np.flatnonzero((d[:-1] > 0.0) & (d[1:] <= 0.0))
    if idx.size == 0:
        i = int(np.argmin(np.abs(d)))
        return log.x[i, :3], False
    i = int(idx[0])
    s = d[i] / (d[i] - d[i + 1])
    return log.x[i, :3] + s * (log.x[i + 1, :3] - log.x[i, :3]), True


def flight_metrics(log: FlightLog, target: Any = None) -> dict[str, Any]:
    """Scores of a flight.

    Parameters
    ----------
    log : FlightLog
        From :func:`fly`.
    target : optional
        A ground target (``position``) or a window target (``centre``, ``normal_deg``,
        ``width``, ``height``).

    Returns
    -------
    dict
        ``miss_distance_m`` (horizontal touchdown error for a ground target; distance from the
        window centre where the facade plane is crossed for a window), ``window_lateral_error_m``
        (positive right of the approach, seen from outside looking in), ``window_vertical_error_m``
        (positive above the centre), ``through_window``, ``cross_track_rms_m`` (when the
        autopilot logged ``cross_track``), ``effort_da`` (mean ``|delta_a|``), ``effort_rate``
        (RMS brake rate, 1/s), ``saturation_fraction``, ``mean_solve_time_ms``,
        ``max_solve_time_ms``, ``fallback_count``, ``flight_time_s``, ``end``. A flight that
        ended in a failure (``end`` in :data:`~mpc_parafoil.simulation.trajectory.FAILURE_STATUSES`)
        is not scored against the target: its miss distance and window errors are NaN and
        ``through_window`` (and ``crossed_facade``) false.
    """
    out: dict[str, Any] = {"end": log.end, "flight_time_s": float(log.t[-1] - log.t[0])}
    nan = float("nan")
    out.update({"miss_distance_m": nan, "window_lateral_error_m": nan,
                "window_vertical_error_m": nan, "through_window": False})
    if log.end in FAILURE_STATUSES:
        if target is not None and hasattr(target, "normal_deg"):
            out["crossed_facade"] = False
    elif target is not None and hasattr(target, "normal_deg"):
        point, crossed = _crossing(log, target)
        c = np.asarray(target.centre, float)
        n = math.radians(target.normal_deg)
        e_hat = np.array([math.sin(n), -math.cos(n)])  # right of the approach, looking in
        lat = float((point[:2] - c[:2]) @ e_hat)
        vert = float(point[2] - c[2])
        out["window_lateral_error_m"] = lat
        out["window_vertical_error_m"] = vert
        out["miss_distance_m"] = float(math.hypot(lat, vert)) if crossed else \
            float(np.linalg.norm(point - c))
        out["through_window"] = bool(crossed and abs(lat) <= target.width / 2
                                     and abs(vert) <= target.height / 2)
        out["crossed_facade"] = bool(crossed)
    elif target is not None:
        p = np.asarray(target.position, float)
        out["miss_distance_m"] = float(np.linalg.norm(log.x[-1, :2] - p[:2]))
    if "cross_track" in log.references and log.references["cross_track"].size:
        out["cross_track_rms_m"] = float(np.sqrt(np.mean(log.references["cross_track"] ** 2)))
    dt = np.diff(log.t)
    rate = np.diff(log.u, axis=0) / dt[:, None] if dt.size else np.zeros((0, 2))
    out["effort_da"] = float(np.mean(np.abs(log.u[:, 1])))
    out["effort_rate"] = float(np.sqrt(np.mean(rate**2))) if rate.size else 0.0
    out["saturation_fraction"] = float(np.mean(np.any(log.saturated, axis=1)))
    st = log.solve_time * 1e3
    out["mean_solve_time_ms"] = float(st.mean()) if st.size else 0.0
    out["max_solve_time_ms"] = float(st.max()) if st.size else 0.0
    out["fallback_count"] = int(sum(f != Fallback.NONE.value for f in log.fallback))
    return out
