"""Modal analysis: names, frequencies, damping, participation."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mpc_parafoil import build_model, trim
from mpc_parafoil.analysis.linearize import linearize
from mpc_parafoil.analysis.modes import linear_report, modal_analysis
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.vehicle import load_vehicle


@pytest.mark.parametrize(
    ("vehicle", "named"),
    [
        # docs/model.md, "Inertia from components": the two modal tables side by side
        ("warg-2006", ("heading integrator", "phugoid", "roll pendulum", "pitch pendulum",
                       "spiral", "sideslip")),
        ("warg-2006-seed-inertia", ("heading integrator", "phugoid", "roll pendulum",
                                    "pitch pendulum", "roll subsidence", "yaw damping")),
    ],
)
def test_warg_glide_modes_are_named(vehicle: str, named: tuple[str, ...]) -> None:
    rigid6 = build_model(load_vehicle(vehicle), "rigid6")
    modes = modal_analysis(linearize(rigid6, trim(rigid6, 0.0), "body"))
    names = [m.name for m in modes]
    for expected in named:
        assert expected in names, names
    assert len(set(names)) == len(names)
    heading = modes[names.index("heading integrator")]
    assert abs(heading.eigenvalue) < 1e-9 and np.isinf(heading.time_constant)
    assert heading.participation == {"psi": pytest.approx(1.0)}


def test_mode_numbers_are_consistent(rigid6: ParafoilModel) -> None:
    lin = linearize(rigid6, trim(rigid6, 0.3, 0.4), "wind")
    modes = modal_analysis(lin)
    ev = lin.eigenvalues()
    # every eigenvalue is one reported mode (complex pairs once)
    assert sum(2 if m.oscillatory else 1 for m in modes) == lin.nx
    for m in modes:
        assert np.min(np.abs(ev - m.eigenvalue)) < 1e-9
        assert sum(m.participation.values()) == pytest.approx(1.0, abs=1e-2)
        if abs(m.eigenvalue) > 1e-9:
            wn = abs(m.eigenvalue)
            assert m.frequency_hz == pytest.approx(wn / (2 * np.pi))
            assert m.damping == pytest.approx(-m.eigenvalue.real / wn)
            assert m.time_constant == pytest.approx(-1.0 / m.eigenvalue.real)
    assert [abs(m.eigenvalue) for m in modes] == sorted(abs(m.eigenvalue) for m in modes)


def test_seed6_has_an_undamped_roll_pendulum_and_a_neutral_sideslip(seed6: ParafoilModel) -> None:
    """Seed defect 5 in modal form: no roll damping, nothing stops a sideslip."""
    modes = {m.name: m for m in modal_analysis(linearize(seed6, trim(seed6, 0.0), "body"))}
    # only the tiny product of inertia couples it to the yaw damping
    assert 0.0 <= modes["roll pendulum"].damping < 1e-4
    assert "sideslip integrator" in modes


def test_spiral_appears_in_a_turn(rigid6: ParafoilModel) -> None:
    names = [m.name for m in modal_analysis(linearize(rigid6, trim(rigid6, 0.0, 0.5)))]
    assert "spiral" in names


@pytest.mark.parametrize("vehicle", ["warg-2006", "snowflake"])
def test_linear_report_is_json(vehicle: str) -> None:
    model = build_model(load_vehicle(vehicle), "rigid6")
    report = linear_report(linearize(model, trim(model, 0.0)))
    text = json.dumps(report, allow_nan=False)
    back = json.loads(text)
    assert {"states", "inputs", "A", "B", "eigenvalues", "modes"} <= set(back)
    assert len(back["eigenvalues"]) == 9 and all(len(e) == 2 for e in back["eigenvalues"])
    for m in back["modes"]:
        assert {"name", "re", "im", "frequency_hz", "damping"} <= set(m)
    assert sum(m["name"] == "heading integrator" for m in back["modes"]) == 1


def test_navigation_integrators_are_named_by_state(rigid6: ParafoilModel) -> None:
    lin = linearize(rigid6, trim(rigid6, 0.2, 0.3), "body", keep_navigation=True)
    names = [m.name for m in modal_analysis(lin)]
    for expected in ("north position integrator", "east position integrator",
                     "altitude integrator", "heading integrator"):
        assert names.count(expected) == 1, names
