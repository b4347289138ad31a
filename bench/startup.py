"""Start-up time of the command line: ``--help``, ``--version`` and a refused argument.

Run from the repository root::

    python bench/startup.py              # 7 repeats, prints one JSON object
    python bench/startup.py --repeats 3

Each case runs ``python -m mpc_parafoil ARGS`` in a fresh interpreter (the wall time a user waits,
interpreter start included); the cases are interleaved and the median over the repeats reported.
``python -c pass`` is the floor of any Python command on the machine, and ``import_numerical``
(``import casadi, scipy.stats, matplotlib.pyplot``) what the parser used to import before reading
its arguments. The budget of the issue is 0.5 s per case.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

from machine import describe, emit, load_average  # bench/machine.py

CASES: dict[str, list[str]] = {
    "python_floor": ["-c", "pass"],
    "help": ["-m", "mpc_parafoil", "--help"],
    "version": ["-m", "mpc_parafoil", "--version"],
    "drop_help": ["-m", "mpc_parafoil", "drop", "--help"],
    "refused_argument": ["-m", "mpc_parafoil", "drop", "--wind-speed", "-1"],
    "import_numerical": ["-c", "import casadi, scipy.stats, matplotlib.pyplot"],
}
BUDGET_S = 0.5


def _once(args: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, *args], capture_output=True, check=False)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--out", type=Path, default=None)
    opts = parser.parse_args()
    times: dict[str, list[float]] = {name: [] for name in CASES}
    for _ in range(opts.repeats):
        for name, args in CASES.items():
            times[name].append(_once(args))
    median = {name: statistics.median(t) for name, t in times.items()}
    emit({
        "benchmark": "startup",
        "machine": describe(),
        "load_average": load_average(),
        "repeats": opts.repeats,
        "median_seconds": {k: round(v, 4) for k, v in median.items()},
        "min_seconds": {k: round(min(t), 4) for k, t in times.items()},
        "budget_seconds": BUDGET_S,
        "within_budget": all(median[k] <= BUDGET_S for k in CASES
                             if k not in ("python_floor", "import_numerical")),
    }, opts.out)


if __name__ == "__main__":
    main()
