"""The flight-log format of identification: CSV, SI units, one row per sample.

Columns (header names; order free):

============ ======= ==========================================================================
column       unit    meaning
============ ======= ==========================================================================
``t``        s       time of the sample, strictly increasing
``pN pE pU`` m       GPS position north, east, up (at the time the fix is valid)
``vN vE vU`` m/s     GPS ground velocity north, east, up
``phi theta  rad     AHRS roll, pitch, yaw (``psi`` may be wrapped to [-pi, pi))
psi``
``p q r``    rad/s   IMU body rates
``delta_s    1       brake commands (symmetric in [0, 1], asymmetric in [-1, 1], positive turns
delta_a``            right); required in every row
``airspeed`` m/s     optional: canopy airspeed
============ ======= ==========================================================================

An empty cell is a missing sample (sensors run at their own rates). Rows out of time order,
non-finite numbers, unknown or missing columns and rows of the wrong length are refused with an
:class:`~mpc_parafoil.errors.IdentificationError` naming the line, the row and the column.
Lines starting with ``#`` are comments.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import IdentificationError
from mpc_parafoil.identification.parametric import CHANNELS

__all__ = ["COMMAND_COLUMNS", "MEASURED_COLUMNS", "REQUIRED_COLUMNS", "FlightLogData",
           "read_log", "write_log"]

Array = npt.NDArray[np.float64]
COMMAND_COLUMNS: tuple[str, ...] = ("delta_s", "delta_a")
MEASURED_COLUMNS: tuple[str, ...] = CHANNELS  # the last one, airspeed, is optional
REQUIRED_COLUMNS: tuple[str, ...] = ("t", *CHANNELS[:-1], *COMMAND_COLUMNS)
_ALL_COLUMNS: tuple[str, ...] = (*REQUIRED_COLUMNS, "airspeed")


@dataclass(frozen=True, eq=False)
class FlightLogData:
    """One flight log in memory.

    Attributes
    ----------
    t : (n,) array
        Sample times, s, strictly increasing.
    y : (n, 13) array
        Measured channels in the order of
        :data:`~mpc_parafoil.identification.parametric.CHANNELS`; NaN where missing.
    commands : (n, 2) array
        ``[delta_s, delta_a]`` commanded at each sample (held until the next).
    name : str
        Where it came from (file name or a label).
    """

    t: Array
    y: Array
    commands: Array
    name: str = "log"
    meta: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float).ravel()
        y = np.asarray(self.y, dtype=float)
        c = np.asarray(self.commands, dtype=float)
        if t.size < 2 or y.shape != (t.size, len(CHANNELS)) or c.shape != (t.size, 2):
            raise IdentificationError(
                f"FlightLogData: expected n >= 2 times, y of shape (n, {len(CHANNELS)}) and "
                f"commands (n, 2); got {t.size} times, y {y.shape}, commands {c.shape}")
        bad = np.flatnonzero(~np.isfinite(t))
        if bad.size:
            raise IdentificationError(f"FlightLogData: row {bad[0] + 1}, column 't': expected "
                                      f"a finite time, got {t[bad[0]]}")
        back = np.flatnonzero(np.diff(t) <= 0.0)
        if back.size:
            k = back[0] + 1
            raise IdentificationError(f"FlightLogData: row {k + 1}, column 't': expected a time "
                                      f"after {float(t[k - 1])!r} s, got {float(t[k])!r} s")
        if not np.all(np.isfinite(c)):
            k, j = np.argwhere(~np.isfinite(c))[0]
            raise IdentificationError(f"FlightLogData: row {k + 1}, column "
                                      f"{COMMAND_COLUMNS[j]!r}: expected a finite command")
        if np.any(np.isinf(y)):
            k, j = np.argwhere(np.isinf(y))[0]
            raise IdentificationError(f"FlightLogData: row {k + 1}, column {CHANNELS[j]!r}: "
                                      f"expected a finite number or a missing value, got inf")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "commands", c)

    @property
    def n(self) -> int:
        """Number of rows."""
        return int(self.t.size)

    def channel(self, name: str) -> Array:
        """One measured channel (NaN where missing)."""
        return self.y[:, CHANNELS.index(name)]

    def has(self, name: str) -> bool:
        """True if the channel has at least one sample."""
        return bool(np.any(np.isfinite(self.channel(name))))


def _cell(text: str, line: int, row: int, column: str) -> float:
    where = f"line {line} (row {row}), column {column!r}"
    try:
        value = float(text)
    except ValueError:
        raise IdentificationError(f"{where}: expected a number in SI units, got "
                                  f"{text[:40]!r}") from None
    if not math.isfinite(value):
        raise IdentificationError(f"{where}: expected a finite number, got {text!r}")
    return value


def read_log(path: str | Path) -> FlightLogData:
    """Read and validate a flight log (see the module for the format).

    Parameters
    ----------
    path : str or Path
        CSV file.

    Raises
    ------
    IdentificationError
        Naming the line, row and column of the first problem.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise IdentificationError(f"{p}: expected a readable UTF-8 CSV file, got {exc}") from exc
    lines = [(i + 1, s) for i, s in enumerate(text.splitlines())
             if s.strip() and not s.lstrip().startswith("#")]
    if not lines:
        raise IdentificationError(f"{p.name}: expected a header line, got an empty file")
    reader = csv.reader([s for _, s in lines])
    header = [h.strip() for h in next(reader)]
    unknown = [h for h in header if h not in _ALL_COLUMNS]
    if unknown:
        raise IdentificationError(f"{p.name}: line {lines[0][0]}, column {unknown[0]!r}: expected "
                                  f"one of {', '.join(_ALL_COLUMNS)}")
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing or len(set(header)) != len(header):
        what = f"a column {missing[0]!r}" if missing else "each column once"
        raise IdentificationError(f"{p.name}: line {lines[0][0]}: expected {what} in the header "
                                  f"({', '.join(header)})")
    n = len(lines) - 1
    data = np.full((n, len(header)), np.nan)
    t_prev = -math.inf
    for r, cells in enumerate(reader):
        line = lines[r + 1][0]
        if len(cells) != len(header):
            raise IdentificationError(f"{p.name}: line {line} (row {r + 1}): expected "
                                      f"{len(header)} cells, got {len(cells)}")
        for j, (name, cell) in enumerate(zip(header, cells, strict=True)):
            if cell.strip() == "":
                if name in ("t", *COMMAND_COLUMNS):
                    raise IdentificationError(f"{p.name}: line {line} (row {r + 1}), column "
                                              f"{name!r}: expected a value in every row, got "
                                              "an empty cell")
                continue
            data[r, j] = _cell(cell.strip(), line, r + 1, name)
        t = float(data[r, header.index("t")])
        if not t > t_prev:
            raise IdentificationError(f"{p.name}: line {line} (row {r + 1}), column 't': "
                                      f"expected a time after {t_prev!r} s, got {t!r} s")
        t_prev = t
    if n < 2:
        raise IdentificationError(f"{p.name}: expected at least 2 rows, got {n}")
    col = {name: data[:, j] for j, name in enumerate(header)}
    y = np.column_stack([col.get(c, np.full(n, np.nan)) for c in CHANNELS])
    cmd = np.column_stack([col[c] for c in COMMAND_COLUMNS])
    return FlightLogData(t=col["t"], y=y, commands=cmd, name=p.name)


def write_log(path: str | Path, log: FlightLogData, comment: str = "") -> Path:
    """Write a log in the format :func:`read_log` reads (missing samples as empty cells).

    Parameters
    ----------
    path : str or Path
        Output CSV file (its folder must exist).
    log : FlightLogData
        The log.
    comment : str
        Written as ``#`` lines above the header (e.g. the command that made the log).

    Returns
    -------
    Path
        The file written.
    """
    p = Path(path)
    airspeed = log.has("airspeed")
    names = [c for c in CHANNELS if airspeed or c != "airspeed"]
    cols = [CHANNELS.index(c) for c in names]
    with p.open("w", encoding="utf-8", newline="") as fh:
        for line in comment.splitlines():
            fh.write(f"# {line}\n")
        fh.write(",".join(["t", *names, *COMMAND_COLUMNS]) + "\n")
        for k in range(log.n):
            cells = [repr(float(log.t[k]))]
            cells += ["" if not np.isfinite(log.y[k, j]) else repr(float(log.y[k, j]))
                      for j in cols]
            cells += [repr(float(v)) for v in log.commands[k]]
            fh.write(",".join(cells) + "\n")
    return p
