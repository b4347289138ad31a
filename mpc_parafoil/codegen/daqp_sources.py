"""DAQP's C sources for the generated NMPC library, of the very version the Python controller runs.

The ``daqp`` wheel holds the compiled solver but not its C files; its source distribution does
(``csrc/``, MIT licence). :func:`daqp_sources` returns a folder with ``src/``, ``include/`` and
``LICENSE`` of the installed version, looked up in this order:

1. ``$MPC_PARAFOIL_DAQP_SRC``: a folder holding ``src/`` and ``include/`` (DAQP's ``csrc``, or a
   source tree containing it) or the ``daqp-<version>.tar.gz`` source distribution (offline use);
2. the cache, ``<cache>/daqp-<version>/`` (:func:`mpc_parafoil.jit.cache_dir`);
3. the package index (``$PIP_INDEX_URL``, else PyPI's simple index): the source distribution
   ``daqp-<version>.tar.gz``, checked against the SHA-256 the index lists, then unpacked into
   the cache.

Nothing is written into the repository; the generated library copies the files it compiles.
"""

from __future__ import annotations

import hashlib
import html.parser
import importlib.metadata
import io
import os
import re
import shutil
import tarfile
import tempfile
import time
import urllib.parse
import urllib.request
from pathlib import Path

from mpc_parafoil.codegen.common import CodegenError

__all__ = ["DAQP_C_FILES", "ENV_VAR", "daqp_sources", "daqp_version"]

ENV_VAR = "MPC_PARAFOIL_DAQP_SRC"
DAQP_C_FILES = ("api.c", "auxiliary.c", "avi.c", "bnb.c", "daqp.c", "daqp_prox.c", "eq_elim.c",
                "factorization.c", "hierarchical.c", "presolve.c", "utils.c")
"""DAQP's translation units (``src/``): all of them, since ``api.c`` links every algorithm."""
DEFAULT_INDEX = "https://pypi.org/simple"
TIMEOUT_S = 60.0
ATTEMPTS = 3


def daqp_version() -> str:
    """Version of the installed ``daqp`` package (the one the Python controller calls)."""
    try:
        return importlib.metadata.version("daqp")
    except importlib.metadata.PackageNotFoundError as exc:
        raise CodegenError("daqp: expected the package installed, got none") from exc


def _csrc_in(folder: Path) -> Path | None:
    """The folder under ``folder`` holding DAQP's sources (:func:`_complete`)."""
    for cand in (folder, folder / "csrc", *sorted(folder.glob("*/csrc"))):
        if _complete(cand):
            return cand
    return None


def _complete(csrc: Path) -> bool:
    """``csrc`` holds every translation unit of :data:`DAQP_C_FILES` and ``include/daqp.h``."""
    return (csrc / "include" / "daqp.h").is_file() and all(
        (csrc / "src" / name).is_file() for name in DAQP_C_FILES)


def _unpack(data: bytes, version: str, dest: Path) -> Path:
    """Unpack ``csrc/`` and ``LICENSE`` of a ``daqp-<version>.tar.gz`` into ``dest``."""
    top = f"daqp-{version}/"
    dest.parent.mkdir(parents=True, exist_ok=True)
    # a folder of this process's own, renamed into place when complete (concurrent generators)
    tmp = Path(tempfile.mkdtemp(dir=dest.parent, prefix=dest.name + ".partial."))
    try:
        with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
            for member in tar.getmembers():
                rel = member.name[len(top):] if member.name.startswith(top) else ""
                parts = Path(rel).parts
                if not member.isfile() or not parts or ".." in parts:
                    continue
                if parts[0] == "csrc" and len(parts) == 3 and parts[1] in ("src", "include"):
                    out = tmp / parts[1] / parts[2]
                elif rel == "LICENSE":
                    out = tmp / "LICENSE"
                else:
                    continue
                out.parent.mkdir(parents=True, exist_ok=True)
                src = tar.extractfile(member)
                if src is not None:
                    out.write_bytes(src.read())
    except (tarfile.TarError, OSError, EOFError) as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise CodegenError(f"daqp-{version}.tar.gz: expected a gzip tar archive, got {exc}"
                           ) from exc
    if not _complete(tmp):
        shutil.rmtree(tmp, ignore_errors=True)
        raise CodegenError(f"daqp-{version}.tar.gz: expected csrc/src/{{{','.join(DAQP_C_FILES)}}}"
                           " and csrc/include/daqp.h, got an archive without them")
    if _complete(dest):  # another process unpacked the same archive meanwhile
        shutil.rmtree(tmp, ignore_errors=True)
        return dest
    shutil.rmtree(dest, ignore_errors=True)
    try:
        tmp.rename(dest)
    except OSError:  # lost the race to a complete copy
        shutil.rmtree(tmp, ignore_errors=True)
        if not _complete(dest):
            raise
    return dest


