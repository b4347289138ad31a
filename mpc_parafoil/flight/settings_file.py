"""Controller and planner settings from a TOML file: ``drop --settings`` and
``codegen --settings``.

A file holds one table per block, named as in a study's ``[grid]`` keys (``lmpc.horizon``):

.. code-block:: toml

    [lmpc]      # LinearMPCSettings
    dt = 0.25   # s
    horizon = 20
    [pp]        # PolePlacementSettings
    [nmpc]      # NMPCSettings
    [planner]   # PlannerSettings

Each table's fields replace those of the controllers :class:`~mpc_parafoil.flight.drop.DropScenario`
flies by default (a study's ``[[controllers]] settings`` do the same), so a file need only name
what it changes; ``solvers/examples/lmpc.toml`` and ``nmpc.toml`` spell every field of the
default ones. Integers are accepted for float fields; every value is validated by its settings
class.
"""

from __future__ import annotations

import tomllib
import typing
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

from mpc_parafoil.errors import MpcParafoilError, SettingsError

__all__ = ["BLOCKS", "load_settings_file"]

BLOCKS: dict[str, str] = {"lmpc": "lmpc", "pp": "pole_placement", "nmpc": "nmpc",
                          "planner": "planner"}
"""Table name in a settings file -> :class:`~mpc_parafoil.flight.drop.DropScenario` field."""


def _read(path: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:  # TOMLDecodeError is a ValueError
        raise SettingsError(f"--settings {path}: expected a readable TOML file, got {exc}"
                            ) from exc


def _block(base: Any, table: dict[str, Any], path: Path, name: str) -> Any:
    cls = type(base)
    names = [f.name for f in fields(cls)]
    unknown = sorted(set(table) - set(names))
    if unknown:
        raise SettingsError(f"--settings {path}: [{name}] expected fields of {cls.__name__} "
                            f"({', '.join(sorted(names))}), got {', '.join(unknown)}")
    hints = typing.get_type_hints(cls)
    values = {k: float(v) if hints.get(k) is float and type(v) is int else v
              for k, v in table.items()}
    try:
        return replace(base, **values)
    except (MpcParafoilError, TypeError, ValueError) as exc:
        raise SettingsError(f"--settings {path}: [{name}] {exc}") from exc


def load_settings_file(path: str | Path, *, top_level: str | None = None) -> dict[str, Any]:
    """The settings blocks of a file, each the drop's default with the file's fields.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    top_level : {"lmpc", "nmpc", "pp", "planner"}, optional
        Read fields at the top level of the file (outside any table) as this block (how
        ``codegen --settings`` has always read a file); default: tables only.

    Returns
    -------
    dict
        :class:`~mpc_parafoil.flight.drop.DropScenario` field name (``lmpc``, ``pole_placement``,
        ``nmpc``, ``planner``) -> settings object, for the blocks the file holds.

    Raises
    ------
    SettingsError
        If the file cannot be read, names an unknown table or field, or holds a bad value
        (the message names the file, the table and the field).
    """
    from mpc_parafoil.flight.drop import DropScenario

    path = Path(path)
    data = _read(path)
    defaults = DropScenario()
    tables = {k: v for k, v in data.items() if isinstance(v, dict)}
    loose = {k: v for k, v in data.items() if not isinstance(v, dict)}
    if loose and top_level is None:
        raise SettingsError(f"--settings {path}: expected tables {sorted(BLOCKS)}, got "
                            f"top-level keys {', '.join(sorted(loose))}")
    if loose and top_level is not None:
        if top_level in tables:
            raise SettingsError(f"--settings {path}: expected the fields either at the top "
                                f"level or in [{top_level}], got both")
        tables[top_level] = loose
    unknown = sorted(set(tables) - set(BLOCKS))
    if unknown:
        raise SettingsError(f"--settings {path}: expected tables among {sorted(BLOCKS)}, got "
                            f"{', '.join(f'[{u}]' for u in unknown)}")
    return {BLOCKS[name]: _block(getattr(defaults, BLOCKS[name]), table, path, name)
            for name, table in tables.items()}
