"""Property-based checks of the file loaders and the path constructors.

* Vehicle files (:func:`~mpc_parafoil.model.vehicle.load_vehicle`): the shipped ``models/*.toml``
are
  parsed, mutated (a key dropped, an unknown key added, a value replaced by one of the wrong
  type, NaN, +-inf, an integer beyond the float range, a table, an empty table, or a zero or
  negative mass, length or inertia), written back as TOML and loaded: every mutation must raise
  :class:`~mpc_parafoil.errors.VehicleError` naming the field. Random bytes, random text and
  random TOML documents must give a ``VehicleError`` and nothing else.
* Study files (:func:`~mpc_parafoil.montecarlo.schema.load_study`): the same mutations of the
  shipped ``studies/*.toml`` and of a small study; a value of the wrong type or an unknown key
  must raise :class:`~mpc_parafoil.errors.StudyError` naming the key.
* Trajectory files (``Trajectory.from_csv``, ``from_npz``): random or damaged files raise
  :class:`~mpc_parafoil.errors.SimulationError` and nothing else.
* Paths (:class:`~mpc_parafoil.guidance.path.PathDatabase`, ``from_segments``, ``point_at``,
  ``locate``, ``sample``) and the planner's arguments: malformed input raises
  :class:`~mpc_parafoil.errors.GuidanceError`; well-formed random paths construct and keep their
  geometry (``point_at(h)`` is on the path at altitude ``h``).

The fuzz harness ``fuzz/toml_loaders.py`` is run here over its seed corpus, so that it cannot
rot. Every run draws the same examples (``derandomize=True``, no example database).
"""

from __future__ import annotations

import copy
import importlib.util
import itertools
import json
import math
import re
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from mpc_parafoil.errors import GuidanceError, SimulationError, StudyError, VehicleError
from mpc_parafoil.guidance.envelope import GlideEnvelope
from mpc_parafoil.guidance.path import PathDatabase
from mpc_parafoil.guidance.planner import GroundTarget, PlannerSettings, WindowTarget, plan
from mpc_parafoil.model.vehicle import Vehicle, load_vehicle, vehicle_from_dict
from mpc_parafoil.montecarlo.schema import Study, load_study
from mpc_parafoil.simulation.trajectory import Trajectory

ROOT = Path(__file__).resolve().parents[1]
MODELS = sorted((ROOT / "models").glob("*.toml"))
STUDIES = sorted((ROOT / "studies").glob("*.toml"))

FUZZ = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

HUGE = 10**400

SMALL_STUDY = """
[study]
name = "small"
description = "two controllers, two cells"
seed = 3
n = 1

[scenario]
release_height = 40.0
window_centre = [0.0, 0.0, 10.0]

[[controllers]]
label = "mpc"
kind = "lmpc"
settings = { dt = 0.5, horizon = 6 }

[[controllers]]
label = "pp"
kind = "pp"

[grid]
wind_speed = [0.0, 2.0]

[sample]
turbulence = ["none", "light"]
release_offset = { uniform = [-5.0, 5.0] }

[choose]
metric = "cep50_m"
max_mean_solve_time_ms = 50.0
"""


# ---------------------------------------------------------------------------- TOML writer
def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # nan, inf, -inf and 1e-05 are TOML as written
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_toml_value(str(k))} = {_toml_value(v)}"
                               for k, v in value.items()) + "}"
    raise TypeError(f"not a TOML value: {value!r}")  # pragma: no cover


def dump_toml(data: dict[str, Any]) -> str:
    """Every top-level key as one ``key = value`` line (tables inline)."""
    return "".join(f"{_toml_value(str(k))} = {_toml_value(v)}\n" for k, v in data.items())


def _write(tmp: Path, text: str | bytes, name: str = "fuzzed.toml") -> Path:
    path = tmp / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


# ---------------------------------------------------------------------------- mutations
Path_ = tuple[str | int, ...]


def _nodes(data: Any, prefix: Path_ = ()) -> Iterator[tuple[Path_, Any]]:
    """Every (path, value) below ``data``, tables and arrays included (not the root)."""
    items = data.items() if isinstance(data, dict) else enumerate(data) \
        if isinstance(data, list) else ()
    for key, value in items:
        yield (*prefix, key), value
        yield from _nodes(value, (*prefix, key))