class _Links(html.parser.HTMLParser):
    """``href`` of every anchor of a PEP 503 simple-index page."""

    def __init__(self) -> None:
        super().__init__()
        self.hrefs: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "a":
            self.hrefs.extend(v for k, v in attrs if k == "href" and v)


def _fetch(url: str) -> bytes:
    """The body of ``url``, with up to :data:`ATTEMPTS` tries (1 s, then 2 s apart)."""
    err: Exception | None = None
    for attempt in range(ATTEMPTS):
        if attempt:
            time.sleep(float(attempt))
        try:
            with urllib.request.urlopen(url, timeout=TIMEOUT_S) as resp:
                return bytes(resp.read())
        except ValueError as exc:  # a malformed URL: trying again does not help
            err = exc
            break
        except OSError as exc:
            err = exc
    raise CodegenError(
        f"DAQP sources: expected to download {url}, got {err}; offline, set ${ENV_VAR} to "
        f"a folder with DAQP's csrc or to its daqp-<version>.tar.gz, or generate the OSQP "
        f"library (qp_solver = \"osqp\" in --settings)") from err


def _download(version: str, index: str) -> bytes:
    """The source distribution ``daqp-<version>.tar.gz`` from the simple index ``index``,
    checked against the SHA-256 in its link."""
    page_url = index.rstrip("/") + "/daqp/"
    parser = _Links()
    parser.feed(_fetch(page_url).decode("utf-8", "replace"))
    name = f"daqp-{version}.tar.gz"
    for href in parser.hrefs:
        url = urllib.parse.urljoin(page_url, href)
        path, _, frag = url.partition("#")
        if urllib.parse.unquote(path.rsplit("/", 1)[-1]) != name:
            continue
        match = re.fullmatch(r"sha256=([0-9a-fA-F]{64})", frag)
        if match is None:
            raise CodegenError(f"{page_url}: expected a sha256 for {name}, got {frag!r}")
        data = _fetch(path)
        got = hashlib.sha256(data).hexdigest()
        if got != match.group(1).lower():
            raise CodegenError(f"{name}: expected sha256 {match.group(1).lower()}, got {got}")
        return data
    raise CodegenError(f"{page_url}: expected a link to {name}, got {len(parser.hrefs)} links "
                       "without it")


def daqp_sources(version: str | None = None) -> Path:
    """A folder with DAQP's ``src/``, ``include/`` (and ``LICENSE``) of ``version``.

    Parameters
    ----------
    version : str, optional
        DAQP version (default: the installed package's, :func:`daqp_version`).

    Raises
    ------
    CodegenError
        If ``$MPC_PARAFOIL_DAQP_SRC`` points at something without the sources, or the download
        fails or does not match the index's hash.
    """
    from mpc_parafoil.jit import cache_dir

    version = version or daqp_version()
    env = os.environ.get(ENV_VAR)
    if env:
        given = Path(env).expanduser()
        if given.is_dir():
            found = _csrc_in(given)
            if found is None:
                raise CodegenError(f"${ENV_VAR}={env}: expected a folder with DAQP's src/*.c "
                                   "and include/daqp.h (its csrc), got a folder without them")
            return found
        if given.is_file():
            return _unpack(given.read_bytes(), version, cache_dir() / f"daqp-{version}")
        raise CodegenError(f"${ENV_VAR}={env}: expected a folder or a daqp-{version}.tar.gz, "
                           "got no such path")
    cached = cache_dir() / f"daqp-{version}"
    if _complete(cached):
        return cached
    index = os.environ.get("PIP_INDEX_URL") or DEFAULT_INDEX
    return _unpack(_download(version, index), version, cached)
