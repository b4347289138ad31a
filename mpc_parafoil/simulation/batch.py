"""Batches of open-loop flights with constant inputs and wind, through ``Function.map``.

:func:`simulate_batch` integrates many flights of one model with the RK4 ``N``-step chain of
:mod:`mpc_parafoil.model.integrators`; with ``compile=True`` the compiled chain is called once per
flight, in place on the output array, over worker threads. The histories are raw and
rectangular: no ground stop and no health checks (:mod:`mpc_parafoil.simulation.health`).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import SimulationError
from mpc_parafoil.jit import CompileError, NativeFunction, compiled_native
from mpc_parafoil.model.base import ParafoilModel
from mpc_parafoil.model.integrators import rk4_step, rk4_steps

__all__ = ["MAX_STEPS", "simulate_batch"]

Array = npt.NDArray[np.float64]

MAX_STEPS = 10_000_000
"""Most steps of one flight (``t_final / dt``): bounds a run that a typo could make endless."""


def simulate_batch(
    model: ParafoilModel,
    x0: npt.ArrayLike,
    controls: npt.ArrayLike = (0.0, 0.0),
    wind: npt.ArrayLike = (0.0, 0.0, 0.0),
    t_final: float = 60.0,
    dt: float = 0.01,
    *,
    compile: bool = False,
    threads: int = 1,
) -> Array:
    """Simulate a batch of flights with constant inputs through ``Function.map``.

    With ``compile=True`` the compiled ``N``-step function is called once per flight, in place
    on the output array, with the flights split over ``threads`` worker threads (the native call
    releases the GIL); the numbers are those of the mapped Function.

    Parameters
    ----------
    model : ParafoilModel
        The plant.
    x0 : (B, nx) or (nx,) array
        Initial states.
    controls : (B, 2) or (2,) array
        Constant inputs per flight.
    wind : (B, 3) or (3,) array
        Constant wind per flight, north-east-up, m/s.
    t_final : float
        Duration, s (``N = ceil(t_final / dt)`` steps).
    dt : float
        Step, s.
    compile : bool
        Compile to native code (falls back to CasADi's VM without a compiler).
    threads : int
        Worker threads (``1`` = serial).

    Returns
    -------
    (B, N + 1, nx) array
        State histories on the common grid ``dt * arange(N + 1)``; no ground stop (the batch is
        rectangular; truncate with the altitude column).
    """
    X0 = np.atleast_2d(np.asarray(x0, dtype=float))
    if X0.ndim != 2 or X0.shape[1] != model.nx:
        raise SimulationError(f"x0: expected shape (B, {model.nx}), got {X0.shape}")
    B = X0.shape[0]
    per_flight = []
    for name, arr, k in (("controls", controls, model.nu), ("wind", wind, 3)):
        a = np.atleast_2d(np.asarray(arr, dtype=float))
        if a.ndim != 2 or a.shape[1] != k or a.shape[0] not in (1, B):
            raise SimulationError(f"{name}: expected shape ({k},) or ({B}, {k}), got {a.shape}")
        per_flight.append(np.broadcast_to(a, (B, k)))
    Uc, Wc = per_flight
    for name, arr in (("x0", X0), ("controls", Uc), ("wind", Wc)):
        if not np.all(np.isfinite(arr)):
            raise SimulationError(f"{name}: expected finite values")
    n = int(np.ceil(t_final / dt - 1e-9))
    if n < 1 or n > MAX_STEPS:
        raise SimulationError(f"t_final / dt: expected 1 to {MAX_STEPS} steps, got {n}")
    many = rk4_steps(rk4_step(model), n)
    if compile:
        try:
            many_c, nat = compiled_native(many)
        except CompileError:
            nat = None
        else:
            if nat is not None:
                return _batch_native(nat, X0, Uc, Wc, n, dt, threads)
            many = many_c
    batch = many.map(B, "thread", threads) if threads > 1 else many.map(B)
    xs = np.asarray(batch(X0.T, np.repeat(Uc.T, n, axis=1), np.repeat(Wc.T, n, axis=1), dt))
    out = np.empty((B, n + 1, model.nx))
    out[:, 0] = X0
    out[:, 1:] = xs.reshape(model.nx, B, n).transpose(1, 2, 0)
    return out


def _batch_native(
    nat: NativeFunction, X0: Array, Uc: Array, Wc: Array, n: int, dt: float, threads: int
) -> Array:
    """:func:`simulate_batch` on the compiled ``n``-step chunk: one in-place call per flight.

    Flights are split into ``threads`` contiguous groups run on worker threads; the native call
    releases the GIL, so they run in parallel.
    """
    B, nx = X0.shape
    out = np.empty((B, n + 1, nx))
    out[:, 0] = X0
    x0s = np.ascontiguousarray(X0, dtype=float)
    dts = np.full(n, float(dt))

    def flights(idx: range) -> None:
        ub, wb = np.empty((n, Uc.shape[1])), np.empty((n, 3))
        for b in idx:
            ub[:] = Uc[b]
            wb[:] = Wc[b]
            nat([x0s[b], ub, wb, dts], [out[b, 1:]])

    t = max(int(threads), 1)
    groups = [g for g in (range(B * i // t, B * (i + 1) // t) for i in range(t)) if len(g)]
    if len(groups) <= 1:
        for g in groups:
            flights(g)
        return out
    with ThreadPoolExecutor(max_workers=len(groups)) as pool:
        for fut in [pool.submit(flights, g) for g in groups]:
            fut.result()
    return out
