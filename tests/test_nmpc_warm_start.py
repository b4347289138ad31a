"""DAQP's working set carried from step to step (CondensedQP.warm_start).

The shift map of the constraints must name, for each row of ``c``, the same constraint one
stage later: checked against ``c`` itself on a decision vector shifted by one stage. A warm
start must not move the QP's solution (DAQP solves the strictly convex QP exactly, from any
starting working set), only shorten the active-set search.
"""

from __future__ import annotations

import numpy as np
import pytest

from mpc_parafoil.codegen import nmpc as gen_n
from mpc_parafoil.control.nmpc import NU, NX, NMPCSettings, NonlinearMPC
from mpc_parafoil.control.nmpc_qp import shift_rows, warm_sense
from mpc_parafoil.errors import SolverError
from mpc_parafoil.model import ParafoilModel

N = 8


def test_shift_rows_name_the_same_constraint_one_stage_later(rigid6: ParafoilModel) -> None:
    mpc = NonlinearMPC(rigid6, NMPCSettings(horizon=N, compile=False))
    pb = mpc.problem
    rng = np.random.default_rng(3)
    w = rng.normal(0.0, 1.0, mpc.nw)
    iu = pb.input_offset
    X = w[:iu].reshape(N + 1, NX)
    U = w[iu:iu + NU * N].reshape(N, NU)
    S = w[iu + NU * N:].reshape(2, N)
    p = rng.normal(0.0, 1.0, mpc.np_)
    a_u, _ = pb.parameters["u_prev"]
    # one stage later: X_k -> X_{k+1}, U_k -> U_{k+1}, the input before U_0 is U_0 itself
    ws = np.concatenate([np.vstack([X[1:], X[-1:]]).ravel(), np.vstack([U[1:], U[-1:]]).ravel(),
                         np.hstack([S[:, 1:], S[:, -1:]]).ravel()])
    ps = p.copy()
    ps[a_u:a_u + NU] = U[0]
    c = np.asarray(pb.functions["terms"](w, p)[3], dtype=float).ravel()
    cs = np.asarray(pb.functions["terms"](ws, ps)[3], dtype=float).ravel()
    succ = np.asarray(pb.constraint_shift)
    moved = succ != np.arange(len(c))
    assert moved.sum() == len(c) * (N - 1) // N  # all but the last stage's rows move
    assert np.max(np.abs(cs[moved] - c[succ[moved]])) <= 1e-12


def test_shift_rows_refuses_blocks_that_do_not_make_the_rows() -> None:
    with pytest.raises(SolverError, match="expected blocks of 10 rows"):
        shift_rows([2, 1], 4, 10)
    assert shift_rows([1], 3, 3).tolist() == [1, 2, 2]


def test_warm_sense_marks_the_bound_of_the_multipliers_sign() -> None:
    assert warm_sense(np.array([0.5, -2.0, 0.0])).tolist() == [1, 3, 0]


def test_warm_start_keeps_the_solution_and_cuts_the_iterations(rigid6: ParafoilModel) -> None:
    s = NMPCSettings(horizon=N)
    mpc = NonlinearMPC(rigid6, s)
    rows, (u_warm, _, its_warm) = gen_n.closed_loop_rows(mpc, 30, seed=2)
    cold = NonlinearMPC(rigid6, s)
    assert cold._cqp is not None
    cold._cqp.warm_start = lambda cold_, shift=True: cold._cqp._sense.fill(0)  # type: ignore
    u_cold, _, its_cold = gen_n.python_steps(cold, rows)
    assert np.max(np.abs(u_cold - u_warm)) <= 1e-9
    assert np.mean(its_warm[1:]) < 0.5 * np.mean(its_cold[1:])
