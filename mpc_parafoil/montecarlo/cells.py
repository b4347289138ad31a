"""The cells of a ``drops`` study: their grid values, their world, and the scenario of a drop.

A cell is one combination of the ``[grid]`` axes (row-major, first axis slowest). Its *world*
numbers the combination of the axes that change the drawn world (scenario fields) and leaves out
those that change only the autopilot (``planner.*`` and controller settings), the ``plant`` and
the ``fault``: :mod:`mpc_parafoil.montecarlo.tasks` seeds each drop from it.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from mpc_parafoil.errors import StudyError
from mpc_parafoil.flight.drop import DropScenario
from mpc_parafoil.montecarlo.study import ControllerSpec, Study, settings_field

__all__ = ["build_scenario", "cell_values", "world_cell"]


def _is_setting(key: str) -> bool:
    return "." in key


def _changes_world(key: str) -> bool:
    """Whether a grid axis changes the drawn world (and so the seeds); ``plant`` and ``fault``
    do not."""
    return not _is_setting(key) and key not in ("plant", "fault")


def cell_values(study: Study, cell: int) -> dict[str, Any]:
    """The grid values of a cell (row-major over the grid axes, first axis slowest).

    Parameters
    ----------
    study : Study
        A ``drops`` study.
    cell : int
        In ``range(study.n_cells)``.

    Returns
    -------
    dict
        Axis key -> value.
    """
    sizes = [len(a.values) for a in study.grid]
    out: dict[str, Any] = {}
    rest = cell
    for axis, size in zip(reversed(study.grid), reversed(sizes), strict=True):
        rest, k = divmod(rest, size)
        out[axis.key] = axis.values[k]
    return {a.key: out[a.key] for a in study.grid}


def world_cell(study: Study, cell: int) -> int:
    """Index of the cell among the combinations of the world-changing grid axes only."""
    sizes = [len(a.values) for a in study.grid]
    digits = []
    rest = cell
    for size in reversed(sizes):
        rest, k = divmod(rest, size)
        digits.append(k)
    digits.reverse()
    world = 0
    for axis, size, k in zip(study.grid, sizes, digits, strict=True):
        if _changes_world(axis.key):
            world = world * size + k
    return world


def _settings(controller: ControllerSpec, values: dict[str, Any]) -> tuple[str, Any] | None:
    found = settings_field(controller.kind)
    if found is None:
        return None
    field_name, _ = found
    base = getattr(DropScenario(), field_name)
    overrides = dict(controller.settings)
    prefix = f"{controller.kind}."
    for key, value in values.items():
        if key.startswith(prefix) and key not in ("lmpc.horizon_s", "lmpc.heading_effort_ratio"):
            overrides[key[len(prefix):]] = value
    settings = replace(base, **overrides)
    if controller.kind == "lmpc":
        if "lmpc.heading_effort_ratio" in values:
            settings = replace(settings, q_heading=values["lmpc.heading_effort_ratio"]
                               * settings.r_input)
        if "lmpc.horizon_s" in values:
            steps = values["lmpc.horizon_s"] / settings.dt
            if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
                raise StudyError(f"lmpc.horizon_s: expected a whole number (>= 1) of steps of "
                                 f"dt = {settings.dt:g} s, got {values['lmpc.horizon_s']:g} s")
            settings = replace(settings, horizon=round(steps))
    return field_name, settings


def build_scenario(study: Study, controller: ControllerSpec, values: dict[str, Any],
                   seed: int) -> DropScenario:
    """The scenario of one drop: fixed fields, then grid and sample values, then settings.

    Parameters
    ----------
    study : Study
        A ``drops`` study.
    controller : ControllerSpec
        Whose settings to apply (``<kind>.*`` keys of other kinds are ignored).
    values : dict
        Grid and sample values (``plant`` and ``fault`` are not scenario fields: they are
        ignored here).
    seed : int
        The drop's seed.

    Returns
    -------
    DropScenario

    Raises
    ------
    MpcParafoilError
        If the values make an invalid scenario or settings.
    """
    merged = {**dict(study.scenario), **values}
    fields: dict[str, Any] = {k: v for k, v in merged.items()
                              if not _is_setting(k)
                              and k not in ("wind_from_rel_deg", "plant", "fault")}
    planner = {k[len("planner."):]: v for k, v in merged.items() if k.startswith("planner.")}
    if planner:
        fields["planner"] = replace(DropScenario().planner, **planner)
    found = _settings(controller, merged)
    if found is not None:
        fields[found[0]] = found[1]
    try:
        scenario = DropScenario(seed=seed, **fields)
    except TypeError as exc:  # a field the scenario does not have
        raise StudyError(f"DropScenario: {exc}") from exc
    if "wind_from_rel_deg" in merged:
        approach = math.degrees(scenario.approach_track)
        scenario = replace(scenario, wind_from_deg=(approach + merged["wind_from_rel_deg"])
                           % 360.0)
    return scenario
