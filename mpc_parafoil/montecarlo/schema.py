"""Study definitions: TOML files of ``studies/`` loaded into a frozen, validated :class:`Study`.

A study names a vehicle, controllers with their settings, a grid of scenario cells (every
combination of the ``[grid]`` axes is a cell), axes drawn afresh for every drop (``[sample]``),
the number of drops per controller and cell and a master seed. Everything is checked when the
file is loaded, before any drop is flown: an unknown section, key, controller, vehicle or value
raises :class:`~mpc_parafoil.errors.StudyError` naming the file, the key and what is allowed.

Two kinds of study exist: ``drops`` (guided drops of :func:`~mpc_parafoil.flight.drop.run_drop`) and
``simulate`` (open-loop flights of :func:`~mpc_parafoil.simulation.simulate.simulate` with scheduled
inputs, one per model and case). ``docs/studies.md`` is the reference of the file format.

A ``drops`` study may define labelled faults (``[[faults]]``, :mod:`mpc_parafoil.world.faults`) and
fly them through the ``fault`` key (``[grid]`` or ``[scenario]``; ``"none"`` is the fault-free
baseline). The classes it fills live in :mod:`mpc_parafoil.montecarlo.study` and are handed on
here.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

from mpc_parafoil._checks import is_finite
from mpc_parafoil.errors import MpcParafoilError, StudyError
from mpc_parafoil.flight import drop as drop_module
from mpc_parafoil.flight.drop import DropScenario
from mpc_parafoil.guidance.planner import PlannerSettings
from mpc_parafoil.model import FORMULATIONS
from mpc_parafoil.model.vehicle import available_vehicles, load_vehicle
from mpc_parafoil.montecarlo.cells import build_scenario, cell_values
from mpc_parafoil.montecarlo.study import (
    DERIVED_KEYS,
    MAX_N,
    NO_FAULT,
    PLANTS,
    Axis,
    ControllerSpec,
    FaultSpec,
    Plant,
    SimulateCase,
    SimulateModel,
    Study,
    settings_field,
)
from mpc_parafoil.world.faults import FAULT_KINDS

__all__ = [
    "DERIVED_KEYS",
    "NO_FAULT",
    "PLANTS",
    "Axis",
    "ControllerSpec",
    "FaultSpec",
    "SimulateCase",
    "SimulateModel",
    "Study",
    "load_study",
    "settings_field",
]

_SCENARIO_BLOCKS = ("lmpc", "pole_placement", "nmpc", "planner")
_SCENARIO_EXCLUDED = ("seed",)  # derived from the master seed, never set by hand


# ---------------------------------------------------------------------------- value checks
def _fail(path: Path, key: str, expected: str, got: Any) -> StudyError:
    return StudyError(f"{path}: {key}: expected {expected}, got {got!r}")


def _coerce(value: Any, hint: Any, where: str, path: Path) -> Any:
    """Convert a TOML value to a dataclass field's type, else :class:`StudyError`."""
    origin = get_origin(hint)
    if origin in (types.UnionType, typing.Union):
        options = [a for a in get_args(hint) if a is not type(None)]
        return _coerce(value, options[0], where, path)
    if origin is Literal:
        allowed = list(get_args(hint))
        if value not in allowed:
            raise _fail(path, where, f"one of {allowed}", value)
        return value
    if origin is tuple:
        args = get_args(hint)
        if not isinstance(value, list):
            raise _fail(path, where, "an array", value)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], where, path) for v in value)
        if len(value) != len(args):
            raise _fail(path, where, f"an array of {len(args)} values", value)
        return tuple(_coerce(v, a, where, path) for v, a in zip(value, args, strict=True))
    if hint is bool:
        if not isinstance(value, bool):
            raise _fail(path, where, "true or false", value)
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _fail(path, where, "an integer", value)
        return value
    if hint is float:
        if not is_finite(value):  # also an integer beyond the float range
            raise _fail(path, where, "a finite number", value)
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise _fail(path, where, "a string", value)
        return value
    raise _fail(path, where, "a field that a study file can set (not complex-valued)", value)


