"""The closed loop: plant, actuators, sensors, navigation and an autopilot, and its metrics.

:func:`fly` integrates the plant at its own step (10 ms by default) and runs the navigation and the
autopilot at theirs, each sampled and held (zero-order hold) in between:

* every plant step: sensors sample the true state, the actuator moves towards the held command,
  the plant advances one RK4 step in the wind;
* every navigation step: the estimator (or
  :class:`~mpc_parafoil.world.navigation.PerfectNavigation`) fuses what the sensors delivered,
  with the mean deflection applied since its last step;
* every autopilot step: the autopilot turns the estimate into a new command.

The run ends at the ground, after crossing a window's facade plane, at ``t_max``, or when the
plant fails a health check of :meth:`~mpc_parafoil.simulation.simulate.Simulator.health`
(``diverged``, ``pitch_singularity``, ``stall``) or the autopilot gives a non-finite command
(``diverged``); the :class:`~mpc_parafoil.flight.flightlog.FlightLog` then ends at the last good
sample. It holds everything and :func:`~mpc_parafoil.flight.flightlog.flight_metrics` scores it (a
failed flight has no miss distance); both live in :mod:`mpc_parafoil.flight.flightlog`, with the
recorder that builds the log, and are handed on here.

The plant may be another model than the one the autopilot and the estimator were designed on
(``plant=``), e.g. the two-body ``ninedof`` flown by a ``rigid6`` design. The loop then sees the
plant only through its ``rigid6`` view, :meth:`~mpc_parafoil.model.ParafoilModel.to_rigid6`
(system mass centre, payload attitude and rates, where the sensors sit): sensors, perfect
navigation, the wind lookup, the ground and facade stops, the logged ``x`` and the metrics all
use it, and ``FlightLog.plant_x`` keeps the full plant state.

Faults (``faults=``, :mod:`mpc_parafoil.world.faults`) act on the plant side only: a scaled vehicle,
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

from mpc_parafoil.control.base import StepResult
from mpc_parafoil.errors import SimulationError
from mpc_parafoil.flight.flightlog import (
    FlightEnd,
    FlightLog,
    FlightRecorder,
    facade_distance,
    flight_metrics,
)
from mpc_parafoil.model import TWO_BODY_FORMULATIONS, ParafoilModel
from mpc_parafoil.simulation.simulate import Simulator
from mpc_parafoil.world.actuator import Actuator
from mpc_parafoil.world.fault_injector import FaultInjector
from mpc_parafoil.world.fault_types import Fault
from mpc_parafoil.world.navigation import Estimate, Navigation, PerfectNavigation
from mpc_parafoil.world.wind import wind_source

__all__ = ["Autopilot", "AutopilotOutput", "FlightEnd", "FlightLog", "flight_metrics", "fly"]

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
    from mpc_parafoil.model.dynamics.ninedof import rigid6_view

    return rigid6_view(plant.vehicle)  # = plant.to_rigid6, with the mass split done once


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
        Faults injected into the plant, actuator, sensors and wind
        (:mod:`mpc_parafoil.world.faults`); ``meta["faults"]`` describes them. ``None`` or empty:
        the fault-free loop.

    Raises
    ------
    SimulationError
        On rates that are not multiples of ``plant_dt``, a plant the design model cannot
        be compared with, or a release state that fails the health checks.
    """
    every_c, every_n = _every(autopilot.dt, nav_dt, plant_dt)
    loop = _ClosedLoop(model, autopilot, navigation, sensors, plant, faults, plant_dt, t_max,
                       actuator)
    loop.start(x0, wind)
    end, reason = loop.run(every_c, every_n, math.ceil(t_max / plant_dt), target,
                           stop_altitude)
    return loop.log(end, reason, nav_dt)


def _every(controller_dt: float, nav_dt: float, plant_dt: float) -> tuple[int, int]:
    """Plant steps per autopilot step and per navigation step."""
    ratio_c = controller_dt / plant_dt
    ratio_n = nav_dt / plant_dt
    for name, ratio in (("autopilot.dt", ratio_c), ("nav_dt", ratio_n)):
        if not (ratio >= 1.0 - 1e-9 and abs(ratio - round(ratio)) < 1e-6):
            raise SimulationError(f"{name}: expected a multiple of plant_dt = {plant_dt} s, "
                                  f"got ratio {ratio:.6g}")
    return round(ratio_c), round(ratio_n)


