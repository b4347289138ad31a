"""The NMPC's cold start at release: its time and its distance to the optimum, by budget.

Run from the repository root::

    python bench/nmpc_cold_start.py                    # seeds 8-15, light turbulence
    python bench/nmpc_cold_start.py --seeds 8 10 --repeats 3 --out result.json

The first NMPC step of the default drop (``DropScenario(seed=k, turbulence=...)``, the NMPC of
``NMPCSettings()``), the cold start at release, is recorded for each seed and replayed on a
frozen problem by the RTI with the cold-start budgets ``cold_iterations`` of ``--budgets``
(``gn_cold<k>``, ``cold_steps = 1``; 0: to convergence within ``max_iter = 50``, the earlier
default) on the Gauss-Newton Hessian, by the default (``NMPCSettings()``: its ``cold_steps``
boosted calls included in the RTI calls after the cold start) and by the exact-Hessian RTI
(``hessian="exact"``, not in the generated C) with ``--exact-budgets``. Per seed and method:
the cold start's iterations and wall time (median of ``--repeats`` runs, the methods
interleaved, and its ratio to the unbounded cold start's in the same run), and
``|u - u*|_inf`` of the first input (and of the plan) against the exact-Hessian SQP's optimum
after the cold start and after ``--rti`` more RTI calls on the frozen problem. Times depend
on the machine (and its load: ``load_average``); iterations and errors do not.
"""

from __future__ import annotations

import argparse
import sys
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
from machine import describe, emit, load_average  # bench/machine.py

from mpc_parafoil import build_model, load_vehicle
from mpc_parafoil.control.nmpc import NMPCSettings, NonlinearMPC
from mpc_parafoil.flight.drop import DropScenario, run_drop


class _Recorded(Exception):
    """Raised by the recording ``solve`` to stop the drop after its first NMPC step."""


def release_problem(seed: int, turbulence: str, model: Any) -> tuple[tuple[Any, ...],
                                                                     dict[str, Any]]:
    """``(args, kwargs)`` of the first :meth:`NonlinearMPC.solve` of the seeded drop."""
    original = NonlinearMPC.solve

    def record(self: NonlinearMPC, *args: Any, **kwargs: Any) -> Any:
        raise _Recorded(args, kwargs)

    NonlinearMPC.solve = record  # type: ignore[method-assign]
    try:
        run_drop(DropScenario(seed=seed, turbulence=turbulence), "nmpc", model=model)
    except _Recorded as rec:
        args, kwargs = rec.args
        return tuple(np.array(a, dtype=float) for a in args), dict(kwargs)
    finally:
        NonlinearMPC.solve = original  # type: ignore[method-assign]
    raise RuntimeError(f"seed {seed}: the drop made no NMPC step")


def _cold(mpc: NonlinearMPC, args: tuple[Any, ...], kwargs: dict[str, Any]) -> tuple[Any, float]:
    mpc.reset()
    t0 = time.perf_counter()
    r = mpc.solve(*args, **kwargs)
    return r, time.perf_counter() - t0


def run(seeds: list[int], turbulence: str, budgets: list[int], exact_budgets: list[int],
        repeats: int, rti: int) -> dict[str, Any]:
    model = build_model(load_vehicle("warg-2006"), "rigid6")
    methods = {f"gn_cold{k}": NonlinearMPC(model, NMPCSettings(cold_iterations=k,
                                                                cold_steps=1))
               for k in budgets}
    methods["default"] = NonlinearMPC(model, NMPCSettings())
    methods |= {f"exact_cold{k}": NonlinearMPC(model, NMPCSettings(
        cold_iterations=k, cold_steps=1, hessian="exact")) for k in exact_budgets}
    sqp = NonlinearMPC(model, NMPCSettings(solver="sqp", max_iter=100))
    rows = []
    for seed in seeds:
        args, kwargs = release_problem(seed, turbulence, model)
        sqp.reset()
        opt = sqp.solve(*args, **kwargs)
        times: dict[str, list[float]] = {name: [] for name in methods}
        names = list(methods)
        for rep in range(repeats):  # interleaved, the order rotated
            for name in names[rep % len(names):] + names[:rep % len(names)]:
                times[name].append(_cold(methods[name], args, kwargs)[1])
        row: dict[str, Any] = {"seed": seed, "sqp_iterations": opt.iterations,
                               "sqp_status": opt.status.value}
        ref = float(np.median(times["gn_cold0"])) if "gn_cold0" in times else float("nan")
        for name, mpc in methods.items():
            r, _ = _cold(mpc, args, kwargs)
            err0 = float(np.max(np.abs(r.u - opt.u)))
            plan0 = float(np.max(np.abs(r.plan - opt.plan)))
            for _ in range(rti):
                rr = mpc.solve(*args, **kwargs, shift=False)
            med = float(np.median(times[name]))
            row[name] = {"iterations": r.iterations, "status": r.status.value,
                         "cold_ms": round(1e3 * med, 2), "ratio_to_gn_cold0": round(med / ref, 3),
                         "u_err": float(f"{err0:.3g}"), "plan_err": float(f"{plan0:.3g}"),
                         f"u_err_after_{rti}_rti": float(f"{np.max(np.abs(rr.u - opt.u)):.3g}"),
                         f"plan_err_after_{rti}_rti":
                             float(f"{np.max(np.abs(rr.plan - opt.plan)):.3g}")}
        rows.append(row)
        print(f"seed {seed} done", file=sys.stderr)
    slowest = {name: max(r[name]["cold_ms"] for r in rows) for name in methods}
    return {"seeds": seeds, "turbulence": turbulence, "repeats": repeats, "rti_calls": rti,
            "slowest_cold_ms": slowest, "rows": rows}


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs=2, default=[8, 16], metavar=("FIRST", "END"))
    ap.add_argument("--turbulence", default="light", choices=("none", "light", "moderate"))
    ap.add_argument("--budgets", type=int, nargs="+", default=[0, 1, 2, 3, 5])
    ap.add_argument("--exact-budgets", type=int, nargs="*", default=[4])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rti", type=int, default=4)
    ap.add_argument("--out", type=Path)
    a = ap.parse_args(argv)
    if 0 not in a.budgets:
        a.budgets = [0, *a.budgets]
    load0 = load_average()
    result = {"benchmark": "nmpc_cold_start", "date": datetime.now(UTC).isoformat(),
              "machine": describe(), "load_average_start": load0,
              **run(list(range(*a.seeds)), a.turbulence, a.budgets, a.exact_budgets,
                    a.repeats, a.rti),
              "load_average_end": load_average()}
    emit(result, a.out)


if __name__ == "__main__":
    main(sys.argv[1:])
