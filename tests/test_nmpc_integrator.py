"""The NMPC's ``integrator`` setting: RK4 sub-steps or Radau IIA collocation intervals."""

from __future__ import annotations

import numpy as np
import pytest

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.collocation import CollocationSettings, collocation_interval
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.errors import SolverError
from mpc_parafoil.flight.drop import DropScenario, run_drop
from mpc_parafoil.model import ParafoilModel


@pytest.fixture(scope="module")
def stiff() -> ParafoilModel:
    return build_model(load_vehicle("warg-2006-seed-inertia"), "rigid6")


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"integrator": "euler"}, r"NMPCSettings\.integrator: expected one of \['rk4', 'radau2', "
                              r"'radau3'\], got 'euler'"),
    ({"integrator": 2}, r"NMPCSettings\.integrator: expected one of"),
    ({"integrator_steps": 0}, r"NMPCSettings\.integrator_steps: expected a valid value "
                              r"\(an integer >= 1"),
    ({"newton_iterations": 0}, r"NMPCSettings\.newton_iterations: expected a valid value "
                               r"\(an integer >= 1"),
    ({"newton_iterations": 2.0}, r"NMPCSettings\.newton_iterations: expected"),
], ids=["unknown", "not-a-string", "steps0", "newton0", "newton-float"])
def test_bad_integrator_settings_name_the_field(kwargs: dict, match: str) -> None:
    with pytest.raises(SolverError, match=match):
        NMPCSettings(**kwargs)


def test_radau_interval_replaces_the_rk4_sub_steps(stiff: ParafoilModel) -> None:
    """With ``radau2`` the controller's interval is the collocation interval (no RK4 sub-step
    is checked: a sub-step count RK4 would refuse is accepted), and over one 0.25 s interval
    from a perturbed glide it stays within 2 cm of the 13-sub-step RK4 interval, whose own
    error is below 1 mm (``bench/implicit.py``)."""
    s = NMPCSettings(integrator="radau2", substeps=10, horizon=4, compile=False)
    mpc = NonlinearMPC(stiff, s)
    assert mpc.substeps == 0
    rk4 = NonlinearMPC(stiff, NMPCSettings(horizon=4, compile=False))
    assert rk4.substeps == 13
    rng = np.random.default_rng(7)
    tp = trim(stiff, 0.5, 0.2)
    x = np.asarray(tp.x, dtype=float) + 1e-2 * rng.standard_normal(12)
    u, w = np.array([0.4, 0.5]), np.array([2.0, 1.0, 0.0])
    F, FJ = mpc._interval()
    ref = collocation_interval(stiff.dynamics, 0.25, CollocationSettings("radau", 2, 1, 5))
    for a, b in zip(FJ(x, u, w), ref.cold_jacobian(x, u, w), strict=True):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=0, atol=1e-14)
    xr = np.asarray(rk4._interval()[0](x, u, w), dtype=float).ravel()
    xi = np.asarray(F(x, u, w), dtype=float).ravel()
    assert np.max(np.abs(xi[:3] - xr[:3])) < 0.02


@pytest.mark.slow
def test_default_drop_through_the_window_on_radau2() -> None:
    """The default drop (calm, perfect navigation) flown by the NMPC on Radau IIA intervals
    goes through the 1 m window like the RK4 NMPC (``test_cli_drop``: within 0.1 m both
    ways), without a fallback. (``radau3`` flies the same, but its linearization takes longer
    to compile than a test should: docs/codegen.md.)"""
    scenario = DropScenario(nmpc=NMPCSettings(integrator="radau2"))
    m = run_drop(scenario, "nmpc").metrics
    assert m["through_window"] is True, m
    assert abs(m["window_lateral_error_m"]) <= 0.1, m
    assert abs(m["window_vertical_error_m"]) <= 0.1, m
    assert m["fallback_count"] == 0, m
