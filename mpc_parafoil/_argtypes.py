"""Private: argparse ``type`` converters and constants shared by the command-line modules.

Light on purpose (standard library only): the parser is built from it before any command
runs, so ``--help``, ``--version`` and refused arguments need no numerical import.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

__all__ = ["EXIT_BROKEN_PIPE", "EXIT_ERROR", "EXIT_OK", "PROG", "SEED_VEHICLE", "count"]

PROG = "mpc-parafoil"
EXIT_OK = 0
EXIT_ERROR = 2
EXIT_BROKEN_PIPE = 1

SEED_VEHICLE = "seed-2006-verbatim"
"""Vehicle flown by ``seed6`` in ``simulate --compare``."""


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