def _get(data: Any, path: Path_) -> Any:
    for key in path:
        data = data[key]
    return data


def _set(data: Any, path: Path_, value: Any) -> Any:
    out = copy.deepcopy(data)
    _get(out, path[:-1])[path[-1]] = value
    return out


def _drop(data: Any, path: Path_) -> Any:
    out = copy.deepcopy(data)
    del _get(out, path[:-1])[path[-1]]
    return out


def _named(path: Path_) -> str:
    """The last table key on a path: what an error about that value must name."""
    return str([k for k in path if isinstance(k, str)][-1])


def _names(message: str, key: str) -> bool:
    return key in message or repr(key) in message


def _wrong_type_for(value: Any) -> st.SearchStrategy[Any]:
    """Values of another TOML type than ``value`` (an int counts as a float, not vice versa)."""
    table = st.one_of(st.just({}), st.just({"x": 1.0}), st.just({"a": {"b": [1, 2]}}))
    special = st.sampled_from([math.nan, math.inf, -math.inf])
    if isinstance(value, bool):
        return st.one_of(st.text(max_size=5), st.integers(-3, 3), st.floats(), table)
    if isinstance(value, int | float):
        return st.one_of(st.text(max_size=5), st.booleans(), table, st.just([1.0, 2.0]),
                         special, st.sampled_from([HUGE, -HUGE]),
                         st.just(1.5) if isinstance(value, int) else st.nothing())
    if isinstance(value, str):
        return st.one_of(st.integers(), st.floats(), st.booleans(), table,
                         st.lists(st.integers(), max_size=2))
    if isinstance(value, list):
        return st.one_of(st.text(max_size=5), st.integers(), st.booleans(), special)
    return st.one_of(st.text(max_size=5), st.integers(), st.just([1, 2]))  # a table


def _unknown_key(known: set[str]) -> st.SearchStrategy[str]:
    return st.text(min_size=1, max_size=12).filter(lambda k: k not in known and "." not in k)


# ---------------------------------------------------------------------------- vehicle files
VEHICLE_DATA = {p.stem: tomllib.loads(p.read_text(encoding="utf-8")) for p in MODELS}
_VEHICLE_KEYS = {str(k) for d in VEHICLE_DATA.values() for p, _ in _nodes(d) for k in p
                 if isinstance(k, str)}
_POSITIVE = ["environment.gravity", "environment.air_density", "mass.mass", "canopy.span",
             "canopy.chord", "canopy.area", "canopy.thickness", "actuator.rate_limit_ds",
             "actuator.rate_limit_da"]
_NON_NEGATIVE = ["canopy.arc_height", "payload.drag_area", "payload.drag_coefficient",
                 "apparent_mass.k_a", "apparent_mass.k_b", "apparent_mass.k_c",
                 "apparent_mass.k_ia", "apparent_mass.k_ib", "apparent_mass.k_ic",
                 "actuator.time_constant", "joint.canopy_mass"]


def _vehicle_paths(data: dict[str, Any]) -> list[Path_]:
    return [p for p, _ in _nodes(data)]


def test_toml_writer_round_trips_every_shipped_file() -> None:
    for path in [*MODELS, *STUDIES]:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        assert tomllib.loads(dump_toml(data)) == data, path.name


@pytest.mark.parametrize("name", sorted(VEHICLE_DATA))
def test_unmutated_vehicle_loads_through_the_writer(tmp_path: Path, name: str) -> None:
    vehicle = load_vehicle(_write(tmp_path, dump_toml(VEHICLE_DATA[name])))
    assert vehicle == load_vehicle(name)


@FUZZ
@given(data=st.data())
def test_vehicle_value_of_wrong_type_is_named(tmp_path: Path, data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(sorted(VEHICLE_DATA)), label="vehicle")
    base = VEHICLE_DATA[name]
    path = data.draw(st.sampled_from(_vehicle_paths(base)), label="path")
    value = data.draw(_wrong_type_for(_get(base, path)), label="value")
    with pytest.raises(VehicleError) as info:
        load_vehicle(_write(tmp_path, dump_toml(_set(base, path, value))))
    message = str(info.value)
    where = ".".join(str(k) for k in path if isinstance(k, str))
    assert where in message or _names(message, _named(path)), message
    assert "\n" not in message.strip() or "\n" in str(path), message


