"""``python -m mpc_parafoil``: the same as the ``mpc-parafoil`` console script."""

from __future__ import annotations

import sys

from mpc_parafoil.cli.parser import main

if __name__ == "__main__":
    sys.exit(main())
