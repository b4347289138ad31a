"""Generated C of the heading MPC: compile, compare with Python step by step, header layouts,
no allocation, valgrind, a drop with the C controller in the loop, and the command line."""

from __future__ import annotations

import argparse
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mpc_parafoil.codegen import command, common
from mpc_parafoil.codegen import lmpc as gen
from mpc_parafoil.codegen.condensed import CondensedLinearMPC, CondensedQP
from mpc_parafoil.codegen.ctypes_controller import CLinearMPC, run_drop_with
from mpc_parafoil.control.base import Fallback, SolveStatus
from mpc_parafoil.control.lmpc import LinearMPC, LinearMPCSettings
from mpc_parafoil.errors import SolverError
from mpc_parafoil.flight.drop import DropScenario, run_drop
from mpc_parafoil.model import ParafoilModel

pytestmark = [pytest.mark.cc, pytest.mark.skipif(
    shutil.which("gcc") is None or shutil.which("make") is None, reason="needs gcc and make")]

C_TO_TWIN_TOL = 1e-8  # C vs the Python twin (same QP, same OSQP settings): rounding only
C_TO_LMPC_TOL = 1e-4  # C vs LinearMPC as it flies (polished, adaptive rho): OSQP's eps = 1e-6
DROP_MISS_TOL = 1e-3  # m, miss distance of the C closed loop vs the Python closed loop
SHORT_DROP = {"release_height": 35.0, "release_distance": 70.0}  # 13 s: the default is 23 s
DROP_COMMAND_TOL = 1e-4  # delta_a of the two closed loops, step by step


@pytest.fixture(scope="module")
def mpc(rigid6: ParafoilModel) -> LinearMPC:
    return LinearMPC(rigid6, LinearMPCSettings())


@pytest.fixture(scope="module")
def built(mpc: LinearMPC, tmp_path_factory: pytest.TempPathFactory
          ) -> tuple[common.GeneratedLibrary, dict[str, list[str]]]:
    lib = gen.generate(mpc, tmp_path_factory.mktemp("lmpc"), "warg-2006")
    return lib, common.build(lib)


@pytest.fixture(scope="module")
def report(built: tuple[common.GeneratedLibrary, dict[str, list[str]]], mpc: LinearMPC
           ) -> dict[str, object]:
    return gen.check(built[0], mpc, n=200, seed=0, repeats=3)


def test_condensed_qp_has_the_sparse_minimiser(mpc: LinearMPC) -> None:
    """The condensed QP's solution, expanded, is the sparse QP's (unconstrained and active)."""
    qp = CondensedQP(mpc)
    N = mpc.settings.horizon
    for d in (0.05, 1.5):  # a small turn (no bound active) and a large one (saturated)
        v = np.concatenate([[0.0, 0.0, 0.0, 0.0], np.full(N, d), [0.0]])
        twin = CondensedLinearMPC(mpc)
        mpc.reset()
        r_sparse = mpc.solve(v[:4], v[4:4 + N], 0.0)
        r_cond = twin.solve(v[:4], v[4:4 + N], 0.0)
        assert_allclose(r_cond.plan, r_sparse.plan, atol=1e-4,
                        err_msg=f"condensed vs sparse plan, heading step {d} rad")
        assert_allclose(qp.full(v, r_cond.plan[:, 0])[:N * 4], r_cond.predicted.ravel(),
                        atol=1e-12, err_msg="expanded states")


def test_builds_without_warnings_in_controller_sources(
        built: tuple[common.GeneratedLibrary, dict[str, list[str]]]) -> None:
    lib, warnings = built
    assert warnings["controller"] == []
    assert lib.static_library.is_file() and lib.shared_library.is_file()


def test_c_matches_python_on_200_seeded_steps(report: dict[str, object]) -> None:
    assert report["max_abs_diff"] <= C_TO_TWIN_TOL  # type: ignore[operator]
    assert report["iterations_match"] == 1.0
    assert report["max_abs_diff_controller"] <= C_TO_LMPC_TOL  # type: ignore[operator]


def test_c_library_needs_only_libc_libm_and_never_allocates(report: dict[str, object]) -> None:
    assert set(report["external_symbols"]) <= common.ALLOWED_SYMBOLS  # type: ignore[arg-type]
    assert report["alloc_calls_after_init"] == 0
    valgrind = report["valgrind"]
    assert isinstance(valgrind, dict)
    if valgrind["clean"] is None:
        pytest.skip("valgrind not installed")
    assert valgrind["clean"] is True, valgrind["summary"]
    assert 0 < report["static_ram_bytes"] < 100_000  # type: ignore[operator]
    assert 0 < report["code_bytes"] < 200_000  # type: ignore[operator]


