"""Vehicle files: every validation branch, the built-in vehicles, their source comments.

Malformed vehicles are made by applying one mutation to the parsed ``warg-2006`` file; most go
through :func:`vehicle_from_dict`, a handful are written to disk (with the tiny TOML writer below)
and go through :func:`load_vehicle`, which must say which file and which field is wrong.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import re
import tomllib
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpc_parafoil.errors import VehicleError
from mpc_parafoil.model.vehicle import (
    DEFAULT_VEHICLE,
    Vehicle,
    available_vehicles,
    load_vehicle,
    vehicle_from_dict,
    vehicle_path,
)

MODELS = Path(__file__).resolve().parent.parent / "models"
BUILTINS = ("seed-2006-verbatim", "snowflake", "warg-2006", "warg-2006-seed-inertia")
SECTIONS = ("environment", "mass", "canopy", "payload", "apparent_mass", "aero")
DELETE = object()  # mutation value meaning "remove this key"


def _base() -> dict[str, Any]:
    """The parsed warg-2006-seed-inertia file, whose ``[mass]`` gives the inertia directly
    (``mutate`` copies it, never changes it)."""
    return tomllib.loads((MODELS / "warg-2006-seed-inertia.toml").read_text(encoding="utf-8"))


BASE = _base()


def mutate(data: dict[str, Any], key: str, value: Any) -> dict[str, Any]:
    """Return a deep copy of ``data`` with the dotted ``key`` set to ``value`` (or deleted).

    Integer components index lists: ``"mass.inertia.0.2"`` is ``data["mass"]["inertia"][0][2]``.
    """
    out = copy.deepcopy(data)
    *parents, last = key.split(".")
    node: Any = out
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node[part]
    index: Any = int(last) if isinstance(node, list) else last
    if value is DELETE:
        del node[index]
    else:
        node[index] = value
    return out


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a valid TOML basic string
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):  # an inline table
        return "{" + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {value!r} as TOML")


def dumps(data: dict[str, Any]) -> str:
    """Write a vehicle-shaped document (top-level scalars, then one level of tables) as TOML."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for name, table in data.items():
        if isinstance(table, dict):
            lines += ["", f"[{name}]"] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def _leaves(node: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """Dotted paths and values of every scalar in the document, list elements included."""
    if isinstance(node, dict):
        items = list(node.items())
    elif isinstance(node, list):
        items = list(enumerate(node))
    else:
        return [(prefix, node)]
    return [leaf for k, v in items for leaf in _leaves(v, f"{prefix}.{k}" if prefix else str(k))]


ALL_FIELDS = [f"{sec}.{k}" for sec in SECTIONS for k in BASE[sec]]
NUMERIC_LEAVES = [p for p, v in _leaves(BASE) if isinstance(v, float) and not isinstance(v, bool)]
ALL_LEAVES = [p for p, _ in _leaves(BASE)]


def _field_regex(key: str) -> str:
    """Regex of the field name in messages: ``mass.inertia.0.2`` is ``mass.inertia[0][2]``."""
    sec, name, *idx = key.split(".")
    return re.escape(f"{sec}.{name}" + "".join(f"[{i}]" for i in idx))


def test_writer_round_trips_the_base_file(tmp_path: Path) -> None:
    assert tomllib.loads(dumps(BASE)) == BASE
    path = tmp_path / "copy.toml"
    path.write_text(dumps(BASE), encoding="utf-8")
    assert load_vehicle(path) == load_vehicle("warg-2006-seed-inertia")


def test_mutate_sets_and_deletes_without_touching_the_original() -> None:
    changed = mutate(BASE, "mass.inertia.0.2", 1.0)
    assert changed["mass"]["inertia"][0][2] == 1.0
    assert "span" not in mutate(BASE, "canopy.span", DELETE)["canopy"]
    assert BASE == _base()


# --------------------------------------------------------------------------- validation branches
# (id, dotted key, new value or DELETE, regex the VehicleError message must match)
INVALID: list[tuple[str, str, Any, str]] = [
    # top level
    ("unknown-top-level", "colour", "red", r"^colour: expected a known top-level key"),
    ("missing-name", "name", DELETE, r"^name: expected this field to be present"),
    (
        "missing-description",
        "description",
        DELETE,
        r"^description: expected this field to be present",
    ),
    ("name-not-string", "name", 3, r"^name: expected a string, got 3"),
    ("description-not-string", "description", ["a"], r"^description: expected a string"),
    ("name-empty", "name", "", r"^name: expected a non-empty vehicle name"),
    ("section-not-table", "mass", 4.0, r"^\[mass\]: expected a table, got 4\.0"),
    ("section-is-list", "aero", [1.0], r"^\[aero\]: expected a table"),
    # unknown fields, one per section
    *[
        (
            f"unknown-{sec}",
            f"{sec}.bogus",
            1.0,
            rf"^{sec}\.bogus: expected a known field of \[{sec}\]",
        )
        for sec in SECTIONS
    ],
    # wrong types
    ("string-for-number", "mass.mass", "4.0", r"^mass\.mass: expected a number, got '4\.0'"),
    ("bool-for-number", "canopy.span", True, r"^canopy\.span: expected a number, got True"),
    ("list-for-number", "aero.CL0", [0.2], r"^aero\.CL0: expected a number"),
    (
        "number-for-bool",
        "apparent_mass.include_density",
        1,
        r"^apparent_mass\.include_density: expected true or false, got 1",
    ),
    (
        "string-for-bool",
        "apparent_mass.include_density",
        "true",
        r"^apparent_mass\.include_density: expected true or false",
    ),
    (
        "vector-too-short",
        "canopy.position",
        [0.0, -1.0],
        r"^canopy\.position: expected a list of 3 numbers",
    ),
    (
        "vector-too-long",
        "payload.position",
        [0.0, 0.0, 0.0, 0.0],
        r"^payload\.position: expected a list of 3 numbers",
    ),
    (
        "vector-not-list",
        "payload.position",
        0.0,
        r"^payload\.position: expected a list of 3 numbers",
    ),
    (
        "vector-element-string",
        "canopy.position.2",
        "up",
        r"^canopy\.position\[2\]: expected a number, got 'up'",
    ),
    (
        "vector-element-bool",
        "payload.position.0",
        False,
        r"^payload\.position\[0\]: expected a number, got False",
    ),
    (
        "matrix-two-rows",
        "mass.inertia",
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        r"^mass\.inertia: expected a 3x3 matrix",
    ),
    (
        "matrix-four-rows",
        "mass.inertia",
        [[1.0, 0.0, 0.0]] * 4,
        r"^mass\.inertia: expected a 3x3 matrix",
    ),
    ("matrix-not-list", "mass.inertia", 0.2, r"^mass\.inertia: expected a 3x3 matrix"),
    (
        "matrix-short-row",
        "mass.inertia.1",
        [0.0, 0.2],
        r"^mass\.inertia\[1\]: expected a list of 3 numbers",
    ),
    (
        "matrix-flat",
        "mass.inertia",
        [0.2, 0.2, 0.03],
        r"^mass\.inertia\[0\]: expected a list of 3 numbers",
    ),
    (
        "matrix-element-string",
        "mass.inertia.0.2",
        "0.0034",
        r"^mass\.inertia\[0\]\[2\]: expected a number",
    ),
    # not finite
    ("nan", "mass.mass", math.nan, r"^mass\.mass: expected a finite number, got nan"),
    ("inf", "canopy.rigging_deg", math.inf, r"^canopy\.rigging_deg: expected a finite number"),
    ("minus-inf", "aero.CY_beta", -math.inf, r"^aero\.CY_beta: expected a finite number, got -inf"),
    ("nan-in-vector", "canopy.position.2", math.nan, r"^canopy\.position\[2\]: expected a finite"),
    ("inf-in-matrix", "mass.inertia.1.1", math.inf, r"^mass\.inertia\[1\]\[1\]: expected a finite"),
    (
        "huge-integer",
        "mass.mass",
        10**400,
        r"^mass\.mass: expected a finite number, got 'an integer too large for a float'",
    ),
    # not positive / negative
    ("mass-zero", "mass.mass", 0.0, r"^mass\.mass: expected a positive value in kg, got 0\.0"),
    ("mass-negative", "mass.mass", -4.0, r"^mass\.mass: expected a positive value in kg"),
    (
        "gravity-zero",
        "environment.gravity",
        0.0,
        r"^environment\.gravity: expected a positive.*m/s",
    ),
    (
        "gravity-negative",
        "environment.gravity",
        -9.81,
        r"^environment\.gravity: expected a positive",
    ),
    (
        "density-zero",
        "environment.air_density",
        0,
        r"^environment\.air_density: expected a positive",
    ),
    (
        "density-negative",
        "environment.air_density",
        -1.2,
        r"^environment\.air_density: expected a positive value in kg/m\^3",
    ),
    *[
        (
            f"{name}-{tag}",
            f"canopy.{name}",
            value,
            rf"^canopy\.{name}: expected a positive value in m",
        )
        for name in ("span", "chord", "area", "thickness")
        for tag, value in (("zero", 0.0), ("negative", -0.5))
    ],
    (
        "arc-height-negative",
        "canopy.arc_height",
        -0.1,
        r"^canopy\.arc_height: expected a non-negative value in m",
    ),
    (
        "payload-drag-area-negative",
        "payload.drag_area",
        -0.01,
        r"^payload\.drag_area: expected a non-negative value in m\^2",
    ),
    (
        "payload-drag-coefficient-negative",
        "payload.drag_coefficient",
        -1.0,
        r"^payload\.drag_coefficient: expected a non-negative",
    ),
    *[
        (
            f"{k}-negative",
            f"apparent_mass.{k}",
            -0.1,
            rf"^apparent_mass\.{k}: expected a non-negative",
        )
        for k in ("k_a", "k_b", "k_c", "k_ia", "k_ib", "k_ic")
    ],
    # inertia
    (
        "inertia-not-symmetric",
        "mass.inertia.0.2",
        0.01,
        r"^mass\.inertia: expected a symmetric 3x3 matrix",
    ),
    (
        "inertia-negative-diagonal",
        "mass.inertia.2.2",
        -0.02,
        r"^mass\.inertia: expected a positive definite matrix",
    ),
    (
        "inertia-singular",
        "mass.inertia",
        [[0.2, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.0]],
        r"^mass\.inertia: expected a positive definite.*got 'eigenvalues",
    ),
    (
        "inertia-indefinite",
        "mass.inertia",
        [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        r"^mass\.inertia: expected a positive definite",
    ),
    (
        "inertia-zero",
        "mass.inertia",
        [[0.0] * 3] * 3,
        r"^mass\.inertia: expected a positive definite",
    ),
    # canopy geometry
    (
        "rigging-above-limit",
        "canopy.rigging_deg",
        30.5,
        r"^canopy\.rigging_deg: expected a rigging angle within \+-30 deg, got 30\.5",
    ),
    (
        "rigging-below-limit",
        "canopy.rigging_deg",
        -31.0,
        r"^canopy\.rigging_deg: expected a rigging",
    ),
    ("rigging-in-radians-by-mistake", "canopy.rigging_deg", 573.0, r"^canopy\.rigging_deg"),
    (
        "canopy-at-mass-centre",
        "canopy.position.2",
        0.0,
        r"^canopy\.position: expected the canopy above the mass centre \(z < 0 m",
    ),
    (
        "canopy-below-mass-centre",
        "canopy.position",
        [0.0, 0.0, 1.2192],
        r"^canopy\.position: expected the canopy above the mass centre",
    ),
    # enumerations
    (
        "convention-unknown",
        "aero.convention",
        "per_degree",
        r"^aero\.convention: expected one of \['per_radian', 'seed_per_degree'\], got 'per_degree'",
    ),
    ("convention-not-string", "aero.convention", 1, r"^aero\.convention: expected one of"),
    (
        "b-term-unknown",
        "apparent_mass.b_term",
        "alpha",
        r"^apparent_mass\.b_term: expected one of \['arc_height', 'seed_alpha'\], got 'alpha'",
    ),
    (
        "b-term-case",
        "apparent_mass.b_term",
        "Arc_Height",
        r"^apparent_mass\.b_term: expected one of",
    ),
    # aerodynamics
    (
        "side-force-along-sideslip",
        "aero.CY_beta",
        0.01,
        r"^aero\.CY_beta: expected a side force opposing sideslip \(CY_beta <= 0\), got 0\.01",
    ),
]
INVALID += [
    (f"missing-section-{sec}", sec, DELETE, rf"^\[{sec}\]: expected this section to be present")
    for sec in SECTIONS
]


@pytest.mark.parametrize(
    ("key", "value", "pattern"), [c[1:] for c in INVALID], ids=[c[0] for c in INVALID]
)
def test_invalid_dict_raises(key: str, value: Any, pattern: str) -> None:
    with pytest.raises(VehicleError, match=pattern):
        vehicle_from_dict(mutate(BASE, key, value))


def test_invalid_ids_are_unique() -> None:
    ids = [c[0] for c in INVALID]
    assert len(ids) == len(set(ids))


@pytest.mark.parametrize("key", ALL_FIELDS)
def test_every_field_is_required(key: str) -> None:
    with pytest.raises(
        VehicleError, match=rf"^{re.escape(key)}: expected this field to be present"
    ):
        vehicle_from_dict(mutate(BASE, key, DELETE))


@pytest.mark.parametrize("key", NUMERIC_LEAVES)
@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("1.0", "a number"),
        (True, "a number"),
        (None, "a number"),
        (math.nan, "a finite number"),
        (-math.inf, "a finite number"),
    ],
    ids=["string", "bool", "none", "nan", "minus-inf"],
)
def test_every_number_is_checked(key: str, value: Any, expected: str) -> None:
    with pytest.raises(VehicleError, match=rf"^{_field_regex(key)}: expected {expected}, got"):
        vehicle_from_dict(mutate(BASE, key, value))


