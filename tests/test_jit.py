"""Native compilation: in-place native calls equal CasADi calls, compiled runs equal the
virtual machine, and a second process finds the compiled libraries in the disk cache."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.jit import HOST_FLAGS, CompileError, native
from mpc_parafoil.model import ParafoilModel
from mpc_parafoil.model.integrators import rk4_step, rk4_steps
from mpc_parafoil.simulation.simulate import (
    ControlSchedule,
    Simulator,
    release_state,
    simulate_batch,
)


def _compiles() -> bool:
    try:
        native(rk4_step(build_model(load_vehicle("warg-2006"), "rigid6")))
    except CompileError:
        return False
    return True


@pytest.mark.cc
def test_native_call_equals_casadi_call(rigid6: ParafoilModel) -> None:
    if not _compiles():
        pytest.skip("no C compiler")
    nat = native(rk4_steps(rk4_step(rigid6), 50))
    x0 = release_state(400.0)
    u = np.tile([0.3, -0.2], (50, 1))
    w = np.tile([1.0, 2.0, 0.0], (50, 1))
    out = np.empty((50, 12))
    nat([x0, u, w, np.full(50, 0.01)], [out])
    ref = np.asarray(nat.function(x0, u.T, w.T, 0.01)).T
    assert np.array_equal(out, ref), f"native vs casadi.external: max diff {abs(out - ref).max()}"
    with pytest.raises(ValueError, match="expected a C-contiguous writable float64 array of 600"):
        nat([x0, u, w, np.full(50, 0.01)], [out.T])
    with pytest.raises(ValueError, match="expected 4 inputs and 1 outputs, got 3 and 1"):
        nat([x0, u, w], [out])


@pytest.mark.cc
def test_host_flags_give_the_bits_of_o2(rigid6: ParafoilModel) -> None:
    """-O3 -march=native without contraction: the same doubles as -O2 (no fused multiply-add)."""
    if not _compiles():
        pytest.skip("no C compiler")
    f = rk4_steps(rk4_step(rigid6), 50)
    try:
        host = native(f, HOST_FLAGS)
    except CompileError:
        pytest.skip("the compiler takes no -march=native")
    x0 = release_state(400.0)
    x0[3:6] += [0.2, -0.1, 0.05]
    u = np.tile([0.3, -0.2], (50, 1))
    w = np.tile([1.0, 2.0, 0.0], (50, 1))
    outs = [np.empty((50, 12)), np.empty((50, 12))]
    for nat, out in zip((native(f), host), outs, strict=True):
        nat([x0, u, w, np.full(50, 0.01)], [out])
    assert np.array_equal(outs[0], outs[1]), f"max diff {abs(outs[0] - outs[1]).max()}"


@pytest.mark.cc
@pytest.mark.parametrize(
    ("controls", "wind", "stop"),
    [
        ((0.2, 0.3), None, None),
        (ControlSchedule.steps((0.0, 0.1, 0.0), (1.234, 0.4, -0.5)), (2.0, -1.0, 0.5), 0.0),
        (lambda t, x: (0.1, 0.3 * np.sin(t)), lambda t, p: (1.0, 0.0, 0.0), 0.0),
    ],
    ids=["constant", "schedule-wind", "callbacks"],
)
def test_compiled_simulator_equals_virtual_machine(
    rigid6: ParafoilModel, controls: object, wind: object, stop: float | None
) -> None:
    if not _compiles():
        pytest.skip("no C compiler")
    x0 = release_state(25.0)
    fast = Simulator(rigid6, 0.01, compile=True, chunk=64).run(x0, controls, wind, 6.0, stop)
    slow = Simulator(rigid6, 0.01, compile=False, chunk=64).run(x0, controls, wind, 6.0, stop)
    assert fast.meta["compiled"] and not slow.meta["compiled"]
    assert fast.status == slow.status
    for name in ("t", "x", "u", "wind", "air"):
        a, b = getattr(fast, name), getattr(slow, name)
        assert_allclose(a, b, rtol=1e-12, atol=1e-12, err_msg=f"compiled vs VM: {name}")


@pytest.mark.cc
def test_compiled_batch_equals_virtual_machine(rigid6: ParafoilModel) -> None:
    if not _compiles():
        pytest.skip("no C compiler")
    rng = np.random.default_rng(7)
    x0 = np.tile(release_state(300.0), (5, 1))
    x0[:, 6] += rng.uniform(-1.0, 1.0, 5)
    u = np.column_stack([rng.uniform(0.0, 1.0, 5), rng.uniform(-1.0, 1.0, 5)])
    fast = simulate_batch(rigid6, x0, u, (1.0, 0.0, 0.0), 1.0, compile=True, threads=2)
    slow = simulate_batch(rigid6, x0, u, (1.0, 0.0, 0.0), 1.0, compile=False, threads=1)
    assert_allclose(fast, slow, rtol=1e-12, atol=1e-12, err_msg="batch compiled vs VM")


@pytest.mark.cc
@pytest.mark.slow
def test_second_process_uses_the_disk_cache(tmp_path: Path) -> None:
    if not _compiles():
        pytest.skip("no C compiler")
    script = textwrap.dedent("""
        import time
        from mpc_parafoil import build_model, load_vehicle
        from mpc_parafoil.simulation.simulate import Simulator
        model = build_model(load_vehicle("warg-2006"), "rigid6")
        t0 = time.perf_counter()
        sim = Simulator(model, 0.01, compile=True)
        print(sim.compiled_ok, time.perf_counter() - t0)
    """)
    env = {**os.environ, "MPC_PARAFOIL_CACHE": str(tmp_path)}

    def build() -> tuple[str, float]:
        out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                             text=True, check=True, timeout=600).stdout.split()
        return out[0], float(out[1])

    ok, _ = build()
    files = sorted(p.name for p in tmp_path.iterdir())
    assert ok == "True"
    assert len([f for f in files if f.endswith(".so")]) == 3, files
    ok2, seconds = build()
    assert ok2 == "True"
    assert sorted(p.name for p in tmp_path.iterdir()) == files, "second construction recompiled"
    assert seconds < 1.0, f"cached Simulator(compile=True) took {seconds:.2f} s"
