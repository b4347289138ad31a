"""Monte Carlo studies: TOML study definitions, a seeded and resumable drop runner, executors
(process pool, Dask), statistics, reports and figures.

The typical use is the command line (``mpc-parafoil study run studies/crosswind.toml --out
DIR``); from Python::

    from mpc_parafoil.montecarlo import load_study, run_study
    result = run_study(load_study("studies/crosswind.toml").with_n(2), "results/crosswind")
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mpc_parafoil._lazy import exports

if TYPE_CHECKING:
    from mpc_parafoil.montecarlo.runner import StudyResult, run_study
    from mpc_parafoil.montecarlo.schema import Study, load_study

__all__ = ["Study", "StudyResult", "load_study", "run_study"]

__getattr__ = exports(__name__, {
    "StudyResult": "mpc_parafoil.montecarlo.runner",
    "run_study": "mpc_parafoil.montecarlo.runner",
    "Study": "mpc_parafoil.montecarlo.schema",
    "load_study": "mpc_parafoil.montecarlo.schema",
})