@FUZZ
@given(data=st.data())
def test_vehicle_dropped_or_unknown_key_is_named(tmp_path: Path, data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(sorted(VEHICLE_DATA)), label="vehicle")
    base = VEHICLE_DATA[name]
    tables = [(), *[p for p, v in _nodes(base) if isinstance(v, dict)]]
    if data.draw(st.booleans(), label="drop"):
        path = data.draw(st.sampled_from(_vehicle_paths(base)), label="path")
        if path == ("joint",):
            return  # the one optional section
        mutated, key = _drop(base, path), _named(path)
        if isinstance(path[-1], int):  # an element of a vector or matrix: a short array
            key = _named(path)
    else:
        table = data.draw(st.sampled_from(tables), label="table")
        key = data.draw(_unknown_key(_VEHICLE_KEYS), label="key")
        mutated = copy.deepcopy(base)
        _get(mutated, table)[key] = data.draw(st.one_of(st.floats(), st.text(max_size=3)))
    with pytest.raises(VehicleError) as info:
        load_vehicle(_write(tmp_path, dump_toml(mutated)))
    assert _names(str(info.value), key), str(info.value)


@FUZZ
@given(data=st.data())
def test_vehicle_zero_or_negative_physical_value_is_named(tmp_path: Path,
                                                          data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(sorted(VEHICLE_DATA)), label="vehicle")
    base = VEHICLE_DATA[name]
    where = data.draw(st.sampled_from([*_POSITIVE, *_NON_NEGATIVE, "mass.inertia",
                                       "joint.stiffness", "joint.damping"]), label="field")
    section, key = where.split(".")
    if section not in base:
        return
    strictly = where in _POSITIVE or where == "mass.inertia"
    bad = data.draw(st.floats(-1e4, 0.0, exclude_max=not strictly), label="value")
    if where == "mass.inertia":  # a zero or negative principal value
        i = data.draw(st.integers(0, 2), label="axis")
        path: Path_ = (section, key, i, i)
    elif key in ("stiffness", "damping"):
        path = (section, key, data.draw(st.integers(0, 2), label="axis"))
        bad = min(bad, -1e-3)
    else:
        path = (section, key)
    with pytest.raises(VehicleError) as info:
        load_vehicle(_write(tmp_path, dump_toml(_set(base, path, bad))))
    assert where in str(info.value), str(info.value)


@FUZZ
@given(data=st.data())
def test_vehicle_section_replaced_by_empty_or_foreign_table(tmp_path: Path,
                                                            data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(sorted(VEHICLE_DATA)), label="vehicle")
    base = VEHICLE_DATA[name]
    section = data.draw(st.sampled_from([k for k, v in base.items() if isinstance(v, dict)]),
                        label="section")
    other = data.draw(st.sampled_from([k for k, v in base.items()
                                       if isinstance(v, dict) and k != section]))
    value = data.draw(st.sampled_from([{}, base[other]]), label="table")
    with pytest.raises(VehicleError) as info:
        load_vehicle(_write(tmp_path, dump_toml(_set(base, (section,), value))))
    assert section in str(info.value), str(info.value)


_TOML_SCALARS = st.one_of(st.booleans(), st.integers(), st.floats(), st.text(max_size=8),
                          st.sampled_from([HUGE, -HUGE]))


def _toml_docs(keys: list[str]) -> st.SearchStrategy[dict[str, Any]]:
    key = st.one_of(st.sampled_from(keys), st.text(min_size=1, max_size=6))
    values = st.recursive(_TOML_SCALARS, lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(key, inner, max_size=4)), max_leaves=12)
    return st.dictionaries(key, values, max_size=6)


@FUZZ
@given(blob=st.one_of(st.binary(max_size=400), st.text(max_size=400).map(str.encode)))
def test_vehicle_random_bytes_raise_vehicle_error(tmp_path: Path, blob: bytes) -> None:
    try:
        load_vehicle(_write(tmp_path, blob))
    except VehicleError:
        pass


@FUZZ
@given(doc=_toml_docs(sorted(_VEHICLE_KEYS)))
def test_vehicle_random_toml_raises_vehicle_error(tmp_path: Path, doc: dict[str, Any]) -> None:
    try:
        out = load_vehicle(_write(tmp_path, dump_toml(doc)))
    except VehicleError:
        return
    assert isinstance(out, Vehicle)  # pragma: no cover - random tables are never a vehicle


