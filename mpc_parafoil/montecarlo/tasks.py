"""The drops of a study: enumeration, seeds, scenarios, and flying one drop on a worker.

Drop ``index`` runs over cells (the product of the ``[grid]`` axes, first axis slowest), then
controllers, then replicates::

    index = (cell * n_controllers + controller) * n + replicate

Each drop's randomness comes from ``numpy.random.SeedSequence(master_seed, spawn_key=(world,
replicate))``, where ``world`` numbers the combination of the grid axes that change the world
(scenario fields) and leaves out those that change only the autopilot (``planner.*`` and
controller settings), the controller itself, the ``plant`` (the model flown as the truth) and
the ``fault`` (the injected fault). So every controller, every tuning point, every plant and
every fault flies the same release dispersion, turbulence and sensor noise in the same
replicate (common random numbers: paired comparisons),
and a drop can be re-flown alone from its index. From that sequence's generator, the drop's
scenario seed is drawn first, then the ``[sample]`` axes in file order.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import socket
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpc_parafoil.errors import GuidanceError, MpcParafoilError, StudyError
from mpc_parafoil.flight.drop import DropResult, DropScenario, run_drop
from mpc_parafoil.model import STATE_NAMES
from mpc_parafoil.montecarlo.cells import build_scenario, cell_values, world_cell
from mpc_parafoil.montecarlo.study import NO_FAULT, PLANTS, Study, settings_field
from mpc_parafoil.simulation.trajectory import FAILURE_STATUSES
from mpc_parafoil.world.faults import Fault, describe

__all__ = [
    "METRIC_COLUMNS",
    "TIMING_COLUMNS",
    "DropTask",
    "build_scenario",
    "cell_values",
    "fly_drop",
    "input_columns",
    "run_task",
    "study_tasks",
]

ID_COLUMNS: tuple[str, ...] = ("index", "cell", "controller", "kind", "replicate", "seed",
                               "status", "error")
METRIC_COLUMNS: tuple[str, ...] = (
    "end", "flight_time_s", "miss_distance_m", "window_lateral_error_m",
    "window_vertical_error_m", "through_window", "crossed_facade", "ground_cross_m",
    "ground_along_m", "cross_track_rms_m", "effort_da", "effort_rate", "saturation_fraction",
    "fallback_count", "replan_count",
)
"""Deterministic metrics of a drop, in ``drops.csv`` order (see
:func:`mpc_parafoil.flight.loop.flight_metrics`; ``ground_*`` are the touchdown's offsets from a
ground target, right of and beyond it along the approach, m)."""
TIMING_COLUMNS: tuple[str, ...] = ("wall_time_s", "mean_solve_time_ms", "max_solve_time_ms",
                                   "worker")
"""Wall-clock columns, kept out of ``drops.csv`` (they differ from run to run)."""

_HORIZONTAL = [STATE_NAMES.index("pN"), STATE_NAMES.index("pE")]
_SIM_INPUTS = ("vehicle", "formulation", "altitude", "dt", "u0", "w0", "duration", "inputs")


@dataclass(frozen=True)
class DropTask:
    """One drop (or one open-loop flight), picklable for any executor.

    Attributes
    ----------
    index, cell, replicate : int
        Position in the study (module docstring).
    label, kind : str
        Controller label and kind (``simulate``: model label and formulation).
    seed : int
        The scenario's seed.
    values : tuple of (str, value) pairs
        Grid and sample values of this drop.
    scenario : DropScenario or None
        What to fly (``drops`` studies).
    simulate : tuple of (str, value) pairs
        ``simulate`` studies: vehicle, formulation, release, duration and input schedule.
    plant : {"rigid6", "ninedof"}
        ``drops`` studies: the formulation of the scenario's vehicle flown as the truth against
        the ``rigid6``-designed planner, autopilot and estimator.
    fault : str or None
        ``drops`` studies with ``[[faults]]``: the drop's ``fault`` label (``"none"``: the
        fault-free baseline); ``None`` in a study without faults.
    faults : tuple of Fault
        What the drop injects (:mod:`mpc_parafoil.world.faults`; empty for ``"none"``).
    """

    index: int
    cell: int
    label: str
    kind: str
    replicate: int
    seed: int
    values: tuple[tuple[str, Any], ...] = ()
    scenario: DropScenario | None = None
    simulate: tuple[tuple[str, Any], ...] = ()
    plant: str = "rigid6"
    fault: str | None = None
    faults: tuple[Fault, ...] = ()

    def __post_init__(self) -> None:
        if self.plant not in PLANTS:
            raise StudyError(f"DropTask.plant: expected one of {list(PLANTS)}, "
                             f"got {self.plant!r}")


def _draw(study: Study, cell: int, replicate: int) -> tuple[int, dict[str, Any]]:
    """The seed and the sample values of one replicate of a cell."""
    sequence = np.random.SeedSequence(study.seed, spawn_key=(world_cell(study, cell),
                                                             replicate))
    rng = np.random.default_rng(sequence)
    seed = int(rng.integers(0, 2**31 - 1))
    drawn: dict[str, Any] = {}
    for axis in study.sample:
        if axis.uniform is not None:
            drawn[axis.key] = float(rng.uniform(*axis.uniform))
        else:
            drawn[axis.key] = axis.values[int(rng.integers(len(axis.values)))]
    return seed, drawn


def study_tasks(study: Study) -> list[DropTask]:
    """Every drop of a study, in index order.

    Parameters
    ----------
    study : Study

    Returns
    -------
    list of DropTask
    """
    tasks: list[DropTask] = []
    if study.kind == "simulate":
        sim = dict(study.simulate)
        for cell, case in enumerate(study.cases):
            for m in study.models:
                tasks.append(DropTask(
                    index=len(tasks), cell=cell, label=m.label, kind=m.formulation,
                    replicate=0, seed=0, values=(("case", case.name),),
                    simulate=(("vehicle", m.vehicle), ("formulation", m.formulation),
                              *sim.items(), ("duration", case.duration),
                              ("inputs", case.inputs))))
        return tasks
    for cell in range(study.n_cells):
        grid = cell_values(study, cell)
        plant = {**dict(study.scenario), **grid}.get("plant", "rigid6")
        fault = {**dict(study.scenario), **grid}.get("fault", NO_FAULT) if study.faults \
            else None
        faults = study.fault_of(fault) if fault is not None else ()
        for controller in study.controllers:
            for rep in range(study.n):
                seed, drawn = _draw(study, cell, rep)
                values = {**grid, **drawn}
                tasks.append(DropTask(
                    index=len(tasks), cell=cell, label=controller.label, kind=controller.kind,
                    replicate=rep, seed=seed, values=tuple(values.items()),
                    scenario=build_scenario(study, controller, values, seed), plant=plant,
                    fault=fault, faults=faults))
    return tasks


# ---------------------------------------------------------------------------- columns
def _flat(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return " ".join(str(_flat(v)) for v in value)
    return value


def _scenario_inputs(scenario: DropScenario, kinds: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    blocks = {"planner": "planner"}
    for kind in kinds:
        found = settings_field(kind)
        if found is not None:
            blocks[found[0]] = kind
    for f in dataclasses.fields(scenario):
        value = getattr(scenario, f.name)
        if dataclasses.is_dataclass(value):
            if f.name in blocks:
                for g in dataclasses.fields(value):
                    out[f"{blocks[f.name]}.{g.name}"] = _flat(getattr(value, g.name))
        elif f.name == "wind_from_deg":
            out["wind_from_deg"] = scenario.wind_from
            rel = (scenario.wind_from - math.degrees(scenario.approach_track) + 180.0) % 360.0
            out["wind_from_rel_deg"] = rel - 180.0
        elif f.name != "seed":
            out[f.name] = _flat(value)
    return out


def input_columns(study: Study) -> list[str]:
    """Input columns of ``drops.csv`` for a study (after :data:`ID_COLUMNS`).

    Parameters
    ----------
    study : Study

    Returns
    -------
    list of str
    """
    if study.kind == "simulate":
        return ["case", *_SIM_INPUTS]
    kinds = sorted({c.kind for c in study.controllers})
    names = list(_scenario_inputs(DropScenario(), kinds))
    names.insert(names.index("vehicle") + 1 if "vehicle" in names else 0, "plant")
    if study.faults:
        names[names.index("plant") + 1:names.index("plant") + 1] = ["fault", "fault_spec"]
    extra = [a.key for a in (*study.grid, *study.sample) if a.key not in names]
    return names + extra


def task_inputs(task: DropTask, study_kinds: list[str]) -> dict[str, Any]:
    """The input columns of one task."""
    if task.scenario is None:
        sim = dict(task.simulate)
        sim["inputs"] = ";".join(" ".join(str(v) for v in row) for row in sim["inputs"])
        return {**dict(task.values), **sim}
    inputs = _scenario_inputs(task.scenario, study_kinds)
    out = {**inputs, "plant": task.plant, **dict(task.values)}
    if task.fault is not None:
        out.update({"fault": task.fault, "fault_spec": describe(task.faults)})
    return out


# ---------------------------------------------------------------------------- worker
@functools.lru_cache(maxsize=8)
def _vehicle_model(vehicle: str) -> tuple[Any, Any]:
    """The ``rigid6`` model and glide envelope of a vehicle, built once per worker process."""
    from mpc_parafoil.analysis.polar import glide_polar, turn_performance
    from mpc_parafoil.guidance.envelope import GlideEnvelope
    from mpc_parafoil.model import build_model
    from mpc_parafoil.model.vehicle import load_vehicle

    model = build_model(load_vehicle(vehicle), "rigid6")
    return model, GlideEnvelope.from_polar(glide_polar(model), turn_performance(model))


@functools.lru_cache(maxsize=8)
def _plant_model(vehicle: str, plant: str) -> Any:
    """The model of a vehicle flown as the truth (a ``plant`` other than ``rigid6``), built
    once per worker process."""
    from mpc_parafoil.model import build_model
    from mpc_parafoil.model.vehicle import load_vehicle

    return build_model(load_vehicle(vehicle), plant)


def _ground_offsets(result: DropResult) -> dict[str, float]:
    s = result.scenario
    if s.target != "ground":
        return {}
    chi = s.approach_track
    d = result.log.x[-1, _HORIZONTAL] - np.asarray(s.window_centre[:2], float)  # N, E
    along = float(d @ np.array([math.cos(chi), math.sin(chi)]))
    cross = float(d @ np.array([-math.sin(chi), math.cos(chi)]))
    return {"ground_cross_m": cross, "ground_along_m": along}


def fly_drop(task: DropTask) -> tuple[dict[str, Any], DropResult | None]:
    """Fly one drop and score it.

    Parameters
    ----------
    task : DropTask
        From :func:`study_tasks` (a ``drops`` study).

    Returns
    -------
    row : dict
        Identification, ``status`` (``ok``; ``guidance_error`` when the planner or the guidance
        refused the drop; ``error`` for any other package error, with ``error`` the message;
        a failed flight, ``diverged``, ``pitch_singularity`` or ``stall``, with ``error`` the
        log's ``end_reason`` and no miss distance), metrics and timing.
    result : DropResult or None
        The flown drop (also when it failed); ``None`` when refused or raised.
    """
    if task.scenario is None:
        raise StudyError(f"drop {task.index}: expected a drop task, got a simulate task")
    t0 = time.perf_counter()
    model, envelope = _vehicle_model(task.scenario.vehicle)
    plant = None if task.plant == "rigid6" else _plant_model(task.scenario.vehicle, task.plant)
    status, error, result = "ok", "", None
    metrics: dict[str, Any] = {}
    try:
        result = run_drop(task.scenario, task.kind, model=model,  # type: ignore[arg-type]
                          envelope=envelope, plant=plant, faults=task.faults)
        if result.log.end in FAILURE_STATUSES:  # a failed drop, not a miss
            status, error = str(result.log.end), result.log.end_reason  # the plain value
            metrics = dict(result.metrics)
        else:
            metrics = {**result.metrics, **_ground_offsets(result)}
    except GuidanceError as exc:
        status, error = "guidance_error", f"{type(exc).__name__}: {exc}"
    except MpcParafoilError as exc:
        status, error = "error", f"{type(exc).__name__}: {exc}"
    row = {"index": task.index, "cell": task.cell, "controller": task.label, "kind": task.kind,
           "replicate": task.replicate, "seed": task.seed, "status": status, "error": error,
           **metrics, "wall_time_s": time.perf_counter() - t0,
           "worker": f"{socket.gethostname()}:{os.getpid()}"}
    return row, result


def _fly_simulate(task: DropTask) -> tuple[dict[str, Any], Any]:
    from mpc_parafoil.model import build_model
    from mpc_parafoil.model.vehicle import load_vehicle
    from mpc_parafoil.simulation.simulate import ControlSchedule, release_state, simulate

    t0 = time.perf_counter()
    sim = dict(task.simulate)
    model = build_model(load_vehicle(sim["vehicle"]), sim["formulation"])
    x0 = model.from_rigid6(release_state(altitude=sim["altitude"], u=sim["u0"], w=sim["w0"]))
    schedule = ControlSchedule.steps(*sim["inputs"]) if sim["inputs"] else (0.0, 0.0)
    traj = simulate(model, x0, controls=schedule, t_final=sim["duration"], dt=sim["dt"])
    summary = traj.summary()
    metrics: dict[str, Any] = {"end": summary.pop("status")}
    for key, value in summary.items():
        if isinstance(value, list):
            for k, v in enumerate(value):
                metrics[f"{key}_{k}"] = v
        else:
            metrics[key] = value
    row = {"index": task.index, "cell": task.cell, "controller": task.label, "kind": task.kind,
           "replicate": 0, "seed": 0, "status": "ok", "error": "", **metrics,
           "wall_time_s": time.perf_counter() - t0,
           "worker": f"{socket.gethostname()}:{os.getpid()}"}
    return row, traj


def run_task(task: DropTask) -> dict[str, Any]:
    """Fly one task on a worker and return its row (the function executors run).

    Parameters
    ----------
    task : DropTask

    Returns
    -------
    dict
        See :func:`fly_drop`.
    """
    if task.scenario is None:
        return _fly_simulate(task)[0]
    return fly_drop(task)[0]


def fly_simulate(task: DropTask) -> tuple[dict[str, Any], Any]:
    """Fly one open-loop task of a ``simulate`` study: its row and its trajectory."""
    return _fly_simulate(task)
