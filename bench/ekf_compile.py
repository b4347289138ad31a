"""Compile time and call time of the EKF's prediction step (``navigation._filter_functions``).

Run from the repository root::

    python bench/ekf_compile.py              # the shipped prediction at -O0, -O1, -O2
    python bench/ekf_compile.py --before     # also the former monolithic step at -O2 (minutes)

Each case generates the C source of ``ekf_predict`` (``s[17], u[2] -> s_next, F``, one 0.05 s
filter step of ``warg-2006-seed-inertia`` / ``rigid6`` in 5 RK4 sub-steps), compiles it with
``cc FLAGS -shared -fPIC`` in a temporary folder (no cache) and times 2,000 calls through
``casadi.external``. ``max_abs_diff`` compares ``F`` with the monolithic step's Jacobian
through CasADi's virtual machine at a glide state (the same derivative, so equal to rounding).
The shipped case is ``split`` at ``navigation.EKF_FLAGS``.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from machine import describe, emit, load_average  # bench/machine.py

from mpc_parafoil import build_model, load_vehicle, trim
from mpc_parafoil import navigation as nav
from mpc_parafoil.jit import CompileError, find_compiler
from mpc_parafoil.model.integrators import rk4_step

CALLS = 2000


def _monolithic(model: Any, config: nav.NavConfig) -> ca.Function:
    """The former prediction: the whole step differentiated at once (one SX Function)."""
    s = ca.SX.sym("s", nav.NS)
    u = ca.SX.sym("u", model.nu)
    wind = ca.vertcat(s[12], s[13], 0)
    substeps = max(1, math.ceil(config.dt / config.max_substep - 1e-9))
    x_next = rk4_step(model, substeps=substeps)(s[:12], u, wind, config.dt)
    s_next = ca.vertcat(x_next, s[12:])
    return ca.Function("ekf_predict", [s, u], [s_next, ca.jacobian(s_next, s)],
                       ["s", "u"], ["s_next", "F"])


def _case(f: ca.Function, flags: list[str], s0: np.ndarray, u0: np.ndarray,
          f_ref: np.ndarray) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator("ekf_predict.c", {"with_header": False})
        gen.add(f)
        gen.generate(tmp + os.sep)
        src = Path(tmp) / "ekf_predict.c"
        lib = Path(tmp) / "ekf_predict.so"
        start = time.perf_counter()
        subprocess.run([find_compiler(), *flags, "-shared", "-fPIC", str(src), "-o", str(lib),
                        "-lm"], check=True)
        compile_s = time.perf_counter() - start
        ext = ca.external("ekf_predict", str(lib))
        jac = np.asarray(ext(s0, u0)[1])
        start = time.perf_counter()
        for _ in range(CALLS):
            ext(s0, u0)
        call_us = (time.perf_counter() - start) / CALLS * 1e6
        return {"flags": " ".join(flags), "source_bytes": src.stat().st_size,
                "compile_seconds": round(compile_s, 2), "call_microseconds": round(call_us, 1),
                "max_abs_diff": float(np.max(np.abs(jac - f_ref)))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", action="store_true",
                        help="also compile the former monolithic step at -O2 (minutes)")
    parser.add_argument("--out", type=Path, default=None)
    opts = parser.parse_args()
    model = build_model(load_vehicle("warg-2006-seed-inertia"), "rigid6")
    config = nav.NavConfig()
    tp = trim(model, delta_s=0.2)
    s0 = np.concatenate([np.asarray(tp.x, dtype=float), [1.0, -2.0], np.zeros(3)])
    s0[2] = 100.0
    u0 = np.array([0.2, 0.1])
    mono = _monolithic(model, config)
    f_ref = np.asarray(mono(s0, u0)[1])
    original = nav.compiled

    def keep(f: ca.Function, *args: Any, **kwargs: Any) -> ca.Function:
        raise CompileError("bench: keep the symbolic Function")

    nav.compiled = keep  # type: ignore[assignment]
    try:
        split, _ = nav._filter_functions(model, config)
    finally:
        nav.compiled = original
    cases: dict[str, Any] = {}
    for level in ("-O0", "-O1", "-O2"):
        cases[f"split{level}"] = _case(split, [level], s0, u0, f_ref)
    if opts.before:
        cases["monolithic-O2"] = _case(mono, ["-O2"], s0, u0, f_ref)
    emit({"benchmark": "ekf_compile", "machine": describe(), "load_average": load_average(),
          "shipped": f"split{' '.join(nav.EKF_FLAGS)}", "cases": cases}, opts.out)


if __name__ == "__main__":
    main()
