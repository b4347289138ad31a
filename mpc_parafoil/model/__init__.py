"""The model layer: a vehicle file, the formulations built from it, and their integrators.

:mod:`.vehicle` loads and validates a vehicle (:mod:`.vehicle_sections`, :mod:`.mass_properties`);
:mod:`.aero` and :mod:`.apparent_mass` hold the force and mass build-ups; :mod:`.base` the
:class:`ParafoilModel` the formulations of :mod:`.dynamics` return; :mod:`.registry` is
:func:`build_model`; :mod:`.integrators` the RK4 and CVODES maps of a model's dynamics. The layer
imports only the package's helpers (``errors``, ``frames``, ``_checks``, ``jit``).

The registry's names are imported on first use, so that loading a vehicle costs no CasADi.
"""

from __future__ import annotations

from mpc_parafoil._lazy import exports

_HOMES = {n: "mpc_parafoil.model.registry" for n in (
    "FORMULATIONS", "INPUT_DESCRIPTIONS", "INPUT_LOWER", "INPUT_NAMES", "INPUT_UNITS",
    "INPUT_UPPER", "STATE_DESCRIPTIONS", "STATE_LOWER", "STATE_NAMES", "STATE_UNITS",
    "STATE_UPPER", "TWO_BODY_FORMULATIONS", "ModelOptions", "ParafoilModel", "build_model",
    "make_functions", "symbols")}
__all__ = sorted(_HOMES)
__getattr__ = exports(__name__, _HOMES)
