"""mpc_parafoil: model-predictive-control design toolkit for guided ram-air parafoils.

One symbolic CasADi model of the parafoil-payload dynamics feeds the simulator, trim and
linearization, the controllers and the generated C code.
"""

from __future__ import annotations

import sys
import types
from typing import TYPE_CHECKING, Any

from mpc_parafoil._lazy import exports

if TYPE_CHECKING:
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
    from mpc_parafoil.linearize import LinearModel, discretize, lateral_model, linearize
    from mpc_parafoil.model import FORMULATIONS, ModelOptions, ParafoilModel, build_model
    from mpc_parafoil.modes import modal_analysis
    from mpc_parafoil.navigation import ExtendedKalmanFilter, NavConfig, PerfectNavigation
    from mpc_parafoil.polar import GlidePolar, TurnPerformance, glide_polar, turn_performance
    from mpc_parafoil.sensors import SensorSuite
    from mpc_parafoil.simulate import (
        ControlSchedule,
        Simulator,
        release_state,
        simulate,
        simulate_batch,
    )
    from mpc_parafoil.trajectory import Trajectory
    from mpc_parafoil.trim import TrimPoint, trim
    from mpc_parafoil.vehicle import Vehicle, available_vehicles, load_vehicle
    from mpc_parafoil.wind import (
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
    "LinearModel": "mpc_parafoil.linearize",
    "discretize": "mpc_parafoil.linearize",
    "lateral_model": "mpc_parafoil.linearize",
    "linearize": "mpc_parafoil.linearize",
    "FORMULATIONS": "mpc_parafoil.model",
    "ModelOptions": "mpc_parafoil.model",
    "ParafoilModel": "mpc_parafoil.model",
    "build_model": "mpc_parafoil.model",
    "modal_analysis": "mpc_parafoil.modes",
    "ExtendedKalmanFilter": "mpc_parafoil.navigation",
    "NavConfig": "mpc_parafoil.navigation",
    "PerfectNavigation": "mpc_parafoil.navigation",
    "GlidePolar": "mpc_parafoil.polar",
    "TurnPerformance": "mpc_parafoil.polar",
    "glide_polar": "mpc_parafoil.polar",
    "turn_performance": "mpc_parafoil.polar",
    "SensorSuite": "mpc_parafoil.sensors",
    "ControlSchedule": "mpc_parafoil.simulate",
    "Simulator": "mpc_parafoil.simulate",
    "release_state": "mpc_parafoil.simulate",
    "simulate": "mpc_parafoil.simulate",
    "simulate_batch": "mpc_parafoil.simulate",
    "Trajectory": "mpc_parafoil.trajectory",
    "TrimPoint": "mpc_parafoil.trim",
    "trim": "mpc_parafoil.trim",
    "Vehicle": "mpc_parafoil.vehicle",
    "available_vehicles": "mpc_parafoil.vehicle",
    "load_vehicle": "mpc_parafoil.vehicle",
    "ConstantWind": "mpc_parafoil.wind",
    "DrydenTurbulence": "mpc_parafoil.wind",
    "LogShear": "mpc_parafoil.wind",
    "OneMinusCosineGust": "mpc_parafoil.wind",
    "PowerLawShear": "mpc_parafoil.wind",
    "wind_from_spec": "mpc_parafoil.wind",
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


class _Package(types.ModuleType):
    """The package module: ``simulate``, ``trim`` and ``linearize`` name a function here and a
    submodule too. Importing the submodule must not replace the function, as the import system
    would by binding the submodule on its package."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _HOME and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