def _hints(cls: type) -> dict[str, Any]:
    """Field types of a dataclass (from its defaults when an annotation cannot be resolved)."""
    try:
        return typing.get_type_hints(cls)
    except NameError:
        instance = cls()
        return {f.name: type(getattr(instance, f.name)) for f in dataclasses.fields(cls)}


def _check_keys(table: dict[str, Any], allowed: list[str], path: Path, section: str) -> None:
    for key in table:
        if key not in allowed:
            raise StudyError(f"{path}: [{section}] unknown key {key!r}: expected one of "
                             f"{sorted(allowed)}")


def _array(data: dict[str, Any], key: str, path: Path) -> list[Any]:
    """An array of tables (``[[key]]``), empty when absent, else :class:`StudyError`."""
    value = data.get(key, [])
    if not isinstance(value, list):
        raise _fail(path, f"[[{key}]]", "an array of tables", value)
    return value


def _table(data: dict[str, Any], key: str, path: Path, default: Any = None) -> Any:
    value = data.get(key, default)
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise _fail(path, f"[{key}]", "a table", value)
    return value


# ---------------------------------------------------------------------------- key resolution
def _key_hint(key: str, kinds: set[str], path: Path, section: str) -> Any:
    """The type of a settable key, or :class:`StudyError` listing the allowed keys."""
    if key in DERIVED_KEYS:
        return float
    if key == "plant":
        if section == "sample":
            raise StudyError(f"{path}: [sample] plant: expected it in [scenario] or [grid] "
                             f"(every plant flies the same seeds), got it in [sample]")
        return Plant
    if key == "fault":
        if section == "sample":
            raise StudyError(f"{path}: [sample] fault: expected it in [scenario] or [grid] "
                             f"(every fault flies the same seeds), got it in [sample]")
        return str
    hints = _hints(DropScenario)
    if "." in key:
        block, _, name = key.partition(".")
        classes: dict[str, type] = {"planner": PlannerSettings}
        for kind in kinds:
            found = settings_field(kind)
            if found is not None:
                classes[kind] = found[1]
        if block not in classes:
            raise StudyError(f"{path}: [{section}] key {key!r}: expected a prefix in "
                             f"{sorted(classes)} (controller kinds of this study and planner)")
        cls_hints = _hints(classes[block])
        if name not in cls_hints:
            raise StudyError(f"{path}: [{section}] key {key!r}: expected a field of "
                             f"{classes[block].__name__}, one of {sorted(cls_hints)}")
        return cls_hints[name]
    allowed = [k for k in hints if k not in _SCENARIO_BLOCKS and k not in _SCENARIO_EXCLUDED]
    if key not in allowed:
        known = sorted([*allowed, *(k for k in DERIVED_KEYS if "." not in k), "plant",
                        "fault"])
        raise StudyError(f"{path}: [{section}] unknown key {key!r}: expected one of {known} "
                         f"or <prefix>.<field>")
    return hints[key]


def _check_vehicle(value: str, path: Path, where: str) -> None:
    try:
        load_vehicle(value)
    except MpcParafoilError as exc:
        raise StudyError(f"{path}: {where}: expected a built-in vehicle, one of "
                         f"{available_vehicles()}, or a vehicle .toml path, got {value!r} "
                         f"({exc})") from exc


# ---------------------------------------------------------------------------- loading
_STUDY_KEYS = ["name", "description", "kind", "seed", "n"]
_DROP_SECTIONS = ["study", "scenario", "controllers", "grid", "sample", "choose", "faults"]
_SIM_SECTIONS = ["study", "simulate", "models", "cases"]


