"""The ``mpc-parafoil`` commands shown in the README and the command-line docs, as written.

Shared by ``tests/test_readme.py`` (every command parses and names files that exist) and by
``.ci/run``, which runs the quick ones as written (``python tests/readme_commands.py --run``).
"""

from __future__ import annotations

import argparse
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ("README.md", "docs/codegen.md", "studies/README.md", "solvers/README.md")
_SHELL = ("", "sh", "bash", "console", "shell")


def _shell_blocks(text: str) -> list[str]:
    """The bodies of the fenced code blocks in a shell language (or none given)."""
    blocks: list[str] = []
    lang: str | None = None
    body: list[str] = []
    for line in text.splitlines():
        fence = re.match(r"^\s*```(\w*)", line)
        if fence and lang is None:
            lang, body = fence.group(1), []
        elif fence:
            if lang in _SHELL:
                blocks.append("\n".join(body) + "\n")
            lang = None
        elif lang is not None:
            body.append(line)
    return blocks


def commands(doc: str) -> list[list[str]]:
    """Each ``mpc-parafoil ...`` line of the shell blocks of ``doc`` (continuations joined,
    comments dropped), as an argument list without the program name."""
    out = []
    for block in _shell_blocks((ROOT / doc).read_text(encoding="utf-8")):
        lines = block.replace("\\\n", " ").splitlines()
        for line in lines:
            try:
                tokens = shlex.split(line, comments=True)
            except ValueError:  # not a shell line (a TOML or C snippet)
                continue
            parts: list[list[str]] = [[]]
            for tok in tokens:
                if tok in ("&&", "||", ";", "|"):
                    parts.append([])
                else:
                    parts[-1].append(tok)
            for words in parts:
                for i, w in enumerate(words):
                    if w.endswith("/mpc-parafoil") or w in ("mpc-parafoil", "mpc_parafoil"):
                        out.append(words[i + 1:])
                        break
    return out


def too_long(argv: list[str]) -> str | None:
    """Why a command is not run by CI as written (``None``: it is): a Dask cluster, a study of
    hundreds of drops, or the replay of such a study's folder."""
    if any(a.startswith("dask://") for a in argv):
        return "needs a Dask scheduler"
    if argv[:2] == ["study", "run"] and ("--n" not in argv
                                         or int(argv[argv.index("--n") + 1]) > 2):
        return "a study of more than 2 drops per cell (the quick variants run)"
    if argv[:2] == ["study", "replay"] and not (ROOT / argv[2]).exists():
        return f"replays {argv[2]}, written by a full study"
    return None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="store_true", help="run the quick ones as written")
    opts = parser.parse_args()
    seen: set[tuple[str, ...]] = set()
    failed = 0
    for doc in DOCS:
        for argv in commands(doc):
            if tuple(argv) in seen:
                continue
            seen.add(tuple(argv))
            line = shlex.join(["mpc-parafoil", *argv])
            why = too_long(argv)
            if why or not opts.run:
                print(f"skip ({why or 'listed only'}): {line}", flush=True)
                continue
            start = time.perf_counter()
            proc = subprocess.run([sys.executable, "-m", "mpc_parafoil", *argv], cwd=ROOT,
                                  capture_output=True, text=True, check=False)
            took = time.perf_counter() - start
            print(f"{'ok' if proc.returncode == 0 else 'FAILED'} ({took:.0f} s): {line}",
                  flush=True)
            if proc.returncode != 0:
                failed += 1
                print(proc.stderr[-2000:], file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
