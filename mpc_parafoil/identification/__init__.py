"""System identification: vehicle coefficients from flight logs (``docs/identification.md``).

* :mod:`~.logfile` - the CSV log format, reader and writer;
* :mod:`~.params` - which vehicle fields can be estimated, with the schema's bounds;
* :mod:`~.parametric` - the project's model with those fields as symbols;
* :mod:`~.shooting`, :mod:`~.problem`, :mod:`~.estimator`, :mod:`~.identify` - output-error
  estimation by multiple shooting and Gauss-Newton, with the information-matrix statistics;
* :mod:`~.maneuvers`, :mod:`~.simlog` - excitation inputs and simulated logs;
* :mod:`~.lateral` - the Slegers-Costello reduced lateral model fitted from logs;
* :mod:`~.vehicle_toml` - the identified vehicle written as a commented TOML file.
"""

from __future__ import annotations

from mpc_parafoil.identification.identify import (
    IdentificationResult,
    IdentifySettings,
    ParameterEstimate,
    identify,
    resimulate,
)
from mpc_parafoil.identification.logfile import FlightLogData, read_log, write_log
from mpc_parafoil.identification.maneuvers import MANEUVERS, Maneuver, maneuver_commands
from mpc_parafoil.identification.params import Parameter, parameter_names, resolve_parameters
from mpc_parafoil.identification.simlog import log_from_states, simulate_log

__all__ = [
    "MANEUVERS",
    "FlightLogData",
    "IdentificationResult",
    "IdentifySettings",
    "Maneuver",
    "Parameter",
    "ParameterEstimate",
    "identify",
    "log_from_states",
    "maneuver_commands",
    "parameter_names",
    "read_log",
    "resimulate",
    "resolve_parameters",
    "simulate_log",
    "write_log",
]