def test_c_step_time_is_measured(report: dict[str, object]) -> None:
    """Timing is machine-dependent; only a gross bound (docs/codegen.md has the numbers)."""
    assert 0.0 < report["c_step_us_median"] <= report["c_step_us_p99"]  # type: ignore[operator]
    assert report["c_step_us_median"] < 2000.0  # type: ignore[operator]


def _defines(header: Path) -> dict[str, str]:
    return dict(re.findall(r"^#define (PF_LMPC_\w+) (\S+)$", header.read_text(), re.M))


def test_header_layouts_match_the_settings(
        built: tuple[common.GeneratedLibrary, dict[str, list[str]]], mpc: LinearMPC) -> None:
    lib, _ = built
    d = _defines(lib.header)
    s = mpc.settings
    N = s.horizon
    assert int(d["PF_LMPC_NX"]) == 4 == lib.nx
    assert int(d["PF_LMPC_N"]) == N
    assert int(d["PF_LMPC_NREF"]) == N + 1 == lib.nref
    assert int(d["PF_LMPC_REF_PSI"]) == 0 and int(d["PF_LMPC_REF_U_PREV"]) == N
    assert int(d["PF_LMPC_NZ"]) == mpc.P.shape[0] == lib.nz
    assert int(d["PF_LMPC_Z_U"]) == mpc._iu
    assert [int(d[f"PF_LMPC_X_{k}"]) for k in ("PHI", "PSI", "P", "R")] == [0, 1, 2, 3]
    assert float(d["PF_LMPC_DT"]) == s.dt
    assert float(d["PF_LMPC_DA_MAX"]) == s.da_max
    assert float(d["PF_LMPC_RATE_MAX"]) == s.rate_max
    assert int(d["PF_LMPC_STATUS_SOLVED"]) == 0 and int(d["PF_LMPC_FALLBACK_SAFE_COMMAND"]) == 2
    assert common.GeneratedLibrary.load(lib.folder) == lib


def test_ctypes_controller_has_the_python_interface(
        built: tuple[common.GeneratedLibrary, dict[str, list[str]]], mpc: LinearMPC) -> None:
    lib, _ = built
    c, twin = CLinearMPC(lib), CondensedLinearMPC(mpc)
    rows = gen.sample_rows(mpc, 5, seed=3)
    N = mpc.settings.horizon
    for row in rows:
        rc = c.solve(row[:4], row[4:4 + N], row[-1])
        rp = twin.solve(row[:4], row[4:4 + N], row[-1])
        assert rc.status is rp.status is SolveStatus.SOLVED
        assert rc.fallback is Fallback.NONE
        assert rc.iterations == rp.iterations
        assert_allclose(rc.plan, rp.plan, atol=C_TO_TWIN_TOL, err_msg="plan")
        assert_allclose(rc.predicted, rp.predicted, atol=C_TO_TWIN_TOL, err_msg="states")
    with pytest.raises(SolverError, match="psi_ref: expected 10 headings"):
        c.solve(rows[0, :4], np.zeros(3), 0.0)
    with pytest.raises(SolverError, match="x0: expected 4 values"):
        c.solve([0, 0, 0], rows[0, 4:4 + N], 0.0)
    # a NaN state falls back as in Python: status failed, the previous plan shifted
    rc = c.solve([np.nan, 0, 0, 0], rows[0, 4:4 + N], 0.0)
    rp = twin.solve([np.nan, 0, 0, 0], rows[0, 4:4 + N], 0.0)
    assert rc.status is rp.status is SolveStatus.FAILED
    assert rc.fallback is rp.fallback is Fallback.SHIFTED_PLAN
    assert_allclose(rc.u, rp.u, atol=C_TO_TWIN_TOL, err_msg="fallback command")
    assert c.fallbacks == 1


def test_c_library_falls_back_on_non_finite_input(
        built: tuple[common.GeneratedLibrary, dict[str, list[str]]], mpc: LinearMPC) -> None:
    """The driver feeds a NaN state: the step applies the shifted plan, then keeps going."""
    lib, _ = built
    rows = gen.sample_rows(mpc, 3, seed=4)
    rows[1, 0] = np.nan
    out, _ = common.run_driver(lib, rows)
    assert out[1, 1] == 5 and out[1, 2] == 1  # FAILED, SHIFTED_PLAN
    assert out[2, 2] == 0
    assert np.all(np.isfinite(out[:, 0]))


