"""The package's one JSON helper: strict JSON (no NaN or infinity) of results and reports.

Standard library only, so that the command-line modules can use it before any numerical
import.
"""

from __future__ import annotations

import json
import math
from typing import Any

__all__ = ["jsonable", "print_json", "to_json"]


def jsonable(value: Any) -> Any:
    """Replace non-finite floats by ``None`` (strict JSON), recursively; keys become strings.

    Parameters
    ----------
    value : object
        Floats, dicts, lists, tuples and anything else (kept).

    Returns
    -------
    object
    """
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    return value


def to_json(value: Any, indent: int = 2) -> str:
    """``value`` as strict JSON text (:func:`jsonable` first).

    Parameters
    ----------
    value : object
        What to write.
    indent : int
        Indentation of the text.
    """
    return json.dumps(jsonable(value), indent=indent, allow_nan=False)


def print_json(value: Any) -> None:
    """Print ``value`` as strict, indented JSON on standard output.

    Parameters
    ----------
    value : object
        What to print.
    """
    print(to_json(value))