@FUZZ
@given(doc=_toml_docs(sorted(_VEHICLE_KEYS)))
def test_vehicle_from_dict_random_mapping(doc: dict[str, Any]) -> None:
    try:
        vehicle_from_dict(doc)
    except VehicleError:
        pass


@pytest.mark.parametrize("name", ["a" * 5000, "x/" + "b" * 300 + ".toml", 5, None],
                         ids=["long-name", "long-component", "int", "none"])
def test_vehicle_name_that_is_not_a_path_is_a_vehicle_error(name: Any) -> None:
    with pytest.raises(VehicleError, match=r"^vehicle: expected"):
        load_vehicle(name)


def _splice(text: str, data: st.DataObject) -> bytes:
    raw = text.encode()
    at = data.draw(st.integers(0, len(raw)), label="at")
    cut = data.draw(st.integers(0, 40), label="cut")
    insert = data.draw(st.one_of(st.binary(max_size=12), st.sampled_from(
        [b"=", b"[", b"]", b"\"", b"\n", b"nan", b"1e999", b"{", b"9" * 5000, b"\xff"])))
    return raw[:at] + insert + raw[at + cut:]


@FUZZ
@given(data=st.data())
def test_spliced_shipped_files_raise_only_package_errors(tmp_path: Path,
                                                         data: st.DataObject) -> None:
    """Byte-level damage to a real file: it still loads (a comment was hit), or the loader's
    own error comes out."""
    source = data.draw(st.sampled_from([*MODELS, *STUDIES]), label="file")
    path = _write(tmp_path, _splice(source.read_text(encoding="utf-8"), data))
    loader = load_study if source.parent.name == "studies" else load_vehicle
    try:
        loader(path)
    except (VehicleError, StudyError):
        pass


# ---------------------------------------------------------------------------- study files
STUDY_DATA = {p.stem: tomllib.loads(p.read_text(encoding="utf-8")) for p in STUDIES}
STUDY_DATA["small"] = tomllib.loads(SMALL_STUDY)
_STUDY_KEYS = {str(k) for d in STUDY_DATA.values() for p, _ in _nodes(d) for k in p
               if isinstance(k, str)}
# studies quick enough to load many times (crosswind builds 10 cells x 13 probes x 2)
_QUICK = ["small", "horizon_tuning", "seed_replication", "crosswind_ninedof"]


def _study_text(data: dict[str, Any]) -> str:
    return dump_toml(data)


def test_small_study_loads(tmp_path: Path) -> None:
    study = load_study(_write(tmp_path, SMALL_STUDY, "small.toml"))
    assert isinstance(study, Study) and study.n_cells == 2 and study.labels == ("mpc", "pp")


@pytest.mark.parametrize("name", sorted(STUDY_DATA))
def test_unmutated_study_loads_through_the_writer(tmp_path: Path, name: str) -> None:
    study = load_study(_write(tmp_path, _study_text(STUDY_DATA[name]), f"{name}.toml"))
    assert study.n_drops > 0


@FUZZ
@given(data=st.data())
def test_study_value_of_wrong_type_is_named(tmp_path: Path, data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(_QUICK), label="study")
    base = STUDY_DATA[name]
    path = data.draw(st.sampled_from([p for p, _ in _nodes(base)]), label="path")
    value = data.draw(_wrong_type_for(_get(base, path)), label="value")
    if isinstance(_get(base, path), dict) and value == {}:
        return  # an empty table where a table is expected is not of the wrong type
    with pytest.raises(StudyError) as info:
        load_study(_write(tmp_path, _study_text(_set(base, path, value))))
    assert _names(str(info.value), _named(path)), str(info.value)


@FUZZ
@given(data=st.data())
def test_study_unknown_key_is_named(tmp_path: Path, data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(_QUICK), label="study")
    base = STUDY_DATA[name]
    tables = [(), *[p for p, v in _nodes(base) if isinstance(v, dict)]]
    table = data.draw(st.sampled_from(tables), label="table")
    key = data.draw(_unknown_key(_STUDY_KEYS | {"vehicle", "plant", "seed"}), label="key")
    mutated = copy.deepcopy(base)
    _get(mutated, table)[key] = data.draw(st.one_of(st.floats(0, 1), st.text(max_size=3)))
    with pytest.raises(StudyError) as info:
        load_study(_write(tmp_path, _study_text(mutated)))
    assert _names(str(info.value), key), str(info.value)


