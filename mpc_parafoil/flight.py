"""The closed loop: plant, actuators, sensors, navigation and an autopilot, and its metrics.

:func:`fly` integrates the plant at its own step (10 ms by default) and runs the navigation and the
autopilot at theirs, each sampled and held (zero-order hold) in between:

* every plant step: sensors sample the true state, the actuator moves towards the held command,
  the plant advances one RK4 step in the wind;
* every navigation step: the estimator (or :class:`~mpc_parafoil.navigation.PerfectNavigation`)
  fuses what the sensors delivered, with the mean deflection applied since its last step;
* every autopilot step: the autopilot turns the estimate into a new command.

The run ends at the ground, after crossing a window's facade plane, at ``t_max``, or when the
plant fails a health check of :meth:`~mpc_parafoil.simulate.Simulator.health` (``diverged``,
``pitch_singularity``, ``stall``) or the autopilot gives a non-finite command (``diverged``);
the :class:`FlightLog` then ends at the last good sample. It holds everything and
:func:`flight_metrics` scores it (a failed flight has no miss distance).

The plant may be another model than the one the autopilot and the estimator were designed on
(``plant=``), e.g. the two-body ``ninedof`` flown by a ``rigid6`` design. The loop then sees the
plant only through its ``rigid6`` view, :meth:`~mpc_parafoil.model.ParafoilModel.to_rigid6`
(system mass centre, payload attitude and rates, where the sensors sit): sensors, perfect
navigation, the wind lookup, the ground and facade stops, the logged ``x`` and the metrics all
use it, and ``FlightLog.plant_x`` keeps the full plant state.

Faults (``faults=``, :mod:`mpc_parafoil.faults`) act on the plant side only: a scaled vehicle,
a slowed or stuck actuator, a gust in the plant's wind, withheld or corrupted sensor readings (or,
with perfect navigation, a corrupted estimate). The design model, the autopilot and the
estimator are not told. ``FlightLog.wind`` is the wind the plant flew in (gust included); the
navigation is given the wind without the gust. With no faults the loop is the fault-free one,
number for number.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from mpc_parafoil.actuator import Actuator
from mpc_parafoil.control.base import Fallback, StepResult
from mpc_parafoil.errors import SimulationError
from mpc_parafoil.faults import Fault, FaultInjector
from mpc_parafoil.model import TWO_BODY_FORMULATIONS, ParafoilModel
from mpc_parafoil.navigation import Estimate, Navigation, PerfectNavigation
from mpc_parafoil.simulate import Simulator, wind_function
from mpc_parafoil.trajectory import FAILURE_STATUSES

__all__ = ["Autopilot", "AutopilotOutput", "FlightLog", "flight_metrics", "fly"]

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class AutopilotOutput:
    """One autopilot step.

    Attributes
    ----------
    command : (2,) array
        ``[delta_s, delta_a]`` to hold until the next step.
    lateral, longitudinal : StepResult
        The results of the two channels' controllers (the same object for a MIMO law).
    references : dict
        Named reference and error values for the log (SI units, rad).
    """

    command: Array
    lateral: StepResult
    longitudinal: StepResult
    references: dict[str, float] = field(default_factory=dict)


class Autopilot(Protocol):
    """Guidance plus control: from an estimate to a brake command, at its own rate."""

    name: str
    dt: float

    def reset(self) -> None:
        """Forget any state from a previous flight."""
        ...

    def step(self, t: float, estimate: Estimate) -> AutopilotOutput:
        """The command for the next ``dt`` seconds."""
        ...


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
    end : str
        Why the flight ended: ``ground``, ``facade``, ``time``, or a failure of
        :data:`~mpc_parafoil.trajectory.FAILURE_STATUSES` (``diverged``, ``pitch_singularity``,
        ``stall``), after which the log stops at the last good sample.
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
    end: str
    meta: dict[str, Any] = field(default_factory=dict)
    plant_x: Array | None = None
    end_reason: str = ""


def _plant_view(plant: ParafoilModel, model: ParafoilModel) -> Callable[[Array], Array] | None:
    """The map from the plant state to the design model's, ``None`` when they are the same."""
    if plant.nx == model.nx:
        if plant.state_names != model.state_names:
            raise SimulationError(f"plant: expected the states {list(model.state_names)} of the "
                                  f"design model, got {list(plant.state_names)}")
        return None
    if model.nx != 12 or plant.formulation not in TWO_BODY_FORMULATIONS:
        raise SimulationError(
            f"plant: expected the design model's states, or a two-body plant "
            f"{list(TWO_BODY_FORMULATIONS)} with a 12-state design model, got the design "
            f"{model.formulation} ({model.nx} states) and the plant {plant.formulation} "
            f"({plant.nx} states)")
    from mpc_parafoil.dynamics.ninedof import rigid6_view

    return rigid6_view(plant.vehicle)  # = plant.to_rigid6, with the mass split done once


def _facade_distance(position: Array, target: Any) -> float:
    """Signed horizontal distance in front of a window's facade (positive outside), m."""
    n = math.radians(target.normal_deg)
    n_hat = np.array([math.cos(n), math.sin(n)])
    return float((position[:2] - np.asarray(target.centre, float)[:2]) @ n_hat)


