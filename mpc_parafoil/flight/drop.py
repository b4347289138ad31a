"""The guided drop: a scenario (vehicle, release, target, wind, sensors) flown by an autopilot.

:class:`DropScenario` describes one drop; :func:`run_drop` plans the path for the scenario's
release and target in its (mean) wind, builds the chosen autopilot, flies the closed loop and
scores it. The default scenario is the one the seed was written for: the default vehicle
released about 60 m above a 1 m x 1 m window, in a 3.66 m/s (12 ft/s) crosswind.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from mpc_parafoil._checks import float_array, is_finite, is_integer, short_repr
from mpc_parafoil.analysis.performance import performance
from mpc_parafoil.control.lmpc import LinearMPCSettings
from mpc_parafoil.control.nmpc import NMPCSettings
from mpc_parafoil.control.pole_placement import PolePlacementSettings
from mpc_parafoil.errors import GuidanceError
from mpc_parafoil.flight.autopilot import (
    MPCAutopilot,
    NMPCAutopilot,
    PolePlacementAutopilot,
    ReplanningAutopilot,
)
from mpc_parafoil.flight.flightlog import FlightLog, flight_metrics
from mpc_parafoil.flight.loop import fly
from mpc_parafoil.guidance.envelope import GlideEnvelope, wind_triangle
from mpc_parafoil.guidance.planner import (
    GroundTarget,
    Plan,
    PlannerSettings,
    Replanner,
    TurnBudget,
    WindowTarget,
    plan,
)
from mpc_parafoil.model import ParafoilModel, build_model
from mpc_parafoil.model.vehicle import DEFAULT_VEHICLE, load_vehicle
from mpc_parafoil.simulation.simulate import release_state
from mpc_parafoil.world.faults import Fault, with_seed
from mpc_parafoil.world.navigation import ExtendedKalmanFilter, NavConfig, PerfectNavigation
from mpc_parafoil.world.sensors import SensorSuite
from mpc_parafoil.world.wind import wind_from_spec

__all__ = ["CONTROLLERS", "DropResult", "DropScenario", "plan_drop", "run_drop"]

Array = npt.NDArray[np.float64]
Controller = Literal["lmpc", "pp", "nmpc"]
CONTROLLERS: tuple[str, ...] = ("lmpc", "pp", "nmpc")


@dataclass(frozen=True)
class DropScenario:
    """One guided drop.

    Attributes
    ----------
    vehicle : str
        Built-in name or TOML path.
    target : {"window", "ground"}
        A window in a facade (``window_*``) or a ground point at the window's foot.
    window_centre : (3,) tuple
        Window centre (or the ground point's N, E), NEU m.
    window_normal_deg : float
        Outward normal of the facade, deg clockwise from north (180: the facade faces south and
        the final approach flies north).
    release_height : float
        Release altitude above the window centre, m (ground target: above the ground).
    release_distance : float
        Horizontal distance of the release point from the target, m, out along the normal.
    release_offset : float
        Lateral offset of the release point, m (right of the approach).
    release_heading_deg : float or None
        Heading at release, deg; ``None`` flies the approach track.
    wind_speed : float
        Mean wind, m/s.
    wind_from_deg : float or None
        Direction the wind blows from, deg; ``None`` is a crosswind from the left of the
        approach.
    turbulence : {"none", "light", "moderate", "severe"}
        Dryden level.
    sensors : {"perfect", "realistic"}
        Perfect navigation, or the default sensor suite with the EKF.
    seed : int
        Seed of turbulence, sensor noise and release dispersion.
    dispersion : float
        Release position dispersion, m (1-sigma, horizontal), and a fifth of it in degrees on
        the heading.
    lmpc : LinearMPCSettings
        Settings of the MPC (default: 0.25 s steps over a 5 s horizon; the paper's 1 s x 10 is
        ``LinearMPCSettings()``).
    pole_placement : PolePlacementSettings
        Settings of the pole-placement law.
    nmpc : NMPCSettings
        Settings of the nonlinear MPC (default: ``NMPCSettings()``, 0.25 s steps over 5 s).
    planner : PlannerSettings
        Settings of the path planner (and of re-planning).
    replan : bool
        Re-plan in flight (checked every second) when the wind estimate changes, the vehicle
        leaves the plan's reachable set or strays from it.
    """

    vehicle: str = DEFAULT_VEHICLE
    target: Literal["window", "ground"] = "window"
    window_centre: tuple[float, float, float] = (0.0, 0.0, 10.0)
    window_normal_deg: float = 180.0
    release_height: float = 60.0
    release_distance: float = 120.0
    release_offset: float = 0.0
    release_heading_deg: float | None = None
    wind_speed: float = 3.66
    wind_from_deg: float | None = None
    turbulence: Literal["none", "light", "moderate", "severe"] = "none"
    sensors: Literal["perfect", "realistic"] = "perfect"
    seed: int = 0
    dispersion: float = 0.0
    lmpc: LinearMPCSettings = field(
        default_factory=lambda: LinearMPCSettings(dt=0.25, horizon=20, r_input=0.01,
                                                  r_rate=0.05))
    pole_placement: PolePlacementSettings = field(default_factory=PolePlacementSettings)
    nmpc: NMPCSettings = field(default_factory=NMPCSettings)
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    replan: bool = True

    def __post_init__(self) -> None:
        def fail(name: str, expected: str) -> GuidanceError:
            return GuidanceError(f"DropScenario.{name}: expected {expected}, "
                                 f"got {short_repr(getattr(self, name))}")

        if not isinstance(self.vehicle, str) or not self.vehicle:
            raise fail("vehicle", "a built-in vehicle name or a .toml path (a non-empty string)")
        for name, choices in (("target", ("window", "ground")), ("sensors", ("perfect",
                                                                           "realistic")),
                              ("turbulence", ("none", "light", "moderate", "severe"))):
            value = getattr(self, name)
            if not isinstance(value, str) or value not in choices:
                raise fail(name, f"one of {list(choices)}")
        centre = float_array(self.window_centre)
        if centre is None or centre.shape != (3,) or not np.all(np.isfinite(centre)):
            raise fail("window_centre", "3 finite values N, E, U in m")
        object.__setattr__(self, "window_centre", tuple(float(v) for v in centre))
        for name in ("release_height", "release_distance"):
            if not (is_finite(getattr(self, name)) and getattr(self, name) > 0):
                raise fail(name, "a positive length in m")
        for name in ("wind_speed", "dispersion"):
            if not (is_finite(getattr(self, name)) and getattr(self, name) >= 0):
                raise fail(name, "a finite value >= 0")
        for name, unit, optional in (("window_normal_deg", "deg", False),
                                     ("release_offset", "m", False),
                                     ("release_heading_deg", "deg", True)):
            value = getattr(self, name)
            if not (is_finite(value) or (optional and value is None)):
                raise fail(name, f"a finite value in {unit}" + (" or None" if optional else ""))
        if not (self.wind_from_deg is None or (is_finite(self.wind_from_deg)
                                               and 0.0 <= self.wind_from_deg <= 360.0)):
            raise fail("wind_from_deg", "a direction in [0, 360] deg or None")
        if not (is_integer(self.seed) and self.seed >= 0):
            raise fail("seed", "an integer >= 0")
        if not isinstance(self.replan, bool):
            raise fail("replan", "true or false")
        for name, cls in (("lmpc", LinearMPCSettings), ("pole_placement", PolePlacementSettings),
                          ("nmpc", NMPCSettings), ("planner", PlannerSettings)):
            if not isinstance(getattr(self, name), cls):
                raise fail(name, f"a {cls.__name__}")

    @property
    def approach_track(self) -> float:
        """Track of the final approach, rad (against the facade normal)."""
        return math.radians(self.window_normal_deg + 180.0) % (2 * math.pi)

    @property
    def wind_from(self) -> float:
        """Direction the wind blows from, deg (default: from the left of the approach)."""
        if self.wind_from_deg is not None:
            return float(self.wind_from_deg)
        return (math.degrees(self.approach_track) - 90.0) % 360.0

    def with_seed(self, seed: int) -> DropScenario:
        """The same scenario with another seed."""
        return replace(self, seed=seed)


@dataclass(frozen=True)
class DropResult:
    """A flown drop: the plan, the log and the metrics."""

    scenario: DropScenario
    controller: str
    plan: Plan
    log: FlightLog
    metrics: dict[str, Any]
    target: Any


def _target(s: DropScenario) -> Any:
    c = np.array(s.window_centre, dtype=float)
    if s.target == "window":
        return WindowTarget(centre=c, normal_deg=s.window_normal_deg)
    return GroundTarget(position=np.array([c[0], c[1], 0.0]))


def run_drop(scenario: DropScenario, controller: Controller = "lmpc",
             model: ParafoilModel | None = None,
             envelope: GlideEnvelope | None = None,
             plant: ParafoilModel | None = None,
             faults: Sequence[Fault] = ()) -> DropResult:
    """Plan and fly one drop.

    Parameters
    ----------
    scenario : DropScenario
        What to fly.
    controller : {"lmpc", "pp", "nmpc"}
        The Slegers-Costello MPC, the seed's pole placement or the nonlinear MPC.
    model : ParafoilModel, optional
        The plant and design model (default ``rigid6`` of the scenario's vehicle).
    envelope : GlideEnvelope, optional
        The planner's limits (default: from the model's polar; pass it to save time in loops).
    plant : ParafoilModel, optional
        The model flown as the truth (default ``model``), e.g. ``ninedof`` of the same vehicle;
        the planner, the autopilot and the estimator stay on ``model``, and the release state
        is mapped to the plant by ``plant.from_rigid6``.
    faults : sequence of Fault
        Faults injected in flight (:mod:`mpc_parafoil.world.faults`; the plan, the autopilot and the
        estimator are not told); a :class:`~mpc_parafoil.world.faults.GPSSpikes` without a seed gets
        one derived from the scenario's (:func:`~mpc_parafoil.world.faults.with_seed`). Default
        none.
    """
    if controller not in CONTROLLERS:
        raise GuidanceError(f"controller: expected one of {list(CONTROLLERS)}, got "
                            f"{controller!r}")
    s = scenario
    model = model or build_model(load_vehicle(s.vehicle), "rigid6")
    perf = performance(model)
    envelope = envelope or GlideEnvelope.from_polar(perf.polar(), perf.turns)
    planned, p0, heading = plan_drop(s, model, envelope, controller)
    target = planned.target
    design = {"lmpc": s.lmpc, "nmpc": s.nmpc, "pp": s.pole_placement}[controller]
    tp = perf.trim(design.design_brake)  # the flown controller's design glide
    mean_wind = planned.wind
    wind = wind_from_spec(speed=s.wind_speed, from_deg=s.wind_from, turbulence=s.turbulence,
                          seed=s.seed, dt=0.01, airspeed=tp.airspeed,
                          duration=400.0, release_altitude=min(p0[2], 304.8),
                          sink_rate=tp.sink_rate) if s.turbulence != "none" else mean_wind
    x0 = release_state(altitude=p0[2], heading_deg=math.degrees(heading), wind=wind)
    x0[0], x0[1] = p0[0], p0[1]
    if controller == "lmpc":
        autopilot: Any = MPCAutopilot(model, planned.path, s.lmpc, budget=planned.budget)
    elif controller == "nmpc":
        autopilot = NMPCAutopilot(model, planned.path, s.nmpc, budget=planned.budget)
    else:
        autopilot = PolePlacementAutopilot(model, planned.path, s.pole_placement)
    replanner = Replanner(s.planner, envelope, target, planned.budget) if s.replan else None
    if replanner is not None:
        autopilot = ReplanningAutopilot(autopilot, planned, replanner)
    if s.sensors == "perfect":
        nav: Any = PerfectNavigation()
        suite = None
    else:
        nav = ExtendedKalmanFilter(model, x0, NavConfig(dt=0.05), wind0=(0.0, 0.0))
        suite = SensorSuite.default(seed=s.seed)
    truth = plant if plant is not None else model
    log = fly(model, autopilot, truth.from_rigid6(x0), wind=wind, navigation=nav, sensors=suite,
              target=target if s.target == "window" else None, nav_dt=0.05, t_max=400.0,
              plant=plant, faults=with_seed(faults, s.seed))
    log.meta.update({"seed": s.seed, "controller": controller})
    metrics = flight_metrics(log, target)
    metrics["replan_count"] = replanner.count if replanner is not None else 0
    log.meta["replans"] = ([e.to_dict() for e in replanner.events]
                           if replanner is not None else [])
    return DropResult(scenario=s, controller=controller, plan=planned, log=log,
                      metrics=metrics, target=target)


def plan_drop(scenario: DropScenario, model: ParafoilModel | None = None,
              envelope: GlideEnvelope | None = None,
              controller: Controller = "lmpc") -> tuple[Plan, Array, float]:
    """Plan a scenario's drop without flying it: the plan, the release position ``[N, E, U]``
    (m) and the release heading (rad, from the design glide of ``controller``). The turn-rate
    budget is :meth:`~mpc_parafoil.guidance.turn_budget.TurnBudget.from_model` of the model."""
    s = scenario
    model = model or build_model(load_vehicle(s.vehicle), "rigid6")
    perf = performance(model)
    envelope = envelope or GlideEnvelope.from_polar(perf.polar(), perf.turns)
    target = _target(s)
    rng = np.random.default_rng(s.seed)
    chi = s.approach_track
    c = np.array(s.window_centre, dtype=float)
    out = np.array([math.cos(chi), math.sin(chi)])
    right = np.array([-math.sin(chi), math.cos(chi)])
    ground_z = c[2] if s.target == "window" else 0.0
    p0 = np.array([*(c[:2] - out * s.release_distance + right * s.release_offset),
                   ground_z + s.release_height])
    p0[:2] += rng.normal(0.0, s.dispersion, 2) if s.dispersion > 0 else 0.0
    mean_wind = wind_from_spec(speed=s.wind_speed, from_deg=s.wind_from).at(0.0, p0)
    design = {"lmpc": s.lmpc, "nmpc": s.nmpc, "pp": s.pole_placement}[controller]
    tp = perf.trim(design.design_brake)  # the flown controller's design glide
    if s.release_heading_deg is None:
        heading, _ = wind_triangle(chi, mean_wind, tp.horizontal_speed)
    else:
        heading = math.radians(s.release_heading_deg)
    if s.dispersion > 0:
        heading += math.radians(rng.normal(0.0, s.dispersion / 5.0))
    budget = TurnBudget.from_model(model, control_brake=s.lmpc.design_brake)
    planned = plan(p0, heading, target, envelope, mean_wind, s.planner, budget=budget)
    return planned, p0, float(heading)
