"""The commands the README and the command-line docs show: each parses as written and every
input file it names ships (``.ci/run`` also runs the quick ones as written)."""

from __future__ import annotations

from pathlib import Path

import pytest
from readme_commands import DOCS, ROOT, commands

from mpc_parafoil._argtypes import UsageError
from mpc_parafoil.cli import parser as cli

CASES = [pytest.param(doc, argv, id=f"{doc}:{' '.join(argv)[:60]}")
         for doc in DOCS for argv in commands(doc)]


def test_the_docs_show_commands() -> None:
    assert len(CASES) >= 20
    assert any(argv[:2] == ["codegen", "nmpc"] and "--settings" in argv
               for _, argv in (c.values for c in CASES))


@pytest.mark.parametrize(("doc", "argv"), CASES)
def test_command_parses_and_its_inputs_exist(doc: str, argv: list[str]) -> None:
    try:
        args = cli.build_parser().parse_args(cli._join_negative_lists(argv))
    except UsageError as exc:
        pytest.fail(f"{doc}: 'mpc-parafoil {' '.join(argv)}' is refused: {exc}")
    for name in ("settings", "file"):
        path = getattr(args, name, None)
        if isinstance(path, Path):
            assert (ROOT / path).is_file(), f"{doc}: {path} does not ship"