def test_closed_loop_drop_with_the_c_controller(rigid6: ParafoilModel,
                                                tmp_path: Path) -> None:
    """A short drop flown by the generated code itself vs the Python closed loop."""
    scenario = DropScenario(**SHORT_DROP)
    lib = gen.generate(LinearMPC(rigid6, scenario.lmpc), tmp_path / "drop", "warg-2006")
    common.build(lib)
    rc = run_drop_with(scenario, CLinearMPC(lib), rigid6)
    rp = run_drop(scenario, "lmpc", rigid6)
    assert rc.metrics["through_window"] and rp.metrics["through_window"]
    assert_allclose(rc.metrics["miss_distance_m"], rp.metrics["miss_distance_m"],
                    atol=DROP_MISS_TOL, err_msg="miss distance, C vs Python closed loop")
    n = min(len(rc.log.u_cmd), len(rp.log.u_cmd))
    assert n > 50
    assert_allclose(rc.log.u_cmd[:n], rp.log.u_cmd[:n], atol=DROP_COMMAND_TOL,
                    err_msg="commands, C vs Python closed loop")


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mpc-parafoil")
    command.add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(argv)


def test_command_check_prints_the_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                       ) -> None:
    settings = tmp_path / "s.toml"
    settings.write_text("[lmpc]\nhorizon = 8\ndt = 0.5\n")
    out = tmp_path / "gen"
    code = command.run(_parse(["codegen", "lmpc", "--settings", str(settings), "--out",
                               str(out), "--check", "--steps", "30", "--no-valgrind"]))
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    for key in ("controller", "max_abs_diff", "c_step_us_median", "c_step_us_p99",
                "python_step_us_median", "code_bytes", "static_ram_bytes"):
        assert key in result
    assert result["controller"] == "lmpc" and result["settings"]["horizon"] == 8
    assert result["max_abs_diff"] <= C_TO_TWIN_TOL
    assert json.loads((out / "check.json").read_text())["steps"] == 30
    # the Cortex-M7 build: its sizes, or a note that the cross compiler is missing
    if result["arm_compiler"] is None:
        assert "gcc-arm-none-eabi" in result["arm_note"] and result["arm_ram_bytes"] is None
    else:
        assert result["arm_text_bytes"] > 0 and result["arm_ram_bytes"] > 0
    # the compiler's warning lines themselves, not only their count
    for part in ("controller", "qp_solver"):
        lines = result["warnings"][part]
        assert len(lines) == result[f"warnings_{part}"]
        assert all("warning:" in line for line in lines)


@pytest.mark.parametrize(("argv", "message"), [
    (["--settings", "{bad}"], r"--settings .*: \[lmpc\] expected fields of LinearMPCSettings .*got "
                              r"horizonn"),
    (["--settings", "{bad_value}"], r"LinearMPCSettings.horizon: expected a valid value"),
    (["--settings", "{missing}"], r"--settings .*: expected a readable TOML file"),
    (["--vehicle", "no-such-vehicle"], r"no-such-vehicle"),
    (["--out", "{file}"], r"--out: expected a folder, got the existing file"),
], ids=["unknown_field", "bad_value", "missing_file", "bad_vehicle", "out_is_file"])
def test_command_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                     argv: list[str], message: str) -> None:
    files = {"bad": tmp_path / "bad.toml", "bad_value": tmp_path / "v.toml",
             "missing": tmp_path / "none.toml", "file": tmp_path / "f.txt"}
    files["bad"].write_text("horizonn = 3\n")
    files["bad_value"].write_text("horizon = 0\n")
    files["file"].write_text("x")
    args = [a.format(**{k: str(v) for k, v in files.items()}) for a in argv]
    code = command.run(_parse(["codegen", "lmpc", "--out", str(tmp_path / "o"), *args]))
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("mpc-parafoil: error: ")
    assert re.search(message, err), err


def test_closed_loop_rows_report_what_a_fresh_twin_does(mpc: LinearMPC) -> None:
    """The check reuses the twin outputs of the row generation: they are a fresh twin's."""
    rows, (u, _, its) = gen.closed_loop_rows(mpc, 40, seed=2)
    u2, _, its2 = gen.python_steps(CondensedLinearMPC(mpc), rows)
    assert_allclose(u2, u, rtol=0.0, atol=0.0, err_msg="twin commands")
    assert np.array_equal(its2, its)
