"""Generated C of the NMPC real-time iteration (N = 20, 12 states): compile, compare with Python
step by step, header layouts, no allocation, valgrind, and a drop with the C controller."""

from __future__ import annotations

import re
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mpc_parafoil.codegen import common
from mpc_parafoil.codegen import nmpc as gen
from mpc_parafoil.codegen.ctypes_controller import CNonlinearMPC, run_drop_with
from mpc_parafoil.codegen.daqp_sources import DAQP_C_FILES
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.errors import SolverError
from mpc_parafoil.flight.drop import DropScenario, run_drop
from mpc_parafoil.model import ParafoilModel

pytestmark = [pytest.mark.cc, pytest.mark.skipif(
    shutil.which("gcc") is None or shutil.which("make") is None, reason="needs gcc and make")]

C_TO_TWIN_TOL = 1e-6  # C vs the Python twin (same QPs, same QP solver settings): rounding only
C_TO_NMPC_TOL = 1e-4  # C vs NonlinearMPC as it flies (OSQP: polished in Python; qp_eps = 1e-8)
DAQP_C_TOL = 1e-10  # DAQP: the twin is the controller itself, same calls on data equal to
# rounding (the C condenses interval by interval, Python in one CasADi Function)
ONBOARD_RAM = 256 * 1024  # bytes: static RAM target of an STM32H7-class computer (issue 19)
DROP_MISS_TOL = 1e-3  # m, miss distance of the C closed loop vs the Python closed loop
SHORT_DROP = {"release_height": 35.0, "release_distance": 70.0}  # 13 s: the default is 23 s
DROP_COMMAND_TOL = 1e-4  # commands of the two closed loops, step by step


@pytest.fixture(scope="module", params=["daqp", "osqp"])
def mpc(rigid6: ParafoilModel, request: pytest.FixtureRequest) -> NonlinearMPC:
    """The drop's NMPC with the condensed QP on DAQP (the default) and the sparse one on OSQP."""
    return NonlinearMPC(rigid6, replace(DropScenario().nmpc, qp_solver=request.param))


@pytest.fixture(scope="module")
def built(mpc: NonlinearMPC, tmp_path_factory: pytest.TempPathFactory
          ) -> tuple[common.GeneratedLibrary, dict[str, list[str]]]:
    lib = gen.generate(mpc, tmp_path_factory.mktemp("nmpc"), "warg-2006")
    return lib, common.build(lib)


@pytest.fixture(scope="module")
def report(built: tuple[common.GeneratedLibrary, dict[str, list[str]]], mpc: NonlinearMPC
           ) -> dict[str, object]:
    return gen.check(built[0], mpc, n=200, seed=0, repeats=1)


def test_settings_are_the_issue_size(mpc: NonlinearMPC) -> None:
    assert mpc.settings.horizon == 20 and mpc.model.nx == 12 and mpc.settings.solver == "rti"


def test_builds_without_warnings_in_controller_sources(
        built: tuple[common.GeneratedLibrary, dict[str, list[str]]]) -> None:
    lib, warnings = built
    assert warnings["controller"] == []
    assert lib.static_library.is_file() and lib.shared_library.is_file()


def test_c_matches_python_on_200_seeded_steps(report: dict[str, object], mpc: NonlinearMPC
                                             ) -> None:
    assert report["steps"] == 200
    assert report["max_abs_diff"] <= C_TO_TWIN_TOL  # type: ignore[operator]
    assert report["iterations_match"] == 1.0
    assert report["max_abs_diff_controller"] <= C_TO_NMPC_TOL  # type: ignore[operator]
    if mpc.settings.qp_solver == "daqp":
        assert report["max_abs_diff_controller"] <= DAQP_C_TOL  # type: ignore[operator]


def test_daqp_library_carries_its_sources_and_licence(
        built: tuple[common.GeneratedLibrary, dict[str, list[str]]], mpc: NonlinearMPC) -> None:
    lib, _ = built
    daqp_dir = lib.folder / "daqp"
    if mpc.settings.qp_solver == "osqp":
        assert not daqp_dir.exists() and (lib.folder / "osqp").is_dir()
        return
    assert (daqp_dir / "LICENSE").read_text().startswith("MIT License")
    assert {f"pf_daqp_{n}" for n in DAQP_C_FILES} <= {p.name for p in daqp_dir.glob("*.c")}
    header = lib.header.read_text()
    assert "DAQP (dual active set)" in header and "OSQP" not in header


def test_c_library_needs_only_libc_libm_and_never_allocates(report: dict[str, object]) -> None:
    assert set(report["external_symbols"]) <= common.ALLOWED_SYMBOLS  # type: ignore[arg-type]
    assert report["alloc_calls_after_init"] == 0
    valgrind = report["valgrind"]
    assert isinstance(valgrind, dict)
    if valgrind["clean"] is None:
        pytest.skip("valgrind not installed")
    assert valgrind["clean"] is True, valgrind["summary"]
    assert valgrind["steps"] == gen.VALGRIND_STEPS
    assert 0 < report["static_ram_bytes"] < 4_000_000  # type: ignore[operator]


def test_daqp_library_fits_the_onboard_ram(report: dict[str, object], mpc: NonlinearMPC
                                           ) -> None:
    """The DAQP library's static RAM (data + bss, DAQP's arena included) is at most 256 KiB:
    the condensing keeps neither T nor its products, P_c shares DAQP's M."""
    if mpc.settings.qp_solver != "daqp":
        pytest.skip("the OSQP library holds OSQP's KKT workspace")
    assert report["static_ram_bytes"] <= ONBOARD_RAM  # type: ignore[operator]


