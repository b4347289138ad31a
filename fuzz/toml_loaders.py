"""Coverage-guided fuzz target of the TOML loaders (``atheris``, the ``fuzz`` extra).

Each input is written to a ``.toml`` file and handed to both loaders,
:func:`mpc_parafoil.model.vehicle.load_vehicle` and
:func:`mpc_parafoil.montecarlo.schema.load_study`. Either may accept it or refuse it with the
package's own exception (:class:`~mpc_parafoil.errors.MpcParafoilError`); any other exception
escapes and is a finding.

Run it (see ``fuzz/README.md``)::

    python fuzz/toml_loaders.py -max_total_time=600 -timeout=20 fuzz/corpus

An empty or missing corpus folder given on the command line is first seeded with the shipped
``models/*.toml`` and ``studies/*.toml`` and the kept findings of ``fuzz/seeds/``.

Without atheris the module still imports: ``tests/test_fuzz_loaders.py`` runs
:func:`fuzz_one_input` over :func:`seed_inputs`.
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
_INPUT: Path | None = None
_LOADERS: tuple[Callable[[Path], Any], Callable[[Path], Any], type[Exception]] | None = None


def seed_inputs() -> list[bytes]:
    """The shipped vehicle and study files, then the kept findings (``fuzz/seeds/*``)."""
    files = [*sorted((ROOT / "models").glob("*.toml")), *sorted((ROOT / "studies").glob("*.toml")),
             *sorted((HERE / "seeds").glob("*"))]
    return [p.read_bytes() for p in files if p.is_file()]


def _loaders() -> tuple[Callable[[Path], Any], Callable[[Path], Any], type[Exception]]:
    global _LOADERS
    if _LOADERS is None:
        from mpc_parafoil.errors import MpcParafoilError
        from mpc_parafoil.model.vehicle import load_vehicle
        from mpc_parafoil.montecarlo.schema import load_study

        _LOADERS = (load_vehicle, load_study, MpcParafoilError)
    return _LOADERS


def fuzz_one_input(data: bytes) -> str:
    """Load ``data`` as a vehicle file and as a study file.

    Returns
    -------
    str
        ``"vehicle"`` or ``"study"`` for the loader that accepted it, ``"rejected"`` when both
        raised the package's own errors. Any other exception propagates: a finding.
    """
    global _INPUT
    load_vehicle, load_study, package_error = _loaders()
    if _INPUT is None:
        _INPUT = Path(tempfile.mkdtemp(prefix="mpc_parafoil_fuzz_")) / "input.toml"
    _INPUT.write_bytes(data)
    outcome = "rejected"
    try:
        load_vehicle(_INPUT)
        outcome = "vehicle"
    except package_error:
        pass
    try:
        load_study(_INPUT)
        outcome = "study"
    except package_error:
        pass
    return outcome


def _seed_corpus(argv: list[str]) -> None:
    """Fill each empty (or missing) corpus folder on the command line with the seed inputs."""
    for arg in argv[1:]:
        if arg.startswith("-"):
            continue
        folder = Path(arg)
        if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
            continue
        folder.mkdir(parents=True, exist_ok=True)
        for i, blob in enumerate(seed_inputs()):
            (folder / f"seed-{i:03d}.toml").write_bytes(blob)


_TOKENS = ["=", "[", "]", "[[", "]]", "{", "}", ",", '"', "'", "#", "\n", ".", "nan", "inf",
           "-inf", "true", "false", "0", "-1", "1e309", "9" * 400]


def _dictionary() -> Path:
    """A libFuzzer dictionary: TOML tokens and every key of the seed files."""
    import tomllib

    keys: set[str] = set()

    def walk(node: Any) -> None:
        if isinstance(node, dict):
            keys.update(str(k) for k in node)
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)
        elif isinstance(node, str) and len(node) < 40:
            keys.add(node)

    for blob in seed_inputs():
        try:
            walk(tomllib.loads(blob.decode("utf-8")))
        except (UnicodeDecodeError, ValueError):
            continue
    path = Path(tempfile.mkdtemp(prefix="mpc_parafoil_fuzz_dict_")) / "toml.dict"
    lines = []
    for token in sorted(keys | set(_TOKENS)):
        raw = token.encode("utf-8")
        lines.append('"' + "".join(chr(b) if 32 <= b < 127 and b not in (34, 92) else
                                   f"\\x{b:02x}" for b in raw) + '"')
    path.write_text("\n".join(lines) + "\n", encoding="ascii")
    return path


def main(argv: list[str]) -> None:
    """Seed the corpus, add a dictionary (unless ``-dict=`` is given), instrument the package
    and ``tomllib``, and fuzz (libFuzzer flags)."""
    import atheris

    _seed_corpus(argv)
    if not any(a.startswith("-dict=") for a in argv):
        argv = [*argv, f"-dict={_dictionary()}"]
    with atheris.instrument_imports(include=["mpc_parafoil", "tomllib"]):
        _loaders()
    atheris.Setup(argv, lambda data: fuzz_one_input(bytes(data)))
    atheris.Fuzz()


if __name__ == "__main__":
    main(sys.argv)
