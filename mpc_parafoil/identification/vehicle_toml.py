"""Write an identified vehicle as a complete TOML file, each estimate commented with its source.

The base vehicle's own file is copied line by line; the lines of the estimated fields get the
new value and a comment naming the logs and the standard deviation, and ``name`` and
``description`` are replaced. The result loads with
:func:`~mpc_parafoil.model.vehicle.load_vehicle`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

from mpc_parafoil.errors import IdentificationError
from mpc_parafoil.identification.identify import IdentificationResult
from mpc_parafoil.model.vehicle import vehicle_path

__all__ = ["vehicle_toml", "write_vehicle_toml"]

_SECTION = re.compile(r"^\s*\[([A-Za-z_]+)\]\s*$")
_FIELD = re.compile(r"^(\s*)([A-Za-z_0-9]+)(\s*=\s*)([^#]*?)(\s*#.*)?$")


def vehicle_toml(result: IdentificationResult, name: str, logs: Sequence[str],
                 command: str = "") -> str:
    """The text of the identified vehicle's TOML file.

    Parameters
    ----------
    result : IdentificationResult
        From :func:`~mpc_parafoil.identification.identify.identify`.
    name : str
        The new vehicle's name.
    logs : sequence of str
        Names of the fit logs (for the comments).
    command : str
        The command line that made it (written at the top).
    """
    base = result.vehicle
    try:
        text = Path(base.source or vehicle_path(base.name)).read_text(encoding="utf-8")
    except (OSError, ValueError) as exc:
        raise IdentificationError(f"vehicle file of {base.name!r}: expected a readable base "
                                  f"file to copy, got {exc}") from exc
    est = {(p.section, p.field): e for p, e in zip(result.params, result.estimates, strict=True)}
    src = ", ".join(logs)
    out = [f"# Identified by output error from {src} (docs/identification.md).",
           f"# Base vehicle: {base.name}; fit status {result.status} after {result.iterations} "
           f"iterations."]
    if command:
        out.append(f"# Command: {command}")
    section = ""
    done: set[tuple[str, str]] = set()
    for line in text.splitlines():
        m = _SECTION.match(line)
        if m:
            section = m.group(1)
        f = _FIELD.match(line)
        if f and section == "" and f.group(2) in ("name", "description"):
            value = name if f.group(2) == "name" else (f"{base.name} with {len(est)} "
                                                        f"coefficients identified from {src}")
            out.append(f'{f.group(2)} = "{value}"')
            continue
        if f and (section, f.group(2)) in est:
            e = est[(section, f.group(2))]
            done.add((section, f.group(2)))
            out.append(f"{f.group(1)}{f.group(2)}{f.group(3)}{e.value!r}  # identified from "
                       f"{src}: 1-sigma {e.std:.3g} (information matrix), "
                       f"{e.std_corrected:.3g} (corrected for residual correlation) "
                       f"{e.unit}; base {e.initial!r}")
            continue
        out.append(line)
    missing = set(est) - done
    if missing:
        raise IdentificationError(f"vehicle file of {base.name!r}: expected a line for each "
                                  f"estimate, found none for {sorted(missing)}")
    return "\n".join(out) + "\n"


def write_vehicle_toml(path: str | Path, result: IdentificationResult, logs: Sequence[str],
                       name: str | None = None, command: str = "") -> Path:
    """Write :func:`vehicle_toml` to ``path`` (name: the file stem unless given)."""
    p = Path(path)
    p.write_text(vehicle_toml(result, name or p.stem, logs, command), encoding="utf-8")
    return p