def load_study(path: str | Path) -> Study:
    """Load and validate a study definition.

    Parameters
    ----------
    path : str or Path
        A TOML file (see ``docs/studies.md``).

    Returns
    -------
    Study
        Validated: every cell's :class:`DropScenario` and every controller's settings were
        built once.

    Raises
    ------
    StudyError
        If the file is missing or not TOML, or any section, key, controller, vehicle or value is
        unknown or invalid; the message names the file, the key and the allowed values.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise StudyError(f"{p}: expected a readable study file ({exc.strerror})") from exc
    except UnicodeDecodeError as exc:
        raise StudyError(f"{p}: expected a UTF-8 text file ({exc})") from exc
    try:
        data = tomllib.loads(text)
    except ValueError as exc:  # TOMLDecodeError, or int()'s digit limit on a huge integer
        raise StudyError(f"{p}: expected valid TOML ({exc})") from exc
    head = _table(data, "study", p)
    _check_keys(head, _STUDY_KEYS, p, "study")
    kind = head.get("kind", "drops")
    if kind not in ("drops", "simulate"):
        raise _fail(p, "[study] kind", "one of ['drops', 'simulate']", kind)
    _check_keys(data, _DROP_SECTIONS if kind == "drops" else _SIM_SECTIONS, p, "top level")
    name = _coerce(head.get("name", p.stem), str, "[study] name", p)
    seed = _coerce(head.get("seed", 0), int, "[study] seed", p)
    n = _coerce(head.get("n", 1), int, "[study] n", p)
    if seed < 0 or not 1 <= n <= MAX_N:
        raise _fail(p, "[study] seed / n", f"seed >= 0 and n in [1, {MAX_N}]", (seed, n))
    description = _coerce(head.get("description", ""), str, "[study] description", p)
    common = {"name": name, "description": description, "path": str(p), "seed": seed, "n": n}
    if kind == "simulate":
        return _load_simulate(data, p, common)
    return _load_drops(data, p, common)


def _load_controllers(data: dict[str, Any], p: Path) -> tuple[ControllerSpec, ...]:
    raw = data.get("controllers")
    if not isinstance(raw, list) or not raw:
        raise _fail(p, "[[controllers]]", "at least one controller table", raw)
    out: list[ControllerSpec] = []
    for k, entry in enumerate(raw):
        where = f"controllers[{k}]"
        if not isinstance(entry, dict):
            raise _fail(p, where, "a table", entry)
        _check_keys(entry, ["label", "kind", "settings"], p, where)
        kind = entry.get("kind")
        allowed = list(drop_module.CONTROLLERS)
        if kind not in allowed or settings_field(kind) is None:
            raise _fail(p, f"{where}.kind", f"one of {allowed}", kind)
        label = _coerce(entry.get("label", kind), str, f"{where}.label", p)
        if label in (c.label for c in out):
            raise _fail(p, f"{where}.label", "a label used once", label)
        cls = settings_field(kind)[1]  # type: ignore[index]
        settings = _table(entry, "settings", p)
        hints = _hints(cls)
        pairs = []
        for key, value in settings.items():
            if key not in hints:
                raise StudyError(f"{p}: {where}.settings unknown key {key!r}: expected a field "
                                 f"of {cls.__name__}, one of {sorted(hints)}")
            pairs.append((key, _coerce(value, hints[key], f"{where}.settings.{key}", p)))
        out.append(ControllerSpec(label=label, kind=kind, settings=tuple(pairs)))
    return tuple(out)


def _load_axes(table: dict[str, Any], section: str, kinds: set[str], p: Path) -> tuple[Axis, ...]:
    axes = []
    for key, raw in table.items():
        hint = _key_hint(key, kinds, p, section)
        where = f"[{section}] {key}"
        if section == "sample" and isinstance(raw, dict):
            _check_keys(raw, ["uniform"], p, f"sample.{key}")
            lo_hi = raw.get("uniform")
            if hint is not float or not isinstance(lo_hi, list) or len(lo_hi) != 2 \
                    or not all(is_finite(v) for v in lo_hi) \
                    or not lo_hi[0] < lo_hi[1]:
                raise _fail(p, where, "{ uniform = [low, high] } with low < high on a "
                                      "numeric key", raw)
            axes.append(Axis(key=key, uniform=(float(lo_hi[0]), float(lo_hi[1]))))
            continue
        if not isinstance(raw, list) or not raw:
            raise _fail(p, where, "a non-empty array of values", raw)
        values = tuple(_coerce(v, hint, where, p) for v in raw)
        if len(set(map(repr, values))) != len(values):
            raise _fail(p, where, "distinct values", raw)
        if key == "vehicle":
            for v in values:
                _check_vehicle(v, p, where)
        axes.append(Axis(key=key, values=values))
    return tuple(axes)


def _load_drops(data: dict[str, Any], p: Path, common: dict[str, Any]) -> Study:
    controllers = _load_controllers(data, p)
    kinds = {c.kind for c in controllers}
    scenario_table = _table(data, "scenario", p)
    scenario = []
    for key, value in scenario_table.items():
        hint = _key_hint(key, kinds, p, "scenario")
        scenario.append((key, _coerce(value, hint, f"[scenario] {key}", p)))
        if key == "vehicle":
            _check_vehicle(value, p, "[scenario] vehicle")
    grid = _load_axes(_table(data, "grid", p), "grid", kinds, p)
    sample = _load_axes(_table(data, "sample", p), "sample", kinds, p)
    keys = [k for k, _ in scenario] + [a.key for a in grid] + [a.key for a in sample]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise StudyError(f"{p}: keys {twice}: expected each key in only one of [scenario], "
                         f"[grid] and [sample]")
    if "wind_from_rel_deg" in keys and "wind_from_deg" in keys:
        raise StudyError(f"{p}: wind_from_rel_deg and wind_from_deg: expected at most one")
    faults = _load_faults(data, p)
    _check_fault_key(faults, scenario, grid, p)
    choose = _table(data, "choose", p)
    _check_keys(choose, ["metric", "max_mean_solve_time_ms"], p, "choose")
    limit = choose.get("max_mean_solve_time_ms", math.inf)
    if limit != math.inf and not (is_finite(limit) and limit > 0):
        raise _fail(p, "[choose] max_mean_solve_time_ms", "a positive time in ms", limit)
    metric = choose.get("metric", "")
    allowed_metrics = ["cep50_m", "cep90_m", "mean_miss_m", "cross_track_rms_m"]
    if choose and metric not in allowed_metrics:
        raise _fail(p, "[choose] metric", f"one of {allowed_metrics}", metric)
    study = Study(kind="drops", scenario=tuple(scenario), controllers=controllers,
                  grid=grid, sample=sample,
                  choose_metric=metric,
                  choose_max_solve_ms=_coerce(limit, float, "[choose] max_mean_solve_time_ms",
                                              p) if limit != math.inf else math.inf,
                  faults=faults, **common)
    _validate_cells(study, p)
    return study


def _load_faults(data: dict[str, Any], p: Path) -> tuple[FaultSpec, ...]:
    """The ``[[faults]]`` entries: ``label``, ``kind`` and the fields of the kind's class."""
    out: list[FaultSpec] = []
    for k, entry in enumerate(_array(data, "faults", p)):
        where = f"faults[{k}]"
        if not isinstance(entry, dict):
            raise _fail(p, where, "a table", entry)
        kind = entry.get("kind")
        if kind not in FAULT_KINDS:
            raise _fail(p, f"{where}.kind", f"one of {sorted(FAULT_KINDS)}", kind)
        cls = FAULT_KINDS[kind]
        fields = dataclasses.fields(cls)
        _check_keys(entry, ["label", "kind", *(f.name for f in fields)], p, where)
        label = _coerce(entry.get("label", kind), str, f"{where}.label", p)
        if label == NO_FAULT or label in (f.label for f in out):
            raise _fail(p, f"{where}.label", f"a label used once and not {NO_FAULT!r} (the "
                                             f"fault-free baseline)", label)
        hints = _hints(cls)
        values = {}
        for f in fields:
            if f.name in entry:
                values[f.name] = _coerce(entry[f.name], hints[f.name], f"{where}.{f.name}", p)
            elif f.default is dataclasses.MISSING:
                raise StudyError(f"{p}: {where}.{f.name}: expected a value (a field of "
                                 f"{cls.__name__} without default), got none")
        try:
            fault = cls(**values)
        except MpcParafoilError as exc:
            raise StudyError(f"{p}: {where} ({label}): {exc}") from exc
        out.append(FaultSpec(label=label, faults=(fault,)))
    return tuple(out)


