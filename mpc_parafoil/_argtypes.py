"""Private: the argparse pieces shared by the command-line modules (``cli``, the ``study`` and
``codegen`` commands): the one-line :class:`Parser` and its :class:`UsageError`, :func:`fail`,
``type`` converters and constants.

Light on purpose (standard library only): the parser is built from it before any command
runs, so ``--help``, ``--version`` and refused arguments need no numerical import.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable
from typing import NoReturn

__all__ = ["EXIT_BROKEN_PIPE", "EXIT_ERROR", "EXIT_OK", "PROG", "SEED_VEHICLE", "Parser",
           "UsageError", "count", "fail", "with_remedy"]

PROG = "mpc-parafoil"
EXIT_OK = 0
EXIT_ERROR = 2
EXIT_BROKEN_PIPE = 1

SEED_VEHICLE = "seed-2006-verbatim"
"""Vehicle flown by ``seed6`` in ``simulate --compare``."""


class UsageError(Exception):
    """Raised by :class:`Parser` instead of exiting, so that the command returns the code."""


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line and do not exit the interpreter."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see '{self.prog} --help')")


def fail(message: str) -> int:
    """Print ``mpc-parafoil: error: <message>`` (one line) on standard error; returns 2."""
    print(f"{PROG}: error: {' '.join(message.split())}", file=sys.stderr)
    return EXIT_ERROR


def count(what: str, low: int) -> Callable[[str], int]:
    """An argparse ``type`` accepting an integer of at least ``low``; ``what`` names it in the
    messages (``expected an integer (what), got 'x'``, ``expected what >= low, got v``)."""

    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected an integer ({what}), got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected {what} >= {low}, got {value}")
        return value

    convert.__name__ = what  # argparse names the type in some messages
    return convert


# which options decide the outcome of each kind of refusal, per command
_REMEDIES: dict[str, dict[str, str]] = {
    "VehicleError": {"": "--vehicle (a name from 'mpc-parafoil vehicles' or a valid vehicle "
                         "file)"},
    "TrimError": {"polar": "--turn-brake, --formulation or --vehicle",
                  "": "--brake, --aileron, --formulation or --vehicle"},
    "SimulationError": {"simulate": "--u0, --w0, --altitude, --duration, --dt or the wind "
                                    "options", "": "--vehicle or the scenario options"},
    "WindError": {"": "--wind-speed, --wind-from, --shear or --turbulence"},
    "SensorError": {"": "--sensors"},
    "CodegenError": {"": "--settings, --out or --vehicle"},
    "OSError": {"": "--out (a folder you can write)"},
}
_NAMES_AN_OPTION = re.compile(r"(^|[\s(])--[a-z]")


def with_remedy(message: str, exc: BaseException, command: str | None) -> str:
    """``message`` with the options to change appended, ``"...; change --vehicle (...)"``, when it
    names no command-line option itself (library messages name the field, not the option).

    Parameters
    ----------
    message : str
        The refusal, one line.
    exc : BaseException
        What was raised (its class picks the options).
    command : str, optional
        The subcommand (``simulate``, ``polar``, ...), for options that differ between them.
    """
    if _NAMES_AN_OPTION.search(message):
        return message
    for cls in type(exc).__mro__:
        table = _REMEDIES.get(cls.__name__)
        if table is not None:
            return f"{message}; change {table.get(command or '', table[''])}"
    return message