@FUZZ
@given(data=st.data())
def test_study_dropped_key_or_emptied_table_loads_or_is_a_study_error(
        tmp_path: Path, data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(_QUICK), label="study")
    base = STUDY_DATA[name]
    path = data.draw(st.sampled_from([p for p, _ in _nodes(base)]), label="path")
    mutated = _drop(base, path) if data.draw(st.booleans(), label="drop") or \
        not isinstance(_get(base, path), dict) else _set(base, path, {})
    try:
        study = load_study(_write(tmp_path, _study_text(mutated)))
    except StudyError:
        return
    assert study.n_drops >= 1


@FUZZ
@given(blob=st.one_of(st.binary(max_size=400), st.text(max_size=400).map(str.encode)))
def test_study_random_bytes_raise_study_error(tmp_path: Path, blob: bytes) -> None:
    try:
        load_study(_write(tmp_path, blob))
    except StudyError:
        pass


@FUZZ
@given(doc=_toml_docs(sorted(_STUDY_KEYS)))
def test_study_random_toml_raises_study_error(tmp_path: Path, doc: dict[str, Any]) -> None:
    try:
        load_study(_write(tmp_path, dump_toml(doc)))
    except StudyError:
        pass


@pytest.mark.parametrize(("old", "new", "match"), [
    ("seed = 3", "seed = " + "9" * 5000, r"expected valid TOML"),
    ("release_height = 40.0", "release_height = " + "9" * 400, r"release_height: expected a "
                                                               r"finite number"),
    ('description = "two controllers, two cells"', "description = 5",
     r"\[study\] description: expected a string"),
    ("uniform = [-5.0, 5.0]", "uniform = [-5.0, inf]", r"release_offset: expected \{ uniform"),
    ("uniform = [-5.0, 5.0]", "uniform = [true, 5.0]", r"release_offset: expected \{ uniform"),
    ("max_mean_solve_time_ms = 50.0", "max_mean_solve_time_ms = -1.0",
     r"max_mean_solve_time_ms: expected a positive time"),
    ('kind = "pp"', 'kind = "pp"\nsettings = { u_lower = [0.0, "-1"] }',
     r"controllers\[1\]\.settings\.u_lower: expected a finite number"),
], ids=["huge-int-literal", "huge-int-float", "description", "uniform-inf", "uniform-bool",
        "negative-limit", "input-box"])
def test_study_defects_found_by_fuzzing(tmp_path: Path, old: str, new: str, match: str) -> None:
    assert old in SMALL_STUDY
    with pytest.raises(StudyError, match=match):
        load_study(_write(tmp_path, SMALL_STUDY.replace(old, new, 1)))


@pytest.mark.parametrize("text", [
    '[study]\nkind = "simulate"\n\nmodels = 5\n',
    '[study]\nkind = "simulate"\n\n[[models]]\nlabel = "a"\n\n[cases]\nname = "x"\n',
], ids=["models-not-array", "cases-a-table"])
def test_simulate_study_arrays_of_tables(tmp_path: Path, text: str) -> None:
    with pytest.raises(StudyError, match=r"(models|cases)"):
        load_study(_write(tmp_path, text))


def test_study_file_not_utf8(tmp_path: Path) -> None:
    with pytest.raises(StudyError, match=r"expected a UTF-8 text file"):
        load_study(_write(tmp_path, b"[study]\nname = \"\xff\"\n"))


# ---------------------------------------------------------------------------- paths, planner
def _descending_paths() -> st.SearchStrategy[np.ndarray]:
    return st.integers(2, 6).flatmap(lambda k: st.tuples(
        st.lists(st.tuples(st.floats(-500, 500), st.floats(-500, 500)), min_size=k, max_size=k),
        st.lists(st.floats(0.5, 50.0), min_size=k - 1, max_size=k - 1),
        st.floats(0.0, 200.0),
    )).map(lambda t: np.column_stack([
        np.array(t[0]), t[2] + np.concatenate([[0.0], np.cumsum(t[1])])[::-1]]))