def _check_fault_key(faults: tuple[FaultSpec, ...], scenario: list[tuple[str, Any]],
                     grid: tuple[Axis, ...], p: Path) -> None:
    """The ``fault`` values name ``[[faults]]`` labels (or ``"none"``), and the faults are used."""
    allowed = [NO_FAULT, *(f.label for f in faults)]
    used = [v for k, v in scenario if k == "fault"]
    where = "[scenario] fault"
    for axis in grid:
        if axis.key == "fault":
            used, where = list(axis.values), "[grid] fault"
    for value in used:
        if value not in allowed:
            raise _fail(p, where, f"one of {allowed} (the [[faults]] labels)", value)
    if faults and not used:
        raise StudyError(f"{p}: [[faults]]: expected the fault key in [grid] or [scenario] to "
                         f"fly them (e.g. fault = {allowed}), got no fault key")


def _validate_cells(study: Study, p: Path) -> None:
    """Build every cell's scenario (with each sample value) once, so bad values fail now."""
    probes: list[dict[str, Any]] = [{}]
    for axis in study.sample:
        choices = axis.values if axis.uniform is None else axis.uniform
        probes = [{**pr, axis.key: v} for pr in probes[:1] for v in choices] + probes[1:]
    for cell in range(study.n_cells):
        values = cell_values(study, cell)
        for probe in probes:
            for controller in study.controllers:
                try:
                    build_scenario(study, controller, {**values, **probe}, seed=0)
                except MpcParafoilError as exc:
                    raise StudyError(f"{p}: cell {values} with {probe or 'no samples'}, "
                                     f"controller {controller.label!r}: {exc}") from exc


