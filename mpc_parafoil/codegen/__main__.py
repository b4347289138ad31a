"""``python -m mpc_parafoil.codegen lmpc|nmpc [options]``: the ``codegen`` subcommand on its own.

Same arguments and behaviour as ``mpc-parafoil codegen`` (:mod:`mpc_parafoil.codegen.command`).
"""

from __future__ import annotations

import argparse
import sys

from mpc_parafoil.codegen import command


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line ``mpc-parafoil: error: ...`` and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"{command.PROG}: error: {message} (see '{self.prog} --help')", file=sys.stderr)
        raise SystemExit(2)


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``) as ``codegen`` arguments and run them.

    Parameters
    ----------
    argv : list of str, optional
        Arguments after ``codegen``.
    """
    parser = _Parser(prog=command.PROG)
    command.add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["codegen", *(sys.argv[1:] if argv is None else argv)])
    return command.run(args)


if __name__ == "__main__":
    sys.exit(main())
