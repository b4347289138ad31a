"""The heading MPC's condensed QP on DAQP: the Python twin is the QP's optimum, and the generated
C library equals it step by step (the drop's dt = 0.25 s, N = 20, and the codegen default)."""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from mpc_parafoil.codegen import command, common
from mpc_parafoil.codegen import lmpc_daqp as gen
from mpc_parafoil.control.lmpc import LinearMPC, LinearMPCSettings
from mpc_parafoil.flight.drop import DropScenario
from mpc_parafoil.model import ParafoilModel

C_TO_TWIN_TOL = 1e-8  # C vs DaqpLinearMPC (same DAQP calls on the same data): rounding only
EXACT_TOL = 1e-8  # C vs LinearMPC (OSQP, polished: the exact active set): both exact optima
KKT_TOL = 1e-9  # stationarity, primal and complementarity residuals of the twin's solution


@pytest.fixture(scope="module", params=["drop", "default"])
def mpc(rigid6: ParafoilModel, request: pytest.FixtureRequest) -> LinearMPC:
    """The linear MPC as flown in the drop (dt 0.25 s, N = 20) and the codegen default."""
    s = DropScenario().lmpc if request.param == "drop" else LinearMPCSettings()
    return LinearMPC(rigid6, s)


def test_twin_solution_is_the_condensed_qps_optimum(mpc: LinearMPC) -> None:
    """KKT conditions of the condensed QP at DAQP's solution, from the QP's own matrices: a
    small and a large (saturating) heading change."""
    twin = gen.DaqpLinearMPC(mpc)
    qp, N = twin.qp, mpc.settings.horizon
    A = qp.A.toarray()
    for d in (0.05, 1.5):
        v = np.concatenate([np.zeros(4), np.full(N, d), [0.0]])
        q, lo, hi = qp.qp_vectors(v)
        twin._model.update(f=q, bupper=hi[twin.rows], blower=lo[twin.rows],
                           sense=np.zeros(qp.m, dtype=np.intc))
        z, _, flag, info = twin._model.solve()
        assert flag == 1
        y = np.empty(qp.m)
        y[twin.rows] = info["lam"]
        Az = A @ z
        assert np.max(np.abs(twin.H @ z + q + A.T @ y)) <= KKT_TOL
        assert np.all(Az <= hi + KKT_TOL) and np.all(Az >= lo - KKT_TOL)
        slack = np.where(y > 0, hi - Az, np.where(y < 0, Az - lo, 0.0))
        assert np.max(np.abs(y * slack)) <= KKT_TOL


@pytest.mark.cc
@pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                    reason="needs gcc and make")
def test_c_library_equals_its_twin_and_the_controller(
        mpc: LinearMPC, tmp_path_factory: pytest.TempPathFactory) -> None:
    """200 seeded closed-loop rows through the C and Python: the twin to rounding with equal
    DAQP iterations, LinearMPC (polished OSQP) to its exactness; libc and libm only, no
    allocation after init, valgrind clean."""
    lib = gen.generate(mpc, tmp_path_factory.mktemp("lmpc_daqp"), "warg-2006")
    warnings = common.build(lib)
    assert warnings["controller"] == []
    report = gen.check(lib, mpc, n=200, seed=0, repeats=1)
    assert report["max_abs_diff"] <= C_TO_TWIN_TOL
    assert report["iterations_match"] == 1.0
    assert report["max_abs_diff_controller"] <= EXACT_TOL
    assert set(report["external_symbols"]) <= common.ALLOWED_SYMBOLS
    assert report["alloc_calls_after_init"] == 0
    valgrind = report["valgrind"]
    if valgrind["clean"] is not None:
        assert valgrind["clean"] is True, valgrind["summary"]
    assert "DAQP active-set iterations" in lib.header.read_text()


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="mpc-parafoil")
    command.add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(argv)


@pytest.mark.cc
@pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("make") is None,
                    reason="needs gcc and make")
def test_command_builds_the_daqp_library(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                         ) -> None:
    settings = tmp_path / "s.toml"
    settings.write_text("[lmpc]\nhorizon = 8\ndt = 0.5\n")
    out = tmp_path / "gen"
    code = command.run(_parse(["codegen", "lmpc", "--qp-solver", "daqp", "--settings",
                               str(settings), "--out", str(out), "--check", "--steps", "30",
                               "--no-valgrind"]))
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    assert result["qp_solver"] == "daqp" and result["settings"]["horizon"] == 8
    assert result["max_abs_diff"] <= C_TO_TWIN_TOL and result["iterations_match"] == 1.0
    assert (out / "daqp" / "LICENSE").is_file() and not (out / "osqp").exists()
    assert "--qp-solver daqp" in result["command"]


def test_command_refuses_a_qp_solver_for_the_nmpc(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    code = command.run(_parse(["codegen", "nmpc", "--qp-solver", "daqp", "--out",
                               str(tmp_path / "o")]))
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("mpc-parafoil: error: --qp-solver: expected it with lmpc only")