def _load_simulate(data: dict[str, Any], p: Path, common: dict[str, Any]) -> Study:
    sim = _table(data, "simulate", p)
    defaults = {"altitude": 200.0, "dt": 0.01, "u0": 7.0, "w0": 2.0}
    _check_keys(sim, list(defaults), p, "simulate")
    values = {k: _coerce(sim.get(k, v), float, f"[simulate] {k}", p)
              for k, v in defaults.items()}
    if values["altitude"] <= 0 or values["dt"] <= 0:
        raise _fail(p, "[simulate] altitude / dt", "positive values", sim)
    models = []
    for k, entry in enumerate(_array(data, "models", p)):
        where = f"models[{k}]"
        if not isinstance(entry, dict):
            raise _fail(p, where, "a table", entry)
        _check_keys(entry, ["label", "vehicle", "formulation"], p, where)
        formulation = entry.get("formulation", "rigid6")
        if formulation not in FORMULATIONS:
            raise _fail(p, f"{where}.formulation", f"one of {list(FORMULATIONS)}", formulation)
        vehicle = _coerce(entry.get("vehicle", DropScenario().vehicle), str, f"{where}.vehicle",
                          p)
        _check_vehicle(vehicle, p, f"{where}.vehicle")
        models.append(SimulateModel(label=_coerce(entry.get("label", formulation), str,
                                                  f"{where}.label", p),
                                    vehicle=vehicle, formulation=formulation))
    if not models:
        raise _fail(p, "[[models]]", "at least one model table", data.get("models"))
    cases = []
    for k, entry in enumerate(_array(data, "cases", p)):
        where = f"cases[{k}]"
        if not isinstance(entry, dict):
            raise _fail(p, where, "a table", entry)
        _check_keys(entry, ["name", "duration", "inputs", "figures"], p, where)
        duration = _coerce(entry.get("duration", 60.0), float, f"{where}.duration", p)
        inputs = _coerce(entry.get("inputs", []), tuple[tuple[float, float, float], ...],
                         f"{where}.inputs", p)
        for t0, ds, da in inputs:
            if not (0.0 <= t0 < duration and 0.0 <= ds <= 1.0 and -1.0 <= da <= 1.0):
                raise _fail(p, f"{where}.inputs", "[t_start in [0, duration), delta_s in "
                                                  "[0, 1], delta_a in [-1, 1]] rows",
                            [t0, ds, da])
        if duration <= 0:
            raise _fail(p, f"{where}.duration", "a positive time in s", duration)
        cases.append(SimulateCase(
            name=_coerce(entry.get("name", f"case{k}"), str, f"{where}.name", p),
            duration=duration, inputs=inputs,
            figures=_coerce(entry.get("figures", []), tuple[str, ...], f"{where}.figures", p)))
    if not cases:
        raise _fail(p, "[[cases]]", "at least one case table", data.get("cases"))
    return Study(kind="simulate", models=tuple(models), cases=tuple(cases),
                 simulate=tuple(values.items()), **common)
