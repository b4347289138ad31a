"""Step time of two built NMPC libraries on the same rows, interleaved in one run.

For a change of the generated C (e.g. of the condensing): build the library of one commit and
of the other (``mpc-parafoil codegen nmpc --out DIR --build``), then::

    python bench/codegen_ab.py --a DIR_A --b DIR_B            # 200 seeded rows, 9 rounds
    python bench/codegen_ab.py --a DIR_A --b DIR_B --rounds 5 --out result.json

Both libraries run the same seeded closed-loop rows (:func:`mpc_parafoil.codegen.nmpc.sample_rows`
of the current default controller) through their ``timing`` driver, alternately A, B, A, B, ...
(so drifts of the machine's load hit both alike); each round times the whole sequence three
times. The JSON has each library's median over rounds of the per-round median (and p99) step
time, wall and thread CPU, with ``ratio_b_over_a`` of the medians, and the static RAM and code
size of each (:func:`mpc_parafoil.codegen.common.sizes`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np
from machine import describe, emit, load_average  # bench/machine.py

from mpc_parafoil.codegen import common
from mpc_parafoil.codegen import nmpc as gen_n
from mpc_parafoil.control.nmpc import NonlinearMPC
from mpc_parafoil.model import build_model
from mpc_parafoil.model.vehicle import load_vehicle


def run(a: Path, b: Path, rounds: int, steps: int) -> dict[str, Any]:
    """Interleaved timing of the libraries in ``a`` and ``b`` (see the module docstring)."""
    libs = {"a": common.GeneratedLibrary.load(a), "b": common.GeneratedLibrary.load(b)}
    mpc = NonlinearMPC(build_model(load_vehicle("warg-2006"), "rigid6"))
    rows = gen_n.sample_rows(mpc, steps, seed=0)
    keys = ("median_us", "p99_us", "cpu_median_us", "cpu_p99_us")
    got: dict[str, dict[str, list[float]]] = {k: {m: [] for m in keys} for k in libs}
    for _ in range(rounds):
        for name, lib in libs.items():
            t = common.run_timing(lib, rows, 3)
            for m in keys:
                got[name][m].append(float(t[m]))
    out: dict[str, Any] = {"machine": describe(), "load_average": load_average(),
                           "rounds": rounds, "steps": steps}
    for name, lib in libs.items():
        out[name] = {"folder": str(lib.folder), **common.sizes(lib),
                     **{f"step_{m}": float(np.median(v)) for m, v in got[name].items()}}
    out["ratio_b_over_a"] = out["b"]["step_median_us"] / out["a"]["step_median_us"]
    out["ratio_b_over_a_cpu"] = out["b"]["step_cpu_median_us"] / out["a"]["step_cpu_median_us"]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--a", type=Path, required=True, help="folder of the first library")
    parser.add_argument("--b", type=Path, required=True, help="folder of the second library")
    parser.add_argument("--rounds", type=int, default=9, help="alternations (default 9)")
    parser.add_argument("--steps", type=int, default=200, help="rows (default 200)")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    args = parser.parse_args(argv)
    emit(run(args.a, args.b, args.rounds, args.steps), args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
