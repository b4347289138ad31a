"""Generated C of the NMPC on the implicit integrators (Radau IIA, 2 and 3 stages): the same
parity with the Python twin as the RK4 library, the header naming the integrator, and the C's
own predicted trajectory integrated as CasADi's collocation integrator does."""

from __future__ import annotations

import re
import shutil
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from mpc_parafoil.codegen import common
from mpc_parafoil.codegen import nmpc as gen
from mpc_parafoil.codegen.ctypes_controller import CNonlinearMPC
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.model import ParafoilModel

pytestmark = [pytest.mark.cc, pytest.mark.skipif(
    shutil.which("gcc") is None or shutil.which("make") is None, reason="needs gcc and make")]

C_TO_TWIN_TOL = 1e-6  # the parity bound; the twin here runs in CasADi's VM
ROWS = 40  # seeded closed-loop rows (the twin steps in the VM, ~0.1 s each)
# a cold start iterates SQP to convergence: the defects of the C's solution are below the KKT
# tolerance, and 5 Newton iterations leave the stages converged to rounding on these rows
COLLOCATION_TOL = 1e-6


@pytest.fixture(scope="module", params=[("radau2", 1), ("radau3", 1)],
                ids=["radau2x1", "radau3x1"])
def mpc(rigid6: ParafoilModel, request: pytest.FixtureRequest) -> NonlinearMPC:
    """The default NMPC on a collocation interval, its linearization in CasADi's VM (no
    minutes-long host compile of the unrolled Newton iterations in the test run)."""
    integrator, steps = request.param
    return NonlinearMPC(rigid6, replace(NMPCSettings(), integrator=integrator,
                                        integrator_steps=steps, compile=False))


@pytest.fixture(scope="module")
def built(mpc: NonlinearMPC, tmp_path_factory: pytest.TempPathFactory
          ) -> tuple[common.GeneratedLibrary, dict[str, list[str]]]:
    lib = gen.generate(mpc, tmp_path_factory.mktemp("nmpc_irk"), "warg-2006")
    return lib, common.build(lib)


def test_c_matches_the_python_twin(built: tuple[common.GeneratedLibrary, dict[str, list[str]]],
                                   mpc: NonlinearMPC) -> None:
    lib, warnings = built
    assert warnings["controller"] == []
    report = gen.check(lib, mpc, n=ROWS, seed=0, repeats=1, valgrind=False)
    assert report["max_abs_diff"] <= C_TO_TWIN_TOL
    assert report["iterations_match"] == 1.0
    assert set(report["external_symbols"]) <= common.ALLOWED_SYMBOLS
    assert report["alloc_calls_after_init"] == 0


def test_header_names_the_integrator(built: tuple[common.GeneratedLibrary,
                                                  dict[str, list[str]]],
                                     mpc: NonlinearMPC) -> None:
    text = built[0].header.read_text()
    d = dict(re.findall(r"^#define (PF_NMPC_\w+) (\S+)$", text, re.M))
    s = mpc.settings
    assert d["PF_NMPC_INTEGRATOR"] == f'"{s.integrator}"'
    assert int(d["PF_NMPC_SUBSTEPS"]) == 0 == mpc.substeps
    assert int(d["PF_NMPC_COLLOCATION_STAGES"]) == int(s.integrator[-1])
    assert int(d["PF_NMPC_COLLOCATION_STEPS"]) == s.integrator_steps
    assert int(d["PF_NMPC_NEWTON_ITERATIONS"]) == s.newton_iterations
    comment = text.split("*/")[0]
    assert "Radau IIA collocation" in comment and "RK4" not in comment


def test_c_prediction_is_radau_collocation(
        built: tuple[common.GeneratedLibrary, dict[str, list[str]]], mpc: NonlinearMPC,
        rigid6: ParafoilModel) -> None:
    """From a cold start the C iterates SQP to convergence; every interval of its predicted
    trajectory is then CasADi's own ``integrator("collocation")`` (radau, the same degree) of
    the predicted state at the planned input, and not the RK4 interval."""
    rows = gen.sample_rows(mpc, 1, seed=3)
    c = CNonlinearMPC(built[0])
    layout = gen.ref_layout(mpc)
    ref = rows[0, 12:]
    blk = {k: ref[a:a + n] for k, (a, n) in layout.items()}
    res = c.solve(rows[0, :12], blk["ref_positions"].reshape(3, -1, order="F"),
                  blk["ref_headings"], blk["wind"], blk["u_prev"], ref_tracks=blk["ref_tracks"],
                  ds_ref=float(blk["ds_ref"][0]))
    assert res.primal_residual <= mpc.settings.kkt_tol
    xs, ps = ca.SX.sym("x", 12), ca.SX.sym("p", 5)
    stages = int(mpc.settings.integrator[-1])
    F = ca.integrator("F", "collocation",
                      {"x": xs, "p": ps, "ode": rigid6.dynamics(xs, ps[:2], ps[2:])}, 0.0,
                      mpc.settings.dt, {"collocation_scheme": "radau",
                                        "interpolation_order": stages,
                                        "number_of_finite_elements": 1})
    rk4 = NonlinearMPC(rigid6, replace(mpc.settings, integrator="rk4")).problem.functions[
        "interval"]
    X, U = res.predicted, res.plan
    worst_irk = worst_rk4 = 0.0
    for k in range(len(U)):
        p = np.r_[U[k], blk["wind"]]
        xf = np.asarray(F(x0=X[k], p=p)["xf"]).ravel()
        worst_irk = max(worst_irk, float(np.max(np.abs(X[k + 1] - xf))))
        xr = np.asarray(rk4(X[k], U[k], blk["wind"])).ravel()
        worst_rk4 = max(worst_rk4, float(np.max(np.abs(X[k + 1] - xr))))
    assert worst_irk <= COLLOCATION_TOL
    assert worst_rk4 > 100 * COLLOCATION_TOL  # the check tells the two integrators apart