class _ClosedLoop:
    """The pieces of one :func:`fly` (plant, actuator, sensors, navigation, autopilot, faults)
    and its state from sample to sample; :meth:`run` is the loop."""

    def __init__(self, model: ParafoilModel, autopilot: Autopilot,
                 navigation: Navigation | None, sensors: Any, plant: ParafoilModel | None,
                 faults: Sequence[Fault] | None, plant_dt: float, t_max: float,
                 actuator: Actuator | None) -> None:
        self.model, self.autopilot, self.sensors = model, autopilot, sensors
        self.plant_dt, self.t_max = plant_dt, t_max
        self.nav = navigation if navigation is not None else PerfectNavigation()
        self.perfect = isinstance(self.nav, PerfectNavigation)
        truth = plant if plant is not None else model
        self.inject = FaultInjector(faults, t_max) if faults else None
        if self.inject is not None:
            truth = self.inject.plant(truth)
        self.truth = truth
        self.view = _plant_view(truth, model)
        self.sim = Simulator(truth, dt=plant_dt)
        act = actuator or Actuator(truth.vehicle.actuator, plant_dt)
        self.act = self.inject.actuator(act) if self.inject is not None else act
        self.rec = FlightRecorder()

    def start(self, x0: npt.ArrayLike, wind: Any) -> None:
        """Check the release state in its wind and take the first estimate."""
        truth, inject = self.truth, self.inject
        self.w_fn = wind_source(wind).at
        self.xp = truth.check_vectors(x0, np.zeros(truth.nu), np.zeros(3))[0].copy()
        self.x = self.view(self.xp) if self.view is not None else self.xp
        self.autopilot.reset()
        w = np.asarray(self.w_fn(0.0, self.x[:3]), float)
        self.sim.check_initial(self.xp, w)
        self.est = self.nav.step(0.0, self.act.u, [], truth=(self.x, w)) if self.perfect \
            else _initial_estimate(self.nav, self.x)
        if inject is not None and self.perfect:
            self.est = inject.perfect_estimate(self.est)
        self.u_cmd = self.act.u.copy()
        self.u_sum = np.zeros(2)
        self.inbox: list[Any] = []

    def _winds(self, t: float, x: Array) -> tuple[Array, Array]:
        """The wind the navigation is given and the plant's (with a fault's gust)."""
        w = np.asarray(self.w_fn(t, x[:3]), float)
        return w, (w if self.inject is None else w + self.inject.gust(t))

    def _navigate(self, k: int, t: float, w: Array, every_n: int) -> None:
        """Sensors every plant step; the estimator every ``every_n``."""
        inject = self.inject
        if k > 0 and self.sensors is not None and not self.perfect:
            readings = self.sensors.sample(t, self.x)
            self.inbox += readings if inject is None else inject.measurements(readings)
        if k > 0 and k % every_n == 0:
            self.est = self.nav.step(t, self.u_sum / every_n, self.inbox, truth=(self.x, w))
            if inject is not None and self.perfect:
                self.est = inject.perfect_estimate(self.est)
            self.inbox, self.u_sum = [], np.zeros(2)
            self.rec.navigation(t, self.est.x, self.est.wind)

    def _control(self, t: float) -> tuple[FlightEnd, str] | None:
        """One autopilot step; the end of the flight on a non-finite command."""
        out = self.autopilot.step(t, self.est)
        command = np.asarray(out.command, float).ravel()
        stop = None
        if command.size == 2 and np.all(np.isfinite(command)):
            self.u_cmd = command
        else:  # logged with the command held so far, then the flight ends
            stop = FlightEnd.DIVERGED, (f"non-finite command {command.tolist()} from the "
                                        f"autopilot at t = {t:.3f} s")
        self.rec.control(t, out)
        return stop

    def run(self, every_c: int, every_n: int, n_max: int, target: Any,
            stop_altitude: float) -> tuple[FlightEnd, str]:
        """The loop (module docstring); returns why and how the flight ended."""
        end, reason = FlightEnd.TIME, f"reached t_max = {self.t_max:g} s"
        window = target is not None and hasattr(target, "normal_deg")
        outside = window and facade_distance(self.x, target) > 0.0
        carried: tuple[Array, Array] | None = None  # this sample's winds, from the last step
        for k in range(n_max + 1):
            t = k * self.plant_dt
            w, w_plant = self._winds(t, self.x) if carried is None else carried
            self._navigate(k, t, w, every_n)
            stop = self._control(t) if k % every_c == 0 else None
            a = self.act.step(self.u_cmd)
            self.rec.plant(t, self.x, self.xp, self.u_cmd, a.u, w_plant, a.saturated)
            self.u_sum += a.u
            if stop is not None:
                return stop
            xp_next = self.sim.step(self.xp, a.u, w_plant)
            x_next, w_next = xp_next, w_plant  # a non-finite state is diverged in any wind
            if np.all(np.isfinite(xp_next)):  # the new sample is checked in its own wind
                x_next = self.view(xp_next) if self.view is not None else xp_next
                carried = self._winds((k + 1) * self.plant_dt, x_next)
                w_next = carried[1]
            health = self.sim.health(xp_next, w_next)
            if not health.ok:
                return FlightEnd(health.status), f"{health.reason} at t = {t + self.plant_dt:.3f} s"
            self.xp, self.x = xp_next, x_next
            crossed = window and outside and facade_distance(self.x, target) <= 0.0
            if crossed or self.x[2] <= stop_altitude:
                # keep the sample past the event, so the crossing can be interpolated
                self.rec.plant(t + self.plant_dt, self.x, self.xp, self.u_cmd, a.u, w_plant,
                               a.saturated)
                t_end = t + self.plant_dt
                if crossed:
                    return FlightEnd.FACADE, f"crossed the facade plane at t = {t_end:.3f} s"
                return FlightEnd.GROUND, (f"reached the ground altitude {stop_altitude:g} m "
                                          f"at t = {t_end:.3f} s")
        return end, reason

    def log(self, end: FlightEnd, reason: str, nav_dt: float) -> FlightLog:
        """The flight's :class:`FlightLog`."""
        truth, autopilot = self.truth, self.autopilot
        meta = {"autopilot": autopilot.name, "vehicle": self.model.vehicle.name,
                "formulation": self.model.formulation, "plant_formulation": truth.formulation,
                "plant_vehicle": truth.vehicle.name, "plant_dt": self.plant_dt,
                "nav_dt": nav_dt, "controller_dt": autopilot.dt,
                "navigation": "perfect" if self.perfect else "ekf"}
        if self.inject is not None:
            meta.update(self.inject.record(self.rec.t[-1]))
        return self.rec.log(end, reason, meta, truth.nx if self.view is not None else None)


def _initial_estimate(nav: Any, x: Array) -> Estimate:
    return nav.estimate() if hasattr(nav, "estimate") else \
        Estimate(t=0.0, x=x.copy(), wind=np.zeros(3), gyro_bias=np.zeros(3),
                 covariance=np.eye(17))
