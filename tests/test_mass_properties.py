"""Inertia from components (mpc_parafoil.model.mass_properties) and the plausibility checks.

Every formula is checked against an independent computation: point clouds sampled over each part
give the second moments by plain summation about their own centroid, so the closed forms, the
parallel-axis terms and the mass-centre shift are all tested without reusing them.
"""

from __future__ import annotations

import copy
import math
import tomllib
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mpc_parafoil import build_model, load_vehicle, trim
from mpc_parafoil.errors import VehicleError, VehicleWarning
from mpc_parafoil.model.dynamics.joint import two_body
from mpc_parafoil.model.dynamics.rigid6 import apparent_mass_matrix, fluid_mass_matrix, mass_matrix
from mpc_parafoil.model.mass_properties import (
    CanopyFabric,
    LineFan,
    MassComponents,
    PayloadBox,
    arc_inertia,
    box_inertia,
    enclosed_air_matrix,
    fan_inertia,
)
from mpc_parafoil.model.vehicle import inertia_warnings, vehicle_from_dict

MODELS = Path(__file__).resolve().parent.parent / "models"


def _cloud_inertia(points: np.ndarray, masses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centroid and inertia (matrix entries) of point masses about their centroid."""
    c = masses @ points / masses.sum()
    d = points - c
    r2 = np.einsum("ij,ij->i", d, d)
    J = np.einsum("i,i->", masses, r2) * np.eye(3) - np.einsum("i,ij,ik->jk", masses, d, d)
    return c, J


def _box_cloud(size: tuple[float, float, float], n: int = 41) -> np.ndarray:
    axes = [(np.arange(n) + 0.5) / n * s - s / 2 for s in size]  # midpoint rule
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def _arc_cloud(span: float, chord: float, arc: float, n: int = 801) -> np.ndarray:
    """Uniform in arc angle: the circle through the tips with sagitta ``arc`` (z down)."""
    R = (span**2 / 4 + arc**2) / (2 * arc)
    T = math.asin(span / (2 * R))
    th = (np.arange(n) + 0.5) / n * 2 * T - T
    x = (np.arange(101) + 0.5) / 101 * chord - chord / 2
    TH, X = np.meshgrid(th, x, indexing="ij")
    return np.stack([X.ravel(), R * np.sin(TH).ravel(), -R * np.cos(TH).ravel()], axis=1)


def test_box_against_a_point_cloud() -> None:
    size = (0.3, 0.2, 0.15)
    pts = _box_cloud(size)
    _, J = _cloud_inertia(pts, np.full(len(pts), 3.78 / len(pts)))
    np.testing.assert_allclose(box_inertia(3.78, size), J, rtol=2e-3, atol=1e-12)


@pytest.mark.parametrize(("span", "arc"), [(2.1336, 0.9144), (1.88, 0.1), (2.0, 1.0)])
def test_arc_against_a_point_cloud(span: float, arc: float) -> None:
    pts = _arc_cloud(span, 0.6, arc)
    _, J = _cloud_inertia(pts, np.full(len(pts), 0.2 / len(pts)))
    np.testing.assert_allclose(arc_inertia(0.2, span, 0.6, arc), J, rtol=2e-3, atol=1e-9)


def test_flat_canopy_is_a_plate() -> None:
    plate = 0.2 / 12 * np.diag([2.0**2, 0.6**2, 2.0**2 + 0.6**2])
    np.testing.assert_allclose(arc_inertia(0.2, 2.0, 0.6, 0.0), plate, rtol=1e-12)
    np.testing.assert_allclose(arc_inertia(0.2, 2.0, 0.6, 1e-5), plate, rtol=1e-4)


def test_line_fan_against_a_point_cloud() -> None:
    """Lines of equal mass per height from an apex (bottom) to a spread x chord rectangle."""
    L, s, c = 1.2, 2.0, 0.6
    rng = np.random.default_rng(7)
    h = rng.uniform(0.0, 1.0, 400_000)  # height fraction from the apex
    ends = rng.uniform(-0.5, 0.5, (400_000, 2)) * [c, s]
    pts = np.column_stack([h * ends[:, 0], h * ends[:, 1], -h * L])
    _, J = _cloud_inertia(pts, np.full(len(pts), 0.04 / len(pts)))
    np.testing.assert_allclose(np.diag(fan_inertia(0.04, L, s, c)), np.diag(J), rtol=1e-2)


def test_composite_against_the_union_of_clouds() -> None:
    """Parallel-axis terms and the mass-centre shift: parts placed off the origin are summed
    about their common centroid, as the union of their point clouds gives it."""
    comp = MassComponents(
        payload=PayloadBox(3.0, (0.3, 0.2, 0.15), (0.02, 0.0, 0.10)),
        canopy=CanopyFabric(0.2, 2.0, 0.6, 0.5, (0.05, 0.0, -1.1)),
        lines=LineFan(0.0, 1.0, 2.0, 0.6, (0.0, 0.0, -0.5)),
    )
    box = _box_cloud((0.3, 0.2, 0.15))
    arc = _arc_cloud(2.0, 0.6, 0.5)
    arc = arc - arc.mean(axis=0)  # the fabric's position is its mass centre
    pts = np.vstack([box + np.array([0.02, 0.0, 0.10]), arc + np.array([0.05, 0.0, -1.1])])
    w = np.concatenate([np.full(len(box), 3.0 / len(box)), np.full(len(arc), 0.2 / len(arc))])
    c, J = _cloud_inertia(pts, w)
    np.testing.assert_allclose(comp.centre, c, atol=1e-12)
    np.testing.assert_allclose(comp.inertia(), J, rtol=2e-3, atol=2e-5)
    assert comp.inertia()[0, 2] != 0.0  # the x offsets give a product of inertia


def test_warg_components_add_up() -> None:
    v = load_vehicle("warg-2006")
    comp = v.mass.components
    assert comp is not None
    assert comp.mass == pytest.approx(4.0, abs=1e-12)  # seed Table 4.1
    assert float(np.linalg.norm(comp.centre)) < 1e-6
    J = v.mass.inertia_matrix
    # the expectation for a real canopy: Jxx, Jyy well above the seed's J_1
    assert J[0, 0] > 2.0 * 0.18398206 and J[1, 1] > 1.5 * 0.20418348 and J[2, 2] > 4 * 0.0275


def test_warg_split_leaves_exactly_the_payload_box() -> None:
    """[joint] is fabric and lines: what [mass] leaves for the payload is the box itself."""
    v = load_vehicle("warg-2006")
    tb = two_body(v)
    comp = v.mass.components
    assert comp is not None
    np.testing.assert_allclose(tb.payload_inertia, comp.payload.inertia(), atol=2e-6)
    np.testing.assert_allclose(tb.payload_cg, comp.payload.position, atol=1e-6)
    assert tb.canopy_mass == pytest.approx(comp.canopy.mass + comp.lines.mass, abs=1e-12)


def test_enclosed_air_is_fluid_not_weight() -> None:
    v = load_vehicle("warg-2006")
    cp = v.canopy
    m_air = v.environment.air_density * 0.68 * cp.thickness * cp.chord * cp.span
    added = fluid_mass_matrix(v) - apparent_mass_matrix(v)
    np.testing.assert_allclose(np.diag(added)[:3], m_air, rtol=1e-12)  # independent formula
    assert m_air == pytest.approx(0.135, abs=1e-3)  # rho 0.68 t c b (docs/model.md)
    np.testing.assert_allclose(mass_matrix(v)[:3, :3] - fluid_mass_matrix(v)[:3, :3],
                               4.0 * np.eye(3), atol=1e-12)
    # a steady glide balances forces only: the air that moves with the canopy changes nothing
    dry = v.replace(apparent_mass=v.apparent_mass.__class__(
        **{**v.apparent_mass.__dict__, "enclosed_volume_factor": 0.0}))
    a = trim(build_model(v, "rigid6"), 0.3, 0.0)
    b = trim(build_model(dry, "rigid6"), 0.3, 0.0)
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)


def test_enclosed_air_matrix_is_symmetric_positive() -> None:
    E = enclosed_air_matrix(0.1, 1.2, 2.0, 0.6, 0.12, 0.5)
    np.testing.assert_allclose(E, E.T)
    assert np.linalg.eigvalsh(E).min() > 0.0


def _warg_data() -> dict[str, Any]:
    return tomllib.loads((MODELS / "warg-2006.toml").read_text(encoding="utf-8"))


def _with(data: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    out = copy.deepcopy(data)
    *parents, last = path.split(".")
    node = out
    for p in parents:
        node = node[p]
    if value is None:
        del node[last]
    else:
        node[last] = value
    return out


def test_off_centre_parts_refused_with_the_fix() -> None:
    bad = _with(_warg_data(), "mass.components.payload.position", [0.0, 0.0, 0.0])
    with pytest.raises(VehicleError, match=r"mass\.components: expected the parts' mass centre "
                       r"at the origin .* got \[0\.0, 0\.0, -0\.061\d*\] m; the payload at "
                       r"\[0\.0, 0\.0, 0\.064\d*\] m would put it there"):
        vehicle_from_dict(bad)
    fixed = _with(_warg_data(), "mass.components.payload.position", [0.0, 0.0, 0.064563])
    assert vehicle_from_dict(fixed).mass.components is not None


@pytest.mark.parametrize(
    ("path", "value", "pattern"),
    [
        ("mass.mass", 4.5, r"mass\.mass: expected the sum of \[mass\.components\], 4 kg, got 4\.5"),
        ("mass.inertia", [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]],
         r"mass\.inertia: expected only mass and \[mass\.components\]"),
        ("mass.components.wing", {"mass": 1.0}, r"mass\.components\.wing: expected a known part"),
        ("mass.components.lines", None, r"\[mass\.components\.lines\]: expected this part"),
        ("mass.components.canopy.mass", -0.1, r"mass\.components\.canopy\.mass: expected a "
         r"non-negative"),
        ("mass.components.payload.size", [0.3, 0.2], r"mass\.components\.payload\.size: "
         r"expected a list of 3 numbers"),
        ("apparent_mass.enclosed_volume_factor", 1.5,
         r"apparent_mass\.enclosed_volume_factor: expected a fraction"),
    ],
    ids=["mass-sum", "both", "unknown-part", "missing-part", "negative", "size", "volume"],
)
def test_malformed_components_refused(path: str, value: Any, pattern: str) -> None:
    with pytest.raises(VehicleError, match=pattern):
        vehicle_from_dict(_with(_warg_data(), path, value))


def test_direct_construction_must_match_components() -> None:
    v = load_vehicle("warg-2006")
    from dataclasses import replace

    with pytest.raises(VehicleError, match=r"mass\.mass: expected the components' total 4 kg"):
        replace(v.mass, mass=4.4)
    scaled = replace(v.mass, mass=4.4, inertia=v.mass.inertia, components=None)
    assert scaled.components is None


def test_inertia_warning_on_the_seed_inertia() -> None:
    with pytest.warns(VehicleWarning, match=r"^vehicle warg-2006-seed-inertia: inertia about the "
                      r"mass centre below what a canopy of 0\.104 kg .*Jxx 0\.184 < 0\.22.*"
                      r"Jzz 0\.02752 < 0\.057"):
        load_vehicle("warg-2006-seed-inertia")
    # 0.104 kg is the floor 0.08 kg/m^2 x 1.30 m^2; Jzz floor: its arc inertia about z alone
    assert 0.104 * (0.6096**2 / 12 + 0.52055) == pytest.approx(0.05738, abs=2e-4)


@pytest.mark.parametrize("name", ["warg-2006", "snowflake"])
def test_no_inertia_warning_on_consistent_vehicles(name: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", VehicleWarning)
        vehicle = load_vehicle(name)
    assert inertia_warnings(vehicle) == []


def test_cli_prints_each_warning_as_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    from mpc_parafoil.cli.parser import main

    with warnings.catch_warnings():
        warnings.simplefilter("always", VehicleWarning)
        assert main(["trim", "--vehicle", "warg-2006-seed-inertia", "--json"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2, err
    assert err[0].startswith("mpc-parafoil: warning: vehicle warg-2006-seed-inertia: inertia")
    assert err[1].startswith("mpc-parafoil: warning: vehicle warg-2006-seed-inertia: a mode at "
                             "-114.8")


def test_wrong_mass_fault_scales_the_parts() -> None:
    from mpc_parafoil.world.faults import WrongMass

    v = load_vehicle("warg-2006")
    heavy = WrongMass(factor=1.3).vehicle(v)
    assert heavy.mass.components is not None
    assert heavy.mass.components.mass == pytest.approx(5.2, rel=1e-12)
    np.testing.assert_allclose(heavy.mass.inertia_matrix, 1.3 * v.mass.inertia_matrix, rtol=1e-12)
    np.testing.assert_allclose(heavy.mass.components.centre, v.mass.components.centre, atol=1e-12)