_NOT_WAYPOINTS = st.one_of(
    st.none(), st.text(max_size=5), st.integers(), st.floats(), st.just({}),
    st.lists(st.floats(), max_size=3),
    st.lists(st.lists(st.one_of(st.floats(), st.text(max_size=1), st.none()), max_size=4),
             max_size=4),
    st.just([[0.0, 0.0, 10.0], [1.0, 0.0]]), st.just([[0.0, 0.0, 10.0], [1.0, 0.0, HUGE]]),
    st.just([[0.0, 0.0, 10.0], [1.0, 0.0, 10.0]]), st.just([["0", "0", "9"], ["1", "0", "1"]]),
    st.just([[0.0, 0.0, 1 + 2j], [1.0, 0.0, 0.0]]),
)


@FUZZ
@given(waypoints=_NOT_WAYPOINTS)
def test_malformed_waypoints_raise_guidance_error(waypoints: Any) -> None:
    try:
        path = PathDatabase(waypoints)
    except GuidanceError as exc:
        assert re.match(r"^(waypoints|segment \d+): expected", str(exc)), str(exc)
        return
    wp = path.waypoints  # only a real descending path can get through
    assert wp.shape[1] == 3 and wp.shape[0] >= 2 and np.all(np.diff(wp[:, 2]) < 0)


@FUZZ
@given(wp=_descending_paths(), s=st.floats(0.0, 1.0))
def test_random_descending_path_keeps_its_geometry(wp: np.ndarray, s: float) -> None:
    path = PathDatabase(wp)
    h = path.bottom + s * (path.top - path.bottom)
    p = path.point_at(h)
    assert_allclose(p[2], h, atol=1e-9, err_msg="point_at(h) is at altitude h")
    where = path.locate(p)
    assert abs(where.cross) < 1e-6 * max(1.0, path.length()), "the path point is on the path"
    assert 0.0 <= where.along <= path.length() + 1e-9
    rebuilt = PathDatabase.from_segments(list(itertools.pairwise(wp)))
    assert_allclose(rebuilt.waypoints, path.waypoints, err_msg="from_segments round trip")


_BAD_SCALAR = st.one_of(st.none(), st.text(max_size=4), st.sampled_from(
    [math.nan, math.inf, -math.inf, HUGE, [1.0], {}, 1 + 1j]))
_BAD_POSITION = st.one_of(st.none(), st.text(max_size=4), st.just({}), st.floats(),
                          st.lists(st.floats(-10, 10), max_size=2),
                          st.just([0.0, math.nan, 1.0]), st.just(["a", "b", "c"]),
                          st.just([[0.0], [1.0, 2.0]]))


@FUZZ
@given(altitude=_BAD_SCALAR, spacing=_BAD_SCALAR, position=_BAD_POSITION)
def test_path_queries_refuse_malformed_arguments(altitude: Any, spacing: Any,
                                                 position: Any) -> None:
    path = PathDatabase(np.array([[0.0, 0.0, 50.0], [100.0, 0.0, 10.0]]))
    with pytest.raises(GuidanceError, match=r"^altitude: expected"):
        path.point_at(altitude)
    with pytest.raises(GuidanceError, match=r"^spacing: expected"):
        path.sample(spacing)
    with pytest.raises(GuidanceError, match=r"^position: expected"):
        path.locate(position)


_NOT_SEGMENTS = st.one_of(
    st.none(), st.integers(), st.text(max_size=4), st.just([(1,)]), st.just([([0, 0, 1],)]),
    st.just([([0, 0, 1], [1, [2], 0])]), st.just([("abc", "def")]), st.just([5]),
    st.just([([0, 0, 10], [1, 0, 5], [2, 0, 1])]), st.just([([0, 0, 1], [1, 0, math.nan])]),
)


@FUZZ
@given(segments=_NOT_SEGMENTS)
def test_malformed_segments_raise_guidance_error(segments: Any) -> None:
    with pytest.raises(GuidanceError, match=r"^(segments?|segment \d+|waypoints)\b"):
        PathDatabase.from_segments(segments)


ENVELOPE = GlideEnvelope(np.array([0.0, 0.5, 1.0]), np.array([9.0, 8.0, 7.0]),
                         np.array([3.2, 3.4, 3.9]), min_turn_radius=20.0, max_turn_rate=0.5)


@FUZZ
@given(which=st.sampled_from(["release_position", "release_heading", "target", "wind",
                              "settings", "envelope"]), data=st.data())