# Checks in the dataclasses themselves that the TOML path pre-empts (the Literal fields are checked
# while coercing), reached by constructing the sections directly.
DIRECT = [
    (
        "aero-convention",
        "aero",
        {"convention": "per_degree"},
        r"^aero\.convention: expected one of",
    ),
    ("b-term", "apparent_mass", {"b_term": "alpha"}, r"^apparent_mass\.b_term: expected one of"),
    ("name-empty", None, {"name": ""}, r"^name: expected a non-empty vehicle name"),
    ("mass-negative", "mass", {"mass": -1.0}, r"^mass\.mass: expected a positive value in kg"),
    ("rigging", "canopy", {"rigging_deg": 45.0}, r"^canopy\.rigging_deg: expected a rigging angle"),
    (
        "inertia-asymmetric",
        "mass",
        {"inertia": ((1.0, 0.1, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))},
        r"^mass\.inertia: expected a symmetric",
    ),
]


@pytest.mark.parametrize(
    ("section", "changes", "pattern"), [c[1:] for c in DIRECT], ids=[c[0] for c in DIRECT]
)
def test_dataclass_constructors_validate(
    section: str | None, changes: dict[str, Any], pattern: str
) -> None:
    vehicle = load_vehicle("warg-2006")
    with pytest.raises(VehicleError, match=pattern):
        if section is None:
            vehicle.replace(**changes)
        else:
            dataclasses.replace(getattr(vehicle, section), **changes)