def test_generated_guess_is_the_controllers(mpc: NonlinearMPC) -> None:
    """The cold and shifted initial guesses of the C are NonlinearMPC.initial_guess's."""
    cold, shift = gen._guess_functions(mpc)
    rows = gen.sample_rows(mpc, 2, seed=5)
    p = rows[0]
    assert_allclose(np.asarray(cold(p)).ravel(), mpc.initial_guess(p, None), atol=1e-12,
                    err_msg="cold guess")
    w = np.asarray(cold(p)).ravel() + 0.01
    assert_allclose(np.asarray(shift(w, p)).ravel(), mpc.initial_guess(p, w.copy()),
                    atol=1e-12, err_msg="shifted guess")


def _defines(header: Path) -> dict[str, str]:
    return dict(re.findall(r"^#define (PF_NMPC_\w+) (\S+)$", header.read_text(), re.M))


def test_header_layouts_match_the_settings(
        built: tuple[common.GeneratedLibrary, dict[str, list[str]]], mpc: NonlinearMPC) -> None:
    lib, _ = built
    d = _defines(lib.header)
    s = mpc.settings
    N = s.horizon
    assert int(d["PF_NMPC_NX"]) == 12 == lib.nx
    assert int(d["PF_NMPC_NU"]) == 2 == lib.nu
    assert int(d["PF_NMPC_N"]) == N
    assert int(d["PF_NMPC_NREF"]) == mpc.np_ - 12 == lib.nref
    assert int(d["PF_NMPC_NZ"]) == mpc.nw == lib.nz
    assert int(d["PF_NMPC_Z_U"]) == 12 * (N + 1)
    assert int(d["PF_NMPC_REF_REF_POSITIONS"]) == 0
    assert int(d["PF_NMPC_REF_REF_HEADINGS"]) == 3 * N
    assert int(d["PF_NMPC_REF_WIND"]) == 5 * N
    assert int(d["PF_NMPC_REF_U_PREV"]) == 5 * N + 3
    assert int(d["PF_NMPC_SUBSTEPS"]) == mpc.substeps
    assert float(d["PF_NMPC_DT"]) == s.dt
    assert float(d["PF_NMPC_DESIGN_BRAKE"]) == s.design_brake
    assert lib.layout == gen.ref_layout(mpc)
    assert common.GeneratedLibrary.load(lib.folder) == lib


def test_source_bounds_the_cold_start_as_the_settings(
        built: tuple[common.GeneratedLibrary, dict[str, list[str]]], mpc: NonlinearMPC) -> None:
    """The C's cold start iterates at most ``cold_budget`` times, as the Python RTI (the
    parity test's iteration counts then match on the first, cold, step too)."""
    source = (built[0].folder / "pf_nmpc.c").read_text()
    assert re.findall(r"^#define COLD_SQP (\d+)$", source, re.M) == [
        str(mpc.settings.cold_budget)]
    assert mpc.settings.cold_budget == mpc.settings.cold_iterations == 3
    assert re.findall(r"^#define COLD_STEPS (\d+)$", source, re.M) == [str(mpc.settings.cold_steps)]


def test_rejects_other_solvers(rigid6: ParafoilModel, tmp_path: Path) -> None:
    with pytest.raises(common.CodegenError, match="expected 'rti' for code generation"):
        gen.generate(NonlinearMPC(rigid6, NMPCSettings(horizon=3, solver="sqp",
                                                       compile=False)), tmp_path, "warg-2006")


def test_ctypes_controller_checks_arguments(
        built: tuple[common.GeneratedLibrary, dict[str, list[str]]]) -> None:
    c = CNonlinearMPC(built[0])
    N = c.settings.horizon
    with pytest.raises(SolverError, match="x0: expected shape"):
        c.solve(np.zeros(11), np.zeros((3, N)), np.zeros(N))
    with pytest.raises(SolverError, match="ref_headings: expected 20 values"):
        c.solve(np.zeros(12), np.zeros((3, N)), np.zeros(N - 1))
    with pytest.raises(SolverError, match="shift: expected True"):
        c.solve(np.zeros(12), np.zeros((3, N)), np.zeros(N), shift=False)


def test_closed_loop_drop_with_the_c_controller(
        built: tuple[common.GeneratedLibrary, dict[str, list[str]]],
        rigid6: ParafoilModel) -> None:
    """A short drop flown by the generated NMPC itself vs the Python closed loop."""
    scenario = DropScenario(**SHORT_DROP)
    rc = run_drop_with(scenario, CNonlinearMPC(built[0]), rigid6)
    rp = run_drop(scenario, "nmpc", rigid6)
    assert_allclose(rc.metrics["miss_distance_m"], rp.metrics["miss_distance_m"],
                    atol=DROP_MISS_TOL, err_msg="miss distance, C vs Python closed loop")
    assert rc.metrics["through_window"] == rp.metrics["through_window"]
    n = min(len(rc.log.u_cmd), len(rp.log.u_cmd))
    assert n > 50
    assert_allclose(rc.log.u_cmd[:n], rp.log.u_cmd[:n], atol=DROP_COMMAND_TOL,
                    err_msg="commands, C vs Python closed loop")
