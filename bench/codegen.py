"""Generated C controllers against Python, and the NMPC's QP solver choice (DAQP, OSQP, qrqp).

Run from the repository root::

    python bench/codegen.py                    # both checks and the QP comparison, JSON
    python bench/codegen.py --quick            # 40 rows, no valgrind, QPs of 10 steps
    python bench/codegen.py --out result.json

For each controller the library is generated into a temporary folder, built (``-O2``) and run
through :func:`mpc_parafoil.codegen.lmpc.check` / :func:`mpc_parafoil.codegen.nmpc.check`
(seeded closed-loop rows; C against the Python twin and the default Python controller; step
times; sizes; allocations; valgrind): the linear MPC, the NMPC with its default condensed QP on
DAQP (``nmpc``) and the NMPC with the sparse QP on OSQP (``nmpc_osqp``), one after the other in
the same run. The QP comparison records the QPs of the OSQP NMPC twin's
consecutive closed-loop steps and solves each, warm-started from the previous one, with OSQP
(the twin's settings) and with CasADi's ``qrqp``; it reports the median time per QP, the
failures and the largest difference of ``qrqp``'s solution from OSQP's. ``docs/codegen.md``
explains the numbers.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from machine import describe, emit, load_average  # bench/machine.py

from mpc_parafoil.codegen import common
from mpc_parafoil.codegen import lmpc as gen_l
from mpc_parafoil.codegen import nmpc as gen_n
from mpc_parafoil.control.lmpc import LinearMPC
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.model import build_model
from mpc_parafoil.model.vehicle import load_vehicle


def qp_comparison(mpc: NonlinearMPC, n: int) -> dict[str, Any]:
    """OSQP (twin settings) against ``qrqp`` on the QPs of ``n`` consecutive closed-loop NMPC
    steps (the first one, a cold start, iterates SQP and contributes several QPs); ``mpc`` has
    the sparse QP (``qp_solver="osqp"``)."""
    rows = gen_n.sample_rows(mpc, n, seed=0)
    twin = gen_n.python_twin(mpc.model, mpc.settings)
    qps: list[dict[str, Any]] = []
    osqp_t: list[float] = []
    update, solve = twin._qp.update, twin._qp.solve

    def record(**kw: Any) -> Any:
        qps.append({k: np.array(v) for k, v in kw.items()})
        return update(**kw)

    def timed(**kw: Any) -> Any:
        t0 = time.perf_counter()
        res = solve(**kw)
        osqp_t.append(time.perf_counter() - t0)
        qps[-1]["x"] = np.array(res.x)
        return res

    twin._qp.update, twin._qp.solve = record, timed
    gen_n.python_steps(twin, rows)
    P_sp, A_sp = mpc._P_sp, mpc._A_sp
    H_sp = (ca.DM(P_sp, 1) + ca.DM(P_sp, 1).T).sparsity()
    qrqp = ca.conic("qp", "qrqp", {"h": H_sp, "a": A_sp},
                    {"print_iter": False, "print_header": False, "max_iter": 1000,
                     "error_on_fail": False})
    times, fails, errs, iters = [], 0, [], []
    lam: dict[str, Any] = {}
    for d in qps:
        P = ca.DM(P_sp, d["Px"])
        H = P + P.T - ca.diag(ca.diag(P))
        t0 = time.perf_counter()
        sol = qrqp(h=H, g=d["q"], a=ca.DM(A_sp, d["Ax"]), lba=np.maximum(d["l"], -1e20),
                   uba=np.minimum(d["u"], 1e20), **lam)
        times.append(time.perf_counter() - t0)
        stats = qrqp.stats()
        fails += int(not stats.get("success", False))
        iters.append(int(stats.get("iter_count", -1)))
        errs.append(float(np.max(np.abs(np.asarray(sol["x"]).ravel() - d["x"]))))
        lam = {"lam_x0": sol["lam_x"], "lam_a0": sol["lam_a"]}
    daqp_t, daqp_fail = daqp_times(mpc, rows)
    return {"qps": len(qps), "osqp_ms_median": 1e3 * float(np.median(osqp_t)),
            "daqp_condensed_qps": len(daqp_t), "daqp_condensed_failures": daqp_fail,
            "daqp_condensed_ms_median": 1e3 * float(np.median(daqp_t)),
            "daqp_condensed_ms_p90": 1e3 * float(np.percentile(daqp_t, 90)),
            "osqp_ms_p90": 1e3 * float(np.percentile(osqp_t, 90)),
            "qrqp_ms_median": 1e3 * float(np.median(times)),
            "qrqp_ms_p90": 1e3 * float(np.percentile(times, 90)), "qrqp_failures": fails,
            "qrqp_iterations_median": float(np.median(iters)),
            "qrqp_max_abs_diff_to_osqp": max(errs)}


def daqp_times(mpc: NonlinearMPC, rows: np.ndarray) -> tuple[list[float], int]:
    """Wall times of the condensed QP solves (``CondensedQP.solve``: DAQP update and solve,
    expansion, dual residual) of the default controller flying ``rows``, and its failures."""
    dm = NonlinearMPC(mpc.model, replace(mpc.settings, qp_solver="daqp"))
    cqp = dm._cqp
    assert cqp is not None
    times: list[float] = []
    fails = 0
    solve = cqp.solve

    def timed(outs: Any) -> Any:
        nonlocal fails
        t0 = time.perf_counter()
        res = solve(outs)
        times.append(time.perf_counter() - t0)
        fails += int(res.d is None)
        return res

    cqp.solve = timed  # type: ignore[method-assign]
    gen_n.python_steps(dm, rows)
    return times, fails


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; prints (and optionally writes) one JSON object."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="40 rows, no valgrind, QPs of 10 steps (default 200 rows, 60 steps)")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    args = parser.parse_args(argv)
    steps, qps = (40, 10) if args.quick else (200, 60)
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    result: dict[str, Any] = {"benchmark": "mpc_parafoil generated C controllers",
                              "date_utc": datetime.now(UTC).isoformat(timespec="seconds"),
                              "machine": describe(("numpy", "scipy", "casadi", "osqp", "daqp")),
                              "load_average_start": load_average(),
                              "command": " ".join(["python", "bench/codegen.py",
                                                   *(argv or sys.argv[1:])])}
    with tempfile.TemporaryDirectory() as tmp:
        lm = LinearMPC(model)
        lib = gen_l.generate(lm, Path(tmp) / "lmpc", "warg-2006")
        common.build(lib)
        result["lmpc"] = gen_l.check(lib, lm, steps, valgrind=not args.quick)
        for key, qp_solver in (("nmpc", "daqp"), ("nmpc_osqp", "osqp")):
            nm = NonlinearMPC(model, NMPCSettings(qp_solver=qp_solver))
            lib = gen_n.generate(nm, Path(tmp) / key, "warg-2006")
            common.build(lib)
            result[key] = gen_n.check(lib, nm, steps, valgrind=not args.quick)
        result["nmpc_qp_solver"] = qp_comparison(nm, qps)
    result["load_average_end"] = load_average()
    emit(result, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