# Accepted edge values: the limits are inclusive where the physics allows it.
VALID_EDGES = [
    ("rigging-at-plus-limit", "canopy.rigging_deg", 30.0),
    ("rigging-at-minus-limit", "canopy.rigging_deg", -30.0),
    ("arc-height-zero", "canopy.arc_height", 0.0),
    ("k-zero", "apparent_mass.k_ib", 0.0),
    ("payload-drag-zero", "payload.drag_coefficient", 0.0),
    ("side-force-zero", "aero.CY_beta", 0.0),
    ("integer-mass", "mass.mass", 4),
    ("canopy-just-above", "canopy.position.2", -1e-9),
    ("payload-anywhere", "payload.position", [0.3, -0.2, 0.5]),
]


@pytest.mark.parametrize(
    ("key", "value"), [c[1:] for c in VALID_EDGES], ids=[c[0] for c in VALID_EDGES]
)
def test_edge_values_accepted(key: str, value: Any) -> None:
    vehicle = vehicle_from_dict(mutate(BASE, key, value))
    assert isinstance(vehicle, Vehicle)


def test_integer_is_stored_as_float() -> None:
    mass = vehicle_from_dict(mutate(BASE, "mass.mass", 4)).mass.mass
    assert type(mass) is float and mass == 4.0


