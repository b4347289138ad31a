"""Timing of compiled CasADi Functions shared by the benchmarks (imported as ``timing``)."""

from __future__ import annotations

import time
from collections.abc import Callable

import casadi as ca
import numpy as np

from mpc_parafoil.jit import native


def dense(f: ca.Function) -> ca.Function:
    """``f`` with dense outputs (what :func:`mpc_parafoil.jit.native` calls)."""
    args = f.mx_in()
    return ca.Function(f.name() + "_dense", args, [ca.densify(o) for o in f.call(args)])


def native_timer(f: ca.Function, inputs: list[np.ndarray], warmup: int = 10
                 ) -> Callable[[int], list[float]]:
    """A callable timing ``calls`` calls of ``f`` compiled with ``-O2`` (after ``warmup``
    untimed ones): their wall times, us."""
    nf = native(f)
    outs = [np.zeros(int(f.nnz_out(i))) for i in range(f.n_out())]
    for _ in range(warmup):
        nf(inputs, outs)

    def batch(calls: int) -> list[float]:
        times = []
        for _ in range(calls):
            t0 = time.perf_counter()
            nf(inputs, outs)
            times.append((time.perf_counter() - t0) * 1e6)
        return times

    return batch
