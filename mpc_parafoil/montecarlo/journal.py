"""Drop-by-drop results on disk: an append-only journal and the deterministic ``drops.csv``.

Every finished drop is appended to ``journal.jsonl`` as one JSON line, flushed and ``fsync``-ed
before the next is taken, so an interrupted study loses at most the drops in flight. On resume
the journal is read back (a last line cut short by the interruption is dropped and the file
truncated to the last complete line), and only the missing drops are flown. ``drops.csv`` is
written from the journal sorted by drop index with fixed float formatting, so it is
byte-identical whatever the number of workers, the executor or the interruptions.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from mpc_parafoil.errors import StudyError

__all__ = ["FLOAT_FORMAT", "Journal", "format_value", "write_csv"]

FLOAT_FORMAT = ".12g"
"""Format of every float in the CSV files: 12 significant digits (round trip not needed)."""


def _to_json(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return {"float": repr(value)}
    return value


def _from_json(value: Any) -> Any:
    if isinstance(value, dict) and set(value) == {"float"}:
        return float(value["float"])
    return value


class Journal:
    """The append-only record of a study's finished drops.

    Parameters
    ----------
    path : Path
        ``journal.jsonl`` in the output folder; read back if it exists.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: dict[int, dict[str, Any]] = {}
        if path.exists():
            self._read()

    def _read(self) -> None:
        data = self.path.read_bytes()
        good = data.rfind(b"\n") + 1  # a line without its newline was cut short
        for number, line in enumerate(data[:good].splitlines(), start=1):
            if not line.strip():
                continue
            try:
                row = {k: _from_json(v) for k, v in json.loads(line).items()}
            except json.JSONDecodeError as exc:
                raise StudyError(f"{self.path}: line {number}: expected a JSON row, got "
                                 f"{line[:60]!r} ({exc.msg})") from exc
            self.rows[int(row["index"])] = row
        if good < len(data):
            with self.path.open("r+b") as fh:
                fh.truncate(good)

    def append(self, row: dict[str, Any]) -> None:
        """Write one row and make it durable (flush and ``fsync``) before returning."""
        line = json.dumps({k: _to_json(v) for k, v in row.items()}, allow_nan=False)
        with self.path.open("a", encoding="utf-8") as fh:
            fh.write(line + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        self.rows[int(row["index"])] = row

    def sorted_rows(self) -> list[dict[str, Any]]:
        """The rows by drop index."""
        return [self.rows[k] for k in sorted(self.rows)]


def format_value(value: Any) -> str:
    """A CSV cell: floats with :data:`FLOAT_FORMAT` (empty if NaN), bools as ``true/false``.

    Parameters
    ----------
    value : object
        A row's value (``None`` gives an empty cell).

    Returns
    -------
    str
    """
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return ""
        text = format(value, FLOAT_FORMAT)
        return "0" if text == "-0" else text
    return str(value)


def write_csv(path: Path, columns: Sequence[str], rows: Iterable[dict[str, Any]]) -> Path:
    """Write rows as CSV (``\\n`` line ends, minimal quoting) atomically.

    Parameters
    ----------
    path : Path
        Target file; written to a temporary name and renamed.
    columns : sequence of str
        Header and column order; a row's missing keys are empty cells.
    rows : iterable of dict

    Returns
    -------
    Path
    """
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([format_value(row.get(c)) for c in columns])
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", encoding="utf-8", newline="") as fh:
        fh.write(buffer.getvalue())
        fh.flush()
        os.fsync(fh.fileno())
    tmp.replace(path)
    return path
