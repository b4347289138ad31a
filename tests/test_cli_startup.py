"""The command line's start-up: the parser is built, and ``--help``, ``--version`` and refused
arguments answered, without the numerical stack (CasADi, SciPy, Matplotlib, OSQP).

A property of the imports rather than a timing: each of those packages costs 0.1-0.6 s to import
and none of them is needed before a command runs (``bench/startup.py`` measures the times).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from mpc_parafoil.cli import parser as cli
from mpc_parafoil.model import FORMULATIONS

HEAVY = ("casadi", "scipy", "matplotlib", "osqp")

_PROBE = """
import sys
from mpc_parafoil.cli.parser import main
code = main(sys.argv[1:])
heavy = sorted({m.split('.')[0] for m in sys.modules} & set(HEAVY))
sys.stdout.flush()
print("\\nLOADED=" + __import__("json").dumps({"code": code, "heavy": heavy}), file=sys.stderr)
""".replace("HEAVY", repr(HEAVY))


@pytest.mark.parametrize(
    "argv",
    [["--help"], ["--version"], ["drop", "--release-height", "-3"], ["codegen", "xmpc"]],
    ids=["help", "version", "bad-number", "bad-choice"],
)
def test_parsing_imports_no_numerical_package(argv: list[str]) -> None:
    run = subprocess.run([sys.executable, "-c", _PROBE, *argv], capture_output=True,
                         text=True, timeout=60, check=False)
    marker = run.stderr.rpartition("LOADED=")[2]
    loaded = json.loads(marker)
    assert loaded["code"] in (0, 2), run.stderr
    assert loaded["heavy"] == [], f"{argv}: imported {loaded['heavy']} before any command ran"


def test_importtime_of_help_lists_no_numerical_package() -> None:
    """``python -X importtime -m mpc_parafoil --help``: the import log names none of them."""
    run = subprocess.run([sys.executable, "-X", "importtime", "-m", "mpc_parafoil", "--help"],
                         capture_output=True, text=True, timeout=60, check=True)
    modules = {line.rpartition("|")[2].strip().split(".")[0]
               for line in run.stderr.splitlines() if line.startswith("import time:")}
    assert "mpc_parafoil" in modules  # the log is the one expected
    assert not modules & set(HEAVY), sorted(modules & set(HEAVY))


def test_parser_formulations_are_the_models() -> None:
    """The parser spells the formulations itself (to stay free of CasADi): the same tuple."""
    assert cli.FORMULATIONS == FORMULATIONS


def test_package_names_resolve_to_functions_not_submodules() -> None:
    """``simulate``, ``trim`` and ``linearize`` are also the names of their modules (in the
    simulation and analysis layers): after importing those the package still gives the
    functions."""
    import mpc_parafoil
    import mpc_parafoil.analysis.linearize
    import mpc_parafoil.analysis.trim
    import mpc_parafoil.simulation.simulate

    homes = {"simulate": "simulation", "trim": "analysis", "linearize": "analysis"}
    for name, layer in homes.items():
        assert callable(getattr(mpc_parafoil, name)), name
        assert getattr(mpc_parafoil, name).__module__ == f"mpc_parafoil.{layer}.{name}"
    for name in mpc_parafoil.__all__:
        assert getattr(mpc_parafoil, name) is not None, name