# ------------------------------------------------------------------------------- files on disk
# (id, file text, regex); the text is the written base document after one mutation, or raw text.
def _file(key: str, value: Any) -> str:
    return dumps(mutate(BASE, key, value))


FILES: list[tuple[str, str, str]] = [
    (
        "syntax-error",
        dumps(BASE).replace("mass = 4.0", "mass = = 4.0"),
        r"bad\.toml: expected valid TOML, got a parse error",
    ),
    ("unclosed-table", "[mass\nmass = 4.0\n", r"expected valid TOML, got a parse error"),
    ("duplicate-key", dumps(BASE) + "\n[mass]\nmass = 4.0\n", r"expected valid TOML"),
    ("empty-file", "", r"^bad\.toml: name: expected this field to be present"),
    (
        "nan-literal",
        _file("mass.mass", math.nan),
        r"^bad\.toml: mass\.mass: expected a finite number, got nan",
    ),
    (
        "inf-literal",
        _file("canopy.rigging_deg", math.inf),
        r"^bad\.toml: canopy\.rigging_deg: expected a finite number, got inf",
    ),
    (
        "minus-inf-literal",
        _file("aero.CL0", -math.inf),
        r"^bad\.toml: aero\.CL0: expected a finite",
    ),
    (
        "nan-in-array",
        _file("canopy.position.2", math.nan),
        r"canopy\.position\[2\]: expected a finite",
    ),
    ("negative-mass", _file("mass.mass", -1.0), r"^bad\.toml: mass\.mass.*positive"),
    (
        "unknown-field",
        _file("canopy.colour", "red"),
        r"^bad\.toml: canopy\.colour: expected a known",
    ),
    ("missing-section", _file("aero", DELETE), r"^bad\.toml: \[aero\]: expected this section"),
    (
        "huge-integer-literal",
        dumps(BASE).replace("mass = 4.0", "mass = 1" + "0" * 400),
        r"^bad\.toml: mass\.mass: expected a finite number",
    ),
    (
        "integer-beyond-digit-limit",
        dumps(BASE).replace("mass = 4.0", "mass = 1" + "0" * 5000),
        r"bad\.toml: expected valid TOML, got a parse error",
    ),
]