def fly(
    model: ParafoilModel,
    autopilot: Autopilot,
    x0: npt.ArrayLike,
    *,
    wind: Any = None,
    navigation: Navigation | None = None,
    sensors: Any = None,
    target: Any = None,
    plant_dt: float = 0.01,
    nav_dt: float = 0.05,
    t_max: float = 300.0,
    stop_altitude: float = 0.0,
    actuator: Actuator | None = None,
    plant: ParafoilModel | None = None,
    faults: Sequence[Fault] | None = None,
) -> FlightLog:
    """Fly one closed-loop drop (see the module docstring).

    Parameters
    ----------
    model : ParafoilModel
        The design model of the autopilot and the estimator, and the plant unless ``plant``
        is given.
    autopilot : Autopilot
        Guidance and control; its ``dt`` must be a multiple of ``plant_dt``.
    x0 : (plant.nx,) array
        True release state of the plant (for ``ninedof``, e.g.
        ``plant.from_rigid6(release_state(...))``).
    wind : optional
        Wind field (constant vector, callable or object with ``at``); still air if ``None``.
    navigation : Navigation, optional
        Estimator; default :class:`PerfectNavigation` (the truth).
    sensors : SensorSuite, optional
        Needed by an estimator; ignored by perfect navigation.
    target : optional
        A window target (object with ``centre``, ``normal_deg``): the flight ends when the
        facade plane is crossed from outside.
    plant_dt, nav_dt : float
        Plant step and navigation step, s (``nav_dt`` a multiple of ``plant_dt``).
    t_max : float
        Longest flight, s.
    stop_altitude : float
        Ground altitude, m.
    actuator : Actuator, optional
        Default: from the plant vehicle file's ``[actuator]`` at ``plant_dt``.
    plant : ParafoilModel, optional
        The model integrated as the truth (default: ``model``). Its states must be the
        design model's, or a two-body formulation (``ninedof``) seen through its ``rigid6``
        view when ``model`` has 12 states.
    faults : sequence of Fault, optional
        Faults injected into the plant, actuator, sensors and wind (:mod:`mpc_parafoil.faults`);
        ``meta["faults"]`` describes them. ``None`` or empty: the fault-free loop.

    Raises
    ------
    SimulationError
        On rates that are not multiples of ``plant_dt``, a plant the design model cannot
        be compared with, or a release state that fails the health checks.
    """
    ratio_c = autopilot.dt / plant_dt
    ratio_n = nav_dt / plant_dt
    for name, ratio in (("autopilot.dt", ratio_c), ("nav_dt", ratio_n)):
        if not (ratio >= 1.0 - 1e-9 and abs(ratio - round(ratio)) < 1e-6):
            raise SimulationError(f"{name}: expected a multiple of plant_dt = {plant_dt} s, "
                                  f"got ratio {ratio:.6g}")
    every_c, every_n = round(ratio_c), round(ratio_n)
    nav = navigation if navigation is not None else PerfectNavigation()
    truth = plant if plant is not None else model
    inject = FaultInjector(faults, t_max) if faults else None
    if inject is not None:
        truth = inject.plant(truth)
    view = _plant_view(truth, model)
    sim = Simulator(truth, dt=plant_dt)
    act = actuator or Actuator(truth.vehicle.actuator, plant_dt)
    if inject is not None:
        act = inject.actuator(act)
    w_fn, _ = wind_function(wind)
    xp = truth.check_vectors(x0, np.zeros(truth.nu), np.zeros(3))[0].copy()
    x = view(xp) if view is not None else xp
    autopilot.reset()
    n_max = math.ceil(t_max / plant_dt)
    T: list[Any] = []
    X: list[Any] = []
    XP: list[Any] = []
    UC: list[Any] = []
    U: list[Any] = []
    W: list[Any] = []
    SAT: list[Any] = []
    ET, EX, EW, CT, ST, IT, STAT, FB = [], [], [], [], [], [], [], []
    refs: dict[str, list[float]] = {}
    w = np.asarray(w_fn(0.0, x[:3]), float)
    sim.check_initial(xp, w)
    est = nav.step(0.0, act.u, [], truth=(x, w)) if isinstance(nav, PerfectNavigation) \
        else _initial_estimate(nav, x)
    perfect_faults = inject is not None and isinstance(nav, PerfectNavigation)
    if perfect_faults:
        est = inject.perfect_estimate(est)  # type: ignore[union-attr]
    u_cmd = act.u.copy()
    u_sum = np.zeros(2)
    inbox: list[Any] = []
    end, reason = "time", f"reached t_max = {t_max:g} s"
    window = target is not None and hasattr(target, "normal_deg")
    outside = window and _facade_distance(x, target) > 0.0
    carried: tuple[Array, Array] | None = None  # the winds at this sample, from the last step
    for k in range(n_max + 1):
        t = k * plant_dt
        if carried is None:
            w = np.asarray(w_fn(t, x[:3]), float)  # the wind the navigation is given
            w_plant = w if inject is None else w + inject.gust(t)
        else:
            w, w_plant = carried
        if k > 0 and sensors is not None and not isinstance(nav, PerfectNavigation):
            readings = sensors.sample(t, x)
            inbox += readings if inject is None else inject.measurements(readings)
        if k > 0 and k % every_n == 0:
            est = nav.step(t, u_sum / every_n, inbox, truth=(x, w))
            if perfect_faults:
                est = inject.perfect_estimate(est)  # type: ignore[union-attr]
            inbox, u_sum = [], np.zeros(2)
            ET.append(t)
            EX.append(est.x)
            EW.append(est.wind)
        if k % every_c == 0:
            out = autopilot.step(t, est)
            command = np.asarray(out.command, float).ravel()
            if command.size == 2 and np.all(np.isfinite(command)):
                u_cmd = command
            else:  # logged with the command held so far, then the flight ends
                end, reason = "diverged", (f"non-finite command {command.tolist()} from the "
                                           f"autopilot at t = {t:.3f} s")
            CT.append(t)
            ST.append(out.lateral.solve_time + (out.longitudinal.solve_time
                                                if out.longitudinal is not out.lateral else 0.0))
            IT.append(out.lateral.iterations)
            STAT.append(out.lateral.status.value)
            fb = out.lateral.fallback if out.lateral.fallback is not Fallback.NONE \
                else out.longitudinal.fallback
            FB.append(fb.value)
            for key, value in out.references.items():
                refs.setdefault(key, []).append(float(value))
        a = act.step(u_cmd)
        T.append(t)
        X.append(x.copy())
        XP.append(xp.copy())
        UC.append(u_cmd.copy())
        U.append(a.u)
        W.append(w_plant)
        SAT.append(a.saturated)
        u_sum += a.u
        if end != "time":
            break
        xp_next = sim.step(xp, a.u, w_plant)
        x_next, w_next = xp_next, w_plant  # a non-finite state is diverged in any wind
        if np.all(np.isfinite(xp_next)):  # the new sample is checked in its own wind
            x_next = view(xp_next) if view is not None else xp_next
            t_next = (k + 1) * plant_dt
            w_nav = np.asarray(w_fn(t_next, x_next[:3]), float)
            w_next = w_nav if inject is None else w_nav + inject.gust(t_next)
            carried = (w_nav, w_next)
        health = sim.health(xp_next, w_next)
        if not health.ok:
            end, reason = health.status, f"{health.reason} at t = {t + plant_dt:.3f} s"
            break
        xp, x = xp_next, x_next
        crossed = window and outside and _facade_distance(x, target) <= 0.0
        if crossed or x[2] <= stop_altitude:
            # keep the sample past the event, so the crossing can be interpolated
            event: tuple[tuple[list[Any], Any], ...] = (
                (T, t + plant_dt), (X, x.copy()), (XP, xp.copy()), (UC, u_cmd.copy()),
                (U, a.u), (W, w_plant), (SAT, a.saturated))
            for series, value in event:
                series.append(value)
            end = "facade" if crossed else "ground"
            reason = (f"crossed the facade plane at t = {t + plant_dt:.3f} s" if crossed else
                      f"reached the ground altitude {stop_altitude:g} m at t = "
                      f"{t + plant_dt:.3f} s")
            break
    n_ref = len(CT)
    meta = {"autopilot": autopilot.name, "vehicle": model.vehicle.name,
            "formulation": model.formulation, "plant_formulation": truth.formulation,
            "plant_vehicle": truth.vehicle.name, "plant_dt": plant_dt, "nav_dt": nav_dt,
            "controller_dt": autopilot.dt,
            "navigation": "perfect" if isinstance(nav, PerfectNavigation) else "ekf"}
    if inject is not None:
        meta.update(inject.record(T[-1]))
    return FlightLog(
        t=np.array(T), x=np.array(X), u_cmd=np.array(UC), u=np.array(U), wind=np.array(W),
        saturated=np.array(SAT, dtype=bool).reshape(-1, 2),
        est_t=np.array(ET), est_x=np.array(EX).reshape(-1, 12),
        est_wind=np.array(EW).reshape(-1, 3), ctrl_t=np.array(CT), solve_time=np.array(ST),
        iterations=np.array(IT), status=STAT, fallback=FB,
        references={k: np.array(v[:n_ref]) for k, v in refs.items()}, end=end, meta=meta,
        plant_x=np.array(XP).reshape(-1, truth.nx) if view is not None else None,
        end_reason=reason,
    )


def _initial_estimate(nav: Any, x: Array) -> Estimate:
    return nav.estimate() if hasattr(nav, "estimate") else \
        Estimate(t=0.0, x=x.copy(), wind=np.zeros(3), gyro_bias=np.zeros(3),
                 covariance=np.eye(17))


def _crossing(log: FlightLog, target: Any) -> tuple[Array, bool]:
    """Where the path crosses the facade plane (interpolated), and whether it did."""
    d = np.array([_facade_distance(p, target) for p in log.x])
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
        ended in a failure (``end`` in :data:`~mpc_parafoil.trajectory.FAILURE_STATUSES`) is
        not scored against the target: its miss distance and window errors are NaN and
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
