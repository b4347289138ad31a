"""The symbolic parafoil model: one CasADi description per formulation, with named ports.

:func:`build_model` is the only way the rest of the package obtains dynamics. Everything else
(simulator, trim, linearization, controllers, code generation) calls the ``Function`` objects
held by :class:`ParafoilModel`; no module carries a second copy of the equations. The model's
base (:class:`ParafoilModel`, :class:`ModelOptions`, the state and input names, units and
bounds) lives in :mod:`mpc_parafoil.model.base`, below the formulations, and is handed on here:
the rest of the package takes state names and indices from this module.
"""

from __future__ import annotations

from mpc_parafoil.errors import ModelError
from mpc_parafoil.model.base import (
    FORMULATIONS,
    INPUT_DESCRIPTIONS,
    INPUT_LOWER,
    INPUT_NAMES,
    INPUT_UNITS,
    INPUT_UPPER,
    STATE_DESCRIPTIONS,
    STATE_LOWER,
    STATE_NAMES,
    STATE_UNITS,
    STATE_UPPER,
    TWO_BODY_FORMULATIONS,
    ModelOptions,
    ParafoilModel,
    make_functions,
    symbols,
)
from mpc_parafoil.model.dynamics.ninedof import build_ninedof
from mpc_parafoil.model.dynamics.rigid6 import build_rigid6
from mpc_parafoil.model.dynamics.seed6 import build_seed6
from mpc_parafoil.model.vehicle import Vehicle

__all__ = [
    "FORMULATIONS",
    "INPUT_DESCRIPTIONS",
    "INPUT_LOWER",
    "INPUT_NAMES",
    "INPUT_UNITS",
    "INPUT_UPPER",
    "STATE_DESCRIPTIONS",
    "STATE_LOWER",
    "STATE_NAMES",
    "STATE_UNITS",
    "STATE_UPPER",
    "TWO_BODY_FORMULATIONS",
    "ModelOptions",
    "ParafoilModel",
    "build_model",
    "make_functions",
    "symbols",
]


def build_model(
    vehicle: Vehicle,
    formulation: str = "rigid6",
    options: ModelOptions | None = None,
) -> ParafoilModel:
    """Build the symbolic model of a vehicle in one formulation.

    Parameters
    ----------
    vehicle : Vehicle
        Parameters, e.g. from :func:`~mpc_parafoil.model.vehicle.load_vehicle`.
    formulation : {"rigid6", "seed6", "ninedof"}
        ``rigid6`` is the corrected, well-posed 6-DOF rigid body; ``seed6`` the seed's own
        right-hand side (see ``docs/model.md``); ``ninedof`` the canopy-payload two-body model
        with 18 states (``docs/ninedof.md``).
    options : ModelOptions, optional
        Variant switches (Munk moment).

    Returns
    -------
    ParafoilModel
    """
    opts = options or ModelOptions()
    if formulation == "rigid6":
        dyn, air = build_rigid6(vehicle, opts)
    elif formulation == "seed6":
        dyn, air = build_seed6(vehicle, opts)
    elif formulation == "ninedof":
        return build_ninedof(vehicle, opts)
    else:
        rigid = [f for f in FORMULATIONS if f not in TWO_BODY_FORMULATIONS]
        raise ModelError(f"formulation: expected one of {rigid} or the "
                         f"two-body {TWO_BODY_FORMULATIONS[0]!r}, got {formulation!r}")
    return ParafoilModel(
        formulation=formulation, vehicle=vehicle, options=opts, dynamics=dyn, air_data=air
    )