def test_plan_refuses_malformed_arguments(which: str, data: st.DataObject) -> None:
    args: dict[str, Any] = {"release_position": [-150.0, 0.0, 80.0], "release_heading": 0.0,
                            "target": WindowTarget(np.array([0.0, 0.0, 10.0]), 180.0),
                            "envelope": ENVELOPE, "wind": [0.0, 0.0, 0.0],
                            "settings": PlannerSettings()}
    bad = {"release_position": _BAD_POSITION, "wind": _BAD_POSITION,
           "release_heading": _BAD_SCALAR,
           "target": st.one_of(st.none(), st.just([0.0, 0.0, 0.0]), st.just(ENVELOPE)),
           "settings": st.one_of(st.just({}), st.just(ENVELOPE), st.text(max_size=3)),
           "envelope": st.one_of(st.none(), st.just(PlannerSettings()), st.just([1.0]))}[which]
    args[which] = data.draw(bad, label=which)
    with pytest.raises(GuidanceError) as info:
        plan(**args)
    assert which in str(info.value), str(info.value)


def test_ground_target_accepts_a_track() -> None:
    target = GroundTarget([0, 0, 0], final_track_deg=45)
    assert target.final_track_deg == 45 and target.position.tolist() == [0.0, 0.0, 0.0]


# ---------------------------------------------------------------------------- trajectories
def _small_trajectory() -> Trajectory:
    n = 4
    t = np.linspace(0.0, 0.3, n)
    x = np.tile(np.array([0.0, 0.0, 100.0, 0, 0.1, 0, 7.0, 0.0, 2.0, 0, 0, 0]), (n, 1))
    return Trajectory(t=t, x=x, u=np.full((n, 2), 0.25), wind=np.zeros((n, 3)),
                      air=np.tile([7.3, 0.28, 0.0], (n, 1)), meta={"vehicle": "warg-2006"})


@pytest.mark.parametrize("kind", ["csv", "npz"])
def test_trajectory_round_trip(tmp_path: Path, kind: str) -> None:
    traj = _small_trajectory()
    path = getattr(traj, f"to_{kind}")(tmp_path / f"t.{kind}")
    back = getattr(Trajectory, f"from_{kind}")(path)
    assert_allclose(back.x, traj.x, rtol=0, atol=0, err_msg="values round-trip exactly")
    assert back.meta == traj.meta


@FUZZ
@given(data=st.data())
def test_trajectory_files_damaged_or_random_raise_simulation_error(
        tmp_path: Path, data: st.DataObject) -> None:
    kind = data.draw(st.sampled_from(["csv", "npz"]), label="kind")
    good = getattr(_small_trajectory(), f"to_{kind}")(tmp_path / f"good.{kind}").read_bytes()
    if data.draw(st.booleans(), label="random"):
        blob = data.draw(st.binary(max_size=300), label="bytes")
    else:  # damage a real file: cut, overwrite or insert bytes
        at = data.draw(st.integers(0, len(good)), label="at")
        blob = good[:at] + data.draw(st.binary(max_size=8), label="insert") + \
            good[at + data.draw(st.integers(0, 30), label="cut"):]
    path = _write(tmp_path, blob, f"fuzzed.{kind}")
    try:
        getattr(Trajectory, f"from_{kind}")(path)
    except SimulationError:
        pass


# ---------------------------------------------------------------------------- fuzz harness
def _harness() -> Any:
    spec = importlib.util.spec_from_file_location("fuzz_toml_loaders",
                                                  ROOT / "fuzz" / "toml_loaders.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_fuzz_harness_runs_over_its_seed_corpus() -> None:
    """The atheris target's one-input function, over every seed it would start from: shipped
    files load, the kept findings raise the package's errors (an escape would raise here)."""
    harness = _harness()
    seeds = harness.seed_inputs()
    shipped = len(MODELS) + len(STUDIES)
    assert len(seeds) > shipped, "the kept findings of fuzz/seeds/ are part of the corpus"
    outcomes = [harness.fuzz_one_input(blob) for blob in seeds]
    assert outcomes[:shipped] == ["vehicle"] * len(MODELS) + ["study"] * len(STUDIES), outcomes
    assert set(outcomes[shipped:]) <= {"rejected", "vehicle", "study"}
    assert harness.fuzz_one_input(b"\xff\xfe") == "rejected"
