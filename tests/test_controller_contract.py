"""The controller contract: ``step(t, estimate, reference)``, the problem descriptions, the
one status map, and code generation reading only the public description."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.control.base import (
    QP_STATUS,
    AttitudeReference,
    LateralReference,
    PathReference,
    SolveStatus,
    qp_status,
)
from mpc_parafoil.control.lmpc import LinearMPC, LinearMPCSettings
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.control.pole_placement import PolePlacement
from mpc_parafoil.world.navigation import Estimate

CODEGEN = Path(__file__).parents[1] / "mpc_parafoil" / "codegen"


def _estimate(x: np.ndarray, wind: np.ndarray) -> Estimate:
    return Estimate(t=0.0, x=x, wind=wind, gyro_bias=np.zeros(3), covariance=np.eye(17))


@pytest.fixture(scope="module")
def glide(rigid6):
    tp = trim(rigid6, 0.5, 0.0)
    x = tp.x.copy()
    x[3] += 0.05  # a small bank, so that every controller has something to do
    return x


def test_lmpc_step_is_solve_on_the_lateral_states_by_name(rigid6, glide) -> None:
    a, b = LinearMPC(rigid6, LinearMPCSettings()), LinearMPC(rigid6, LinearMPCSettings())
    names = [rigid6.state_names[i] for i in a.problem.state_indices]
    assert names == ["phi", "psi", "p", "r"]
    ref = np.full(a.settings.horizon, glide[5] + 0.3)
    got = a.step(0.0, _estimate(glide, np.zeros(3)), LateralReference(ref, 0.1))
    want = b.solve(glide[[rigid6.state_index(n) for n in names]], ref, 0.1)
    assert_array_equal(got.u, want.u)
    assert_array_equal(got.plan, want.plan)


def test_pole_placement_step_is_solve_with_the_estimated_wind(rigid6, glide) -> None:
    a, b = PolePlacement(rigid6), PolePlacement(rigid6)
    wind = np.array([1.0, -2.0, 0.0])
    got = a.step(0.0, _estimate(glide, wind), AttitudeReference(0.1, glide[5] + 0.2))
    want = b.solve(glide, 0.1, glide[5] + 0.2, wind=wind)
    assert_array_equal(got.u, want.u)
    assert_array_equal(a.xi, b.xi)


def test_nmpc_step_is_solve_along_the_path_reference(rigid6, glide) -> None:
    s = NMPCSettings(horizon=8, compile=False)
    a, b = NonlinearMPC(rigid6, s), NonlinearMPC(rigid6, s)
    N, wind = s.horizon, np.array([1.0, 0.5, 0.0])
    t = s.dt * np.arange(1, N + 1)
    pos = np.vstack([glide[0] + 9.0 * t, glide[1] + 0.0 * t, glide[2] - 3.0 * t])
    ang = np.full(N, 0.1)
    got = a.step(0.0, _estimate(glide, wind),
                 PathReference(pos, ang, np.zeros(N), np.array([0.5, 0.0]), 0.4))
    want = b.solve(glide, pos, ang, wind, (0.5, 0.0), ref_tracks=np.zeros(N), ds_ref=0.4)
    assert_array_equal(got.u, want.u)


def test_problem_descriptions_are_frozen_and_consistent(rigid6) -> None:
    lmpc = LinearMPC(rigid6, LinearMPCSettings())
    pb = lmpc.problem
    with pytest.raises(dataclasses.FrozenInstanceError):
        pb.horizon = 3  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        pb.lower[0] = 1.0
    with pytest.raises(TypeError):
        pb.weights["q_heading"] = 2.0  # type: ignore[index]
    assert pb.n_variables == pb.P.shape[0] == pb.A.shape[1]
    # the description is the QP the controller solves: its P against LinearMPC.qp
    assert_array_equal(pb.P.toarray(), lmpc.qp(np.zeros(4), np.zeros(pb.horizon))["P"].toarray())
    nmpc = NonlinearMPC(rigid6, NMPCSettings(horizon=6, compile=False))
    q = nmpc.problem
    ends = [start + size for start, size in q.parameters.values()]
    starts = [start for start, _ in q.parameters.values()]
    assert starts[1:] == ends[:-1] and ends[-1] == q.n_parameters == nmpc.np_
    assert q.jacobian_sparsity.shape == (q.n_defects + q.n_constraints, q.n_variables)
    for name, fn in q.functions.items():
        assert fn.n_in() >= 2 and all(fn.name_in(i) for i in range(fn.n_in())), name


@pytest.mark.parametrize(("backend", "outcome", "status"), [
    ("osqp", "solved", SolveStatus.SOLVED),
    ("osqp", "primal infeasible inaccurate", SolveStatus.INFEASIBLE),
    ("osqp", "maximum iterations reached", SolveStatus.MAX_ITER),
    ("osqp", "unsolved", SolveStatus.FAILED),
    ("daqp", 1, SolveStatus.SOLVED),
    ("daqp", -4, SolveStatus.MAX_ITER),
    ("daqp", -6, SolveStatus.FAILED),
], ids=lambda v: str(v))
def test_one_status_map_for_both_qp_solvers(backend, outcome, status) -> None:
    assert qp_status(backend, outcome) is status
    assert {b for b, _ in QP_STATUS} == {"osqp", "daqp"}


def test_codegen_reads_no_private_attribute_of_another_object() -> None:
    foreign = re.compile(r"\b(?!self\b)[A-Za-z_]\w*\._[a-z]\w*")
    hits = [f"{f.name}:{i}: {line.strip()}" for f in sorted(CODEGEN.glob("*.py"))
            for i, line in enumerate(f.read_text().splitlines(), 1)
            if foreign.search(line) and not line.lstrip().startswith(("from ", "import "))]
    assert not hits, "\n".join(hits)