@pytest.mark.parametrize(("text", "pattern"), [c[1:] for c in FILES], ids=[c[0] for c in FILES])
def test_invalid_file_raises(tmp_path: Path, text: str, pattern: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(VehicleError, match=pattern):
        load_vehicle(path)


def test_file_not_utf8_raises(tmp_path: Path) -> None:
    path = tmp_path / "latin1.toml"
    path.write_bytes(
        dumps(BASE).replace('name = "warg-2006-seed-inertia"', 'name = "w\xe4rg"').encode("latin-1")
    )
    with pytest.raises(VehicleError, match=r"latin1\.toml: expected a readable UTF-8 text file"):
        load_vehicle(path)


@pytest.mark.parametrize(
    ("where", "pattern"),
    [
        ("missing.toml", r"^vehicle: expected an existing vehicle file, got '.*missing\.toml'"),
        ("folder.toml/", r"^vehicle: expected an existing vehicle file"),
        ("sub/dir", r"^vehicle: expected an existing vehicle file"),
    ],
    ids=["missing-file", "directory-with-toml-suffix", "existing-directory"],
)
def test_bad_path_raises(tmp_path: Path, where: str, pattern: str) -> None:
    (tmp_path / "folder.toml").mkdir()
    (tmp_path / "sub" / "dir").mkdir(parents=True)
    with pytest.raises(VehicleError, match=pattern):
        load_vehicle(tmp_path / where)


@pytest.mark.parametrize(
    "name",
    ["warg-2005", "WARG-2006", "", "models/warg-2006"],
    ids=["unknown", "wrong-case", "empty", "path-without-suffix"],
)
def test_unknown_builtin_raises(name: str, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.chdir(tmp_path)  # so that no relative path happens to exist
    pattern = (
        r"^vehicle: expected a built-in vehicle name "
        r"\(seed-2006-verbatim, snowflake, warg-2006, warg-2006-seed-inertia\) "
        r"or a \.toml path, got '"
        + re.escape(name)
        + "'"
    )
    with pytest.raises(VehicleError, match=pattern):
        load_vehicle(name)


# --------------------------------------------------------------------------------- happy paths
def test_available_vehicles() -> None:
    assert available_vehicles() == list(BUILTINS)
    assert DEFAULT_VEHICLE in BUILTINS
    assert load_vehicle() == load_vehicle(DEFAULT_VEHICLE)


@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_by_name_equals_by_path(name: str) -> None:
    by_name = load_vehicle(name)
    by_path = load_vehicle(MODELS / f"{name}.toml")
    by_str = load_vehicle(str(MODELS / f"{name}.toml"))
    assert by_name.name == name
    assert by_name == by_path == by_str
    assert vehicle_path(name).name == f"{name}.toml"
    assert Path(by_path.source) == MODELS / f"{name}.toml"
    data = tomllib.loads((MODELS / f"{name}.toml").read_text(encoding="utf-8"))
    assert vehicle_from_dict(data) == by_name


def test_vehicle_is_frozen() -> None:
    vehicle = load_vehicle("warg-2006")
    with pytest.raises(dataclasses.FrozenInstanceError):
        vehicle.mass.mass = 5.0  # type: ignore[misc]


SPOT_CHECKS: list[tuple[str, str, str, Any]] = [
    ("warg-mass", "warg-2006", "mass.mass", 4.0),
    ("warg-span", "warg-2006", "canopy.span", 2.1336),
    ("warg-rigging", "warg-2006", "canopy.rigging_deg", 10.0),
    ("warg-jxx", "warg-2006-seed-inertia", "mass.inertia_matrix", 0.18398206),
    ("warg-convention", "warg-2006", "aero.convention", "per_radian"),
    ("warg-density", "warg-2006", "apparent_mass.include_density", True),
    ("seed-convention", "seed-2006-verbatim", "aero.convention", "seed_per_degree"),
    ("seed-density", "seed-2006-verbatim", "apparent_mass.include_density", False),
    ("seed-b-term", "seed-2006-verbatim", "apparent_mass.b_term", "seed_alpha"),
    ("seed-cn-r", "seed-2006-verbatim", "aero.Cn_r", -0.0936),
    ("snowflake-mass", "snowflake", "mass.mass", 2.2),
    ("snowflake-cy-beta", "snowflake", "aero.CY_beta", -0.23),
]


@pytest.mark.parametrize(
    ("name", "attr", "expected"), [c[1:] for c in SPOT_CHECKS], ids=[c[0] for c in SPOT_CHECKS]
)
def test_spot_values(name: str, attr: str, expected: Any) -> None:
    value: Any = load_vehicle(name)
    for part in attr.split("."):
        value = getattr(value, part)
    if attr == "mass.inertia_matrix":
        value = value[0, 0]
    if isinstance(expected, float):
        assert value == pytest.approx(expected, rel=1e-12, abs=0.0), f"{name} {attr}"
    else:
        assert value == expected and type(value) is type(expected), f"{name} {attr}"


def test_rigging_in_radians() -> None:
    assert load_vehicle("warg-2006").canopy.rigging == pytest.approx(math.radians(10.0))


# ------------------------------------------------------------------------------ source comments
_ASSIGN = re.compile(r"^\s*[A-Za-z0-9_]+\s*=")


def _is_number(value: Any) -> bool:
    if isinstance(value, list):
        return bool(value) and all(_is_number(v) for v in value)
    return isinstance(value, int | float) and not isinstance(value, bool)


def unsourced_numbers(text: str) -> list[str]:
    """Numeric assignments with no comment on their line nor on the comment line just above.

    A multi-line array counts as one assignment, commented on its opening line or above it.
    Numeric values hold no strings, so any ``#`` on such a line starts a comment.
    """
    lines = text.splitlines()
    bad = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if not _ASSIGN.match(line):
            i += 1
            continue
        end = i
        while True:  # extend a multi-line array until it parses
            try:
                ((key, value),) = tomllib.loads("\n".join(lines[i : end + 1])).items()
                break
            except tomllib.TOMLDecodeError:
                end += 1
                if end >= len(lines):
                    raise
        above = lines[i - 1].lstrip() if i > 0 else ""
        if _is_number(value) and "#" not in line and not above.startswith("#"):
            bad.append(f"line {i + 1}: {key}")
        i = end + 1
    return bad


def test_source_check_catches_a_bare_number() -> None:
    text = '[a]\nx = 1.0  # source\n# source\ny = [\n  1.0,\n]\nz = 2.0\nw = "text"\n'
    assert unsourced_numbers(text) == ["line 7: z"]


@pytest.mark.parametrize("path", sorted(MODELS.glob("*.toml")), ids=lambda p: p.stem)
def test_every_number_has_a_source_comment(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    assert unsourced_numbers(text) == [], f"{path.name}: numbers without a source comment"


# ---------------------------------------------------------------------------------- properties
_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e3),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.text(max_size=8),
    st.booleans(),
    st.none(),
    st.lists(st.floats(), max_size=4),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.sampled_from(NUMERIC_LEAVES), value=_values)
def test_random_number_mutation_loads_or_raises_vehicle_error(key: str, value: Any) -> None:
    try:
        vehicle_from_dict(mutate(BASE, key, value))
    except VehicleError as exc:
        field_name = ".".join(key.split(".")[:2])  # the vector or matrix, not just its element
        assert str(exc).startswith(field_name), str(exc)
    else:  # only a finite number can be accepted
        assert _is_number(value) and not isinstance(value, list), value
        assert math.isfinite(float(value)), value


@settings(max_examples=100, deadline=None)
@given(key=st.sampled_from(ALL_LEAVES), value=_values)
def test_random_mutation_of_any_field_never_leaks(key: str, value: Any) -> None:
    try:
        vehicle_from_dict(mutate(BASE, key, value))
    except VehicleError:
        pass


@pytest.mark.parametrize(
    ("section", "changes", "pattern"),
    [
        ("canopy", {"rigging_deg": float("nan")}, r"canopy\.rigging_deg: expected a finite number"),
        ("canopy", {"position": (0.0, 0.0, float("nan"))},
         r"canopy\.position\[2\]: expected a finite number"),
        ("aero", {"CY_beta": float("nan")}, r"aero\.CY_beta: expected a finite number"),
        ("mass", {"mass": float("inf")}, r"mass\.mass: expected a finite number"),
        ("environment", {"gravity": float("inf")}, r"environment\.gravity: expected a finite"),
    ],
    ids=["rigging-nan", "position-nan", "cy-nan", "mass-inf", "gravity-inf"],
)
def test_direct_construction_checks_finiteness(section: str, changes: dict, pattern: str) -> None:
    part = getattr(load_vehicle("warg-2006"), section)
    with pytest.raises(VehicleError, match=pattern):
        dataclasses.replace(part, **changes)


def test_builtin_name_wins_over_a_same_named_folder(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    (tmp_path / "snowflake").mkdir()
    monkeypatch.chdir(tmp_path)
    assert load_vehicle("snowflake").name == "snowflake"
