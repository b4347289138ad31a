"""Private: argparse ``type`` converters shared by the command-line modules."""

from __future__ import annotations

import argparse
from collections.abc import Callable

__all__ = ["count"]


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
