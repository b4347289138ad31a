"""The Gauss-Newton SQP converges to the NLP's optimum: on the closed-loop problems of
``bench/nmpc.py`` (N = 20, a straight glide into a 3 deg/s turn in a 1.1 m/s wind) it stops
SOLVED, with both residuals below the tolerance, at IPOPT's solution (exact Hessian, the same
NLP). With the earlier filter line search it cycled between two iterates to its 50-iteration
limit there, 0.09 off IPOPT's first input."""

from __future__ import annotations

import numpy as np
import pytest

from mpc_parafoil.analysis.trim import trim
from mpc_parafoil.control.base import SolveStatus
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.integrators import rk4_step

DT, N, STEPS = 0.25, 20, 4
WIND = np.array([1.0, 0.5, 0.0])
TURN_RATE = np.deg2rad(3.0)
FIRST_INPUT_TOL = 1e-3  # the bound on the SQP's first input against IPOPT's


def _reference(speed: float, sink: float, t0: float) -> tuple[np.ndarray, np.ndarray]:
    """``bench/nmpc.py``'s reference: positions (3, N) and courses (N) from ``t0``."""
    t = t0 + DT * np.arange(1, N + 1)
    psi = TURN_RATE * np.clip(t - 5.0, 0.0, None)
    tt = np.clip(t - 5.0, 0.0, None)
    R = speed / TURN_RATE
    pn = np.minimum(t, 5.0) * speed + R * np.sin(TURN_RATE * tt)
    pe = R * (1.0 - np.cos(TURN_RATE * tt))
    course = np.arctan2(speed * np.sin(psi) + WIND[1], speed * np.cos(psi) + WIND[0])
    return np.vstack([pn + WIND[0] * t, pe + WIND[1] * t, 500.0 - sink * t]), course


@pytest.mark.slow
def test_sqp_converges_to_ipopt_on_the_bench_sequence(rigid6: ParafoilModel) -> None:
    tp = trim(rigid6, 0.5)
    plant = rk4_step(rigid6, 13)
    rti = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N))
    sqp = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, solver="sqp"))
    ipopt = NonlinearMPC(rigid6, NMPCSettings(dt=DT, horizon=N, solver="ipopt"))
    x = np.asarray(tp.x, dtype=float).copy()
    x[2], x[5] = 500.0, 0.1
    u = np.array([0.5, 0.0])
    for k in range(STEPS):
        ref, course = _reference(tp.horizontal_speed, tp.sink_rate, k * DT)
        rs = sqp.solve(x, ref, course, WIND, u)
        ri = ipopt.solve(x, ref, course, WIND, u)
        assert ri.status is SolveStatus.SOLVED
        assert rs.status is SolveStatus.SOLVED, f"step {k}: {rs.status} after {rs.iterations}"
        assert rs.iterations < sqp.settings.max_iter
        assert rs.primal_residual <= sqp.settings.kkt_tol
        assert rs.dual_residual <= sqp.settings.kkt_tol
        assert np.max(np.abs(rs.u - ri.u)) <= FIRST_INPUT_TOL, f"step {k}"
        assert rs.cost <= ri.cost + 1e-4  # the same optimum, not another local one
        u = rti.solve(x, ref, course, WIND, u).u
        x = np.asarray(plant(x, u, WIND, DT), dtype=float).ravel()
