"""mpc_parafoil: model-predictive-control design toolkit for guided ram-air parafoils.

One symbolic CasADi model of the parafoil-payload dynamics feeds the simulator, trim and
linearization, the controllers and the generated C code.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mpc_parafoil._lazy import exports

if TYPE_CHECKING:
    from mpc_parafoil.analysis.linearize import LinearModel, discretize, lateral_model, linearize
    from mpc_parafoil.analysis.modes import modal_analysis
    from mpc_parafoil.analysis.polar import (
        GlidePolar,
        TurnPerformance,
        glide_polar,
        turn_performance,
    )
    from mpc_parafoil.analysis.trim import TrimPoint, trim
    from mpc_parafoil.errors import (
        GuidanceError,
        InfeasibleError,
        ModelError,
        MpcParafoilError,
        SensorError,
        SimulationError,
        SolverError,
        TrimError,
        VehicleError,
        WindError,
    )
    from mpc_parafoil.model import FORMULATIONS, ModelOptions, ParafoilModel, build_model
    from mpc_parafoil.model.vehicle import Vehicle, available_vehicles, load_vehicle
    from mpc_parafoil.simulation.simulate import (
        ControlSchedule,
        Simulator,
        release_state,
        simulate,
        simulate_batch,
    )
    from mpc_parafoil.simulation.trajectory import Trajectory
    from mpc_parafoil.world.navigation import ExtendedKalmanFilter, NavConfig, PerfectNavigation
    from mpc_parafoil.world.sensors import SensorSuite
    from mpc_parafoil.world.wind import (
        ConstantWind,
        DrydenTurbulence,
        LogShear,
        OneMinusCosineGust,
        PowerLawShear,
        wind_from_spec,
    )

_HOME: dict[str, str] = {
    "GuidanceError": "mpc_parafoil.errors",
    "InfeasibleError": "mpc_parafoil.errors",
    "ModelError": "mpc_parafoil.errors",
    "MpcParafoilError": "mpc_parafoil.errors",
    "SensorError": "mpc_parafoil.errors",
    "SimulationError": "mpc_parafoil.errors",
    "SolverError": "mpc_parafoil.errors",
    "TrimError": "mpc_parafoil.errors",
    "VehicleError": "mpc_parafoil.errors",
    "WindError": "mpc_parafoil.errors",
    "LinearModel": "mpc_parafoil.analysis.linearize",
    "discretize": "mpc_parafoil.analysis.linearize",
    "lateral_model": "mpc_parafoil.analysis.linearize",
    "linearize": "mpc_parafoil.analysis.linearize",
    "FORMULATIONS": "mpc_parafoil.model",
    "ModelOptions": "mpc_parafoil.model",
    "ParafoilModel": "mpc_parafoil.model",
    "build_model": "mpc_parafoil.model",
    "modal_analysis": "mpc_parafoil.analysis.modes",
    "ExtendedKalmanFilter": "mpc_parafoil.world.navigation",
    "NavConfig": "mpc_parafoil.world.navigation",
    "PerfectNavigation": "mpc_parafoil.world.navigation",
    "GlidePolar": "mpc_parafoil.analysis.polar",
    "TurnPerformance": "mpc_parafoil.analysis.polar",
    "glide_polar": "mpc_parafoil.analysis.polar",
    "turn_performance": "mpc_parafoil.analysis.polar",
    "SensorSuite": "mpc_parafoil.world.sensors",
    "ControlSchedule": "mpc_parafoil.simulation.simulate",
    "Simulator": "mpc_parafoil.simulation.simulate",
    "release_state": "mpc_parafoil.simulation.simulate",
    "simulate": "mpc_parafoil.simulation.simulate",
    "simulate_batch": "mpc_parafoil.simulation.simulate",
    "Trajectory": "mpc_parafoil.simulation.trajectory",
    "TrimPoint": "mpc_parafoil.analysis.trim",
    "trim": "mpc_parafoil.analysis.trim",
    "Vehicle": "mpc_parafoil.model.vehicle",
    "available_vehicles": "mpc_parafoil.model.vehicle",
    "load_vehicle": "mpc_parafoil.model.vehicle",
    "ConstantWind": "mpc_parafoil.world.wind",
    "DrydenTurbulence": "mpc_parafoil.world.wind",
    "LogShear": "mpc_parafoil.world.wind",
    "OneMinusCosineGust": "mpc_parafoil.world.wind",
    "PowerLawShear": "mpc_parafoil.world.wind",
    "wind_from_spec": "mpc_parafoil.world.wind",
}

__version__ = "0.1.0"

__all__ = [
    "FORMULATIONS",
    "ConstantWind",
    "ControlSchedule",
    "DrydenTurbulence",
    "ExtendedKalmanFilter",
    "GlidePolar",
    "GuidanceError",
    "InfeasibleError",
    "LinearModel",
    "LogShear",
    "ModelError",
    "ModelOptions",
    "MpcParafoilError",
    "NavConfig",
    "OneMinusCosineGust",
    "ParafoilModel",
    "PerfectNavigation",
    "PowerLawShear",
    "SensorError",
    "SensorSuite",
    "SimulationError",
    "Simulator",
    "SolverError",
    "Trajectory",
    "TrimError",
    "TrimPoint",
    "TurnPerformance",
    "Vehicle",
    "VehicleError",
    "WindError",
    "__version__",
    "available_vehicles",
    "build_model",
    "discretize",
    "glide_polar",
    "lateral_model",
    "linearize",
    "load_vehicle",
    "modal_analysis",
    "release_state",
    "simulate",
    "simulate_batch",
    "trim",
    "turn_performance",
    "wind_from_spec",
]


__getattr__ = exports(__name__, _HOME)
"""The public names, imported on first use: ``import mpc_parafoil`` (and so the command line's
``--help``) costs no CasADi, SciPy or Matplotlib import."""


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))

