"""Exceptions raised by mpc_parafoil.

Every public error derives from :class:`MpcParafoilError`; input problems are also
``ValueError`` and runtime failures ``RuntimeError`` so that generic handlers keep working.
"""

from __future__ import annotations


class MpcParafoilError(Exception):
    """Root of every exception the package raises on purpose."""


class VehicleError(MpcParafoilError, ValueError):
    """A vehicle definition is missing, malformed or physically impossible."""


class ModelError(MpcParafoilError, ValueError):
    """A model was asked for something it cannot provide (bad formulation, bad dimensions)."""


class SimulationError(MpcParafoilError, RuntimeError):
    """A simulation could not be carried out (bad initial state, integrator failure)."""


class TrimError(MpcParafoilError, RuntimeError):
    """No steady flight condition was found."""


class GuidanceError(MpcParafoilError, ValueError):
    """A path or guidance request is impossible or malformed."""


class SolverError(MpcParafoilError, RuntimeError):
    """A numerical solver failed."""


class InfeasibleError(SolverError):
    """An optimisation problem has no feasible point."""


class WindError(MpcParafoilError, ValueError):
    """A wind field definition is malformed or cannot be realised (e.g. at the requested step)."""


class SensorError(MpcParafoilError, ValueError):
    """A sensor or navigation setting is malformed."""


class StudyError(MpcParafoilError, ValueError):
    """A study definition (TOML) is malformed, or a study's output folder does not match it."""


class SettingsError(MpcParafoilError, ValueError):
    """A controller or planner settings file (TOML, ``--settings``) is malformed."""
