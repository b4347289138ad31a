"""Where the generated NMPC's DAQP sources come from: the environment variable, the cache, the
package index (hash-checked), and the errors for each way that can go wrong (no network used)."""

from __future__ import annotations

import hashlib
import io
import tarfile
from pathlib import Path

import pytest

from mpc_parafoil.codegen import daqp_sources as ds
from mpc_parafoil.codegen.common import CodegenError

VERSION = "9.9.9"


def _tarball(files: dict[str, bytes], top: str = f"daqp-{VERSION}") -> bytes:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        for name, data in files.items():
            info = tarfile.TarInfo(f"{top}/{name}")
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))
    return buf.getvalue()


def _sdist_files() -> dict[str, bytes]:
    files = {f"csrc/src/{n}": f"/* {n} */\n".encode() for n in ds.DAQP_C_FILES}
    files["csrc/include/daqp.h"] = b"/* daqp.h */\n"
    files["LICENSE"] = b"MIT License\n"
    files["setup.py"] = b"# not unpacked\n"
    files["csrc/src/../../evil.c"] = b"/* path traversal: skipped */\n"
    return files


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("MPC_PARAFOIL_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv(ds.ENV_VAR, raising=False)
    return tmp_path / "cache"


def test_installed_version_is_found() -> None:
    assert ds.daqp_version().count(".") >= 1


def test_env_tarball_is_unpacked_into_the_cache(cache: Path, tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    tar = tmp_path / f"daqp-{VERSION}.tar.gz"
    tar.write_bytes(_tarball(_sdist_files()))
    monkeypatch.setenv(ds.ENV_VAR, str(tar))
    out = ds.daqp_sources(VERSION)
    assert out == cache / f"daqp-{VERSION}"
    assert sorted(p.name for p in (out / "src").iterdir()) == sorted(ds.DAQP_C_FILES)
    assert (out / "include" / "daqp.h").is_file() and (out / "LICENSE").is_file()
    assert not (out / "setup.py").exists() and not list(tmp_path.rglob("evil.c"))
    monkeypatch.delenv(ds.ENV_VAR)
    assert ds.daqp_sources(VERSION) == out  # from the cache now, no download


def test_env_folder_with_csrc_is_used_in_place(cache: Path, tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    csrc = tmp_path / "tree" / "csrc"
    for name, data in _sdist_files().items():
        if name.startswith("csrc/") and ".." not in name:
            (tmp_path / "tree" / name).parent.mkdir(parents=True, exist_ok=True)
            (tmp_path / "tree" / name).write_bytes(data)
    monkeypatch.setenv(ds.ENV_VAR, str(tmp_path / "tree"))
    assert ds.daqp_sources(VERSION) == csrc


@pytest.mark.parametrize("what", ["missing", "empty folder", "archive without sources",
                                  "not an archive"])
def test_env_errors_name_the_variable_or_the_archive(cache: Path, tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch,
                                                     what: str) -> None:
    target = tmp_path / "given"
    if what == "empty folder":
        target.mkdir()
    elif what == "archive without sources":
        target.write_bytes(_tarball({"README.md": b"x"}))
    elif what == "not an archive":
        target.write_bytes(b"plain text")
    monkeypatch.setenv(ds.ENV_VAR, str(target))
    match = {"missing": "got no such path", "empty folder": "got a folder without them",
             "archive without sources": "got an archive without them",
             "not an archive": "expected a gzip tar archive"}[what]
    with pytest.raises(CodegenError, match=match):
        ds.daqp_sources(VERSION)
    assert not list(cache.glob("*.partial*"))


def _index(monkeypatch: pytest.MonkeyPatch, data: bytes, digest: str | None,
           name: str = f"daqp-{VERSION}.tar.gz") -> list[str]:
    urls: list[str] = []
    frag = "" if digest is None else f"#sha256={digest}"
    page = (f'<html><body><a href="../../packages/aa/{name}{frag}">{name}</a>'
            f'<a href="../../packages/bb/daqp-{VERSION}-cp311-x86_64.whl">wheel</a>'
            '</body></html>').encode()

    def fetch(url: str) -> bytes:
        urls.append(url)
        return page if url.endswith("/daqp/") else data

    monkeypatch.setattr(ds, "_fetch", fetch)
    monkeypatch.setenv("PIP_INDEX_URL", "https://index.example/simple")
    return urls


def test_download_checks_the_index_hash(cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    data = _tarball(_sdist_files())
    urls = _index(monkeypatch, data, hashlib.sha256(data).hexdigest())
    out = ds.daqp_sources(VERSION)
    assert urls == ["https://index.example/simple/daqp/",
                    f"https://index.example/packages/aa/daqp-{VERSION}.tar.gz"]
    assert (out / "src" / "daqp.c").read_bytes() == b"/* daqp.c */\n"


@pytest.mark.parametrize(("digest", "name", "match"), [
    ("0" * 64, f"daqp-{VERSION}.tar.gz", "expected sha256 0000"),
    (None, f"daqp-{VERSION}.tar.gz", "expected a sha256"),
    ("0" * 64, "daqp-0.0.1.tar.gz", "expected a link to daqp-9.9.9.tar.gz, got 2 links"),
])
def test_download_errors(cache: Path, monkeypatch: pytest.MonkeyPatch, digest: str | None,
                         name: str, match: str) -> None:
    _index(monkeypatch, _tarball(_sdist_files()), digest, name)
    with pytest.raises(CodegenError, match=match):
        ds.daqp_sources(VERSION)
    assert not (cache / f"daqp-{VERSION}").exists()


def test_offline_error_says_how_to_work_offline(cache: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PIP_INDEX_URL", "http://127.0.0.1:9/simple")
    monkeypatch.setattr(ds, "TIMEOUT_S", 2.0)
    monkeypatch.setattr(ds, "ATTEMPTS", 2)
    with pytest.raises(CodegenError, match=r"offline, set \$MPC_PARAFOIL_DAQP_SRC"):
        ds.daqp_sources(VERSION)
