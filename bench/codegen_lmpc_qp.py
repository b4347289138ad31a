"""The linear MPC's generated C on its two QP solvers, side by side in one run: OSQP, DAQP.

Run from the repository root::

    python bench/codegen_lmpc_qp.py                # the drop's and the codegen default settings
    python bench/codegen_lmpc_qp.py --rounds 5 --out result.json

For the linear MPC as flown in the drop (``DropScenario().lmpc``: dt = 0.25 s, N = 20) and the
codegen default (dt = 1 s, N = 10), both libraries are generated into a temporary folder and
built (``-O2``): embedded OSQP on the condensed QP (:mod:`mpc_parafoil.codegen.lmpc`) and DAQP
on the same QP (:mod:`mpc_parafoil.codegen.lmpc_daqp`). Each runs the same 200 seeded rows
(:func:`~mpc_parafoil.codegen.lmpc.sample_rows`) through its check (C against its twin and
against :class:`LinearMPC`, no valgrind) and then through its ``timing`` driver, alternately
OSQP, DAQP, OSQP, ... for ``--rounds`` rounds of 10 runs of the sequence. The JSON has, per
settings and solver, the median over rounds of the median and p99 step time (wall and thread
CPU, us), the parity figures, the sizes, and ``ratio_daqp_over_osqp`` of the medians.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from machine import describe, emit, load_average  # bench/machine.py

from mpc_parafoil.codegen import common
from mpc_parafoil.codegen import lmpc as gen_l
from mpc_parafoil.codegen import lmpc_daqp as gen_d
from mpc_parafoil.control.lmpc import LinearMPC, LinearMPCSettings
from mpc_parafoil.flight.drop import DropScenario
from mpc_parafoil.model import build_model
from mpc_parafoil.model.vehicle import load_vehicle

KEYS = ("median_us", "p99_us", "cpu_median_us", "cpu_p99_us")
REPORTED = ("max_abs_diff", "max_abs_diff_controller", "iterations_match", "c_iterations_mean",
            "code_bytes", "static_ram_bytes")


def compare(settings: LinearMPCSettings, rounds: int, tmp: Path) -> dict[str, Any]:
    """Both libraries of ``settings``: checks, then interleaved timing (module docstring)."""
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    libs, out = {}, {}
    for name, gen in (("osqp", gen_l), ("daqp", gen_d)):
        mpc = LinearMPC(model, settings)
        lib = gen.generate(mpc, tmp / name, "warg-2006")
        common.build(lib)
        report = gen.check(lib, mpc, n=200, seed=0, repeats=1, valgrind=False)
        libs[name] = lib
        out[name] = {k: report[k] for k in REPORTED}
    rows = gen_l.sample_rows(LinearMPC(model, settings), 200, 0)
    times: dict[str, dict[str, list[float]]] = {n: {k: [] for k in KEYS} for n in libs}
    for _ in range(rounds):
        for name, lib in libs.items():
            t = common.run_timing(lib, rows, 10)
            for k in KEYS:
                times[name][k].append(float(t[k]))
    for name in libs:
        out[name].update({f"step_{k}": float(np.median(v)) for k, v in times[name].items()})
    out["ratio_daqp_over_osqp"] = out["daqp"]["step_median_us"] / out["osqp"]["step_median_us"]
    out["settings"] = {"dt": settings.dt, "horizon": settings.horizon}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--rounds", type=int, default=9, help="alternations (default 9)")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    args = parser.parse_args(argv)
    result: dict[str, Any] = {"machine": describe(), "load_average_start": load_average()}
    with tempfile.TemporaryDirectory() as tmp:
        for label, s in (("drop", DropScenario().lmpc), ("default", LinearMPCSettings())):
            result[label] = compare(s, args.rounds, Path(tmp) / label)
    result["load_average_end"] = load_average()
    emit(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
