"""Compile CasADi Functions to native code with the system C compiler, cached on disk.

``compiled(f)`` writes ``f`` (and its dependencies) as C with ``Function.generate``, builds a
shared library with ``cc -O2 -shared -fPIC`` into a cache folder keyed by the hash of the C
source, and loads it with ``casadi.external``. A second call with the same function finds the
library and loads it without compiling. A compile expected to take more than about a second
(judged by the size of the C source) is announced by one line on standard error; concurrent
processes compiling the same source take turns on a file lock, so the source is compiled once
and the others load the library. Without a working C compiler :class:`CompileError` is
raised; callers that treat compilation as an optimisation catch it and keep the interpreted
function.

``native(f)`` builds (or finds) the same library and returns a :class:`NativeFunction`, which
calls the generated C entry point through :mod:`ctypes` on numpy buffers in place: no conversion
to and from ``casadi.DM``, no copies, and the GIL released during the call. The simulator uses it
on its hot paths; its numbers are those of ``compiled(f)``, bit for bit (same library).
``compiled_native(f)`` returns both from one build (the native one ``None`` when ctypes cannot
call it).
"""

from __future__ import annotations

import ctypes
import fcntl
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import IO

import casadi as ca
import numpy as np
import numpy.typing as npt

from mpc_parafoil.errors import ModelError, MpcParafoilError

__all__ = [
    "HOST_FLAGS",
    "CompileError",
    "NativeFunction",
    "cache_dir",
    "compiled",
    "compiled_native",
    "find_compiler",
    "library",
    "native",
]

class CompileError(MpcParafoilError, RuntimeError):
    """A Function could not be compiled to native code."""


def cache_dir() -> Path:
    """Folder for compiled libraries (created if missing).

    ``$MPC_PARAFOIL_CACHE`` if set, else ``$XDG_CACHE_HOME/mpc_parafoil`` if ``XDG_CACHE_HOME``
    is set (an absolute path, as the XDG base-directory specification requires), else
    ``~/.cache/mpc_parafoil``.
    """
    root = os.environ.get("MPC_PARAFOIL_CACHE")
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    if root:
        path = Path(root)
    elif xdg and Path(xdg).is_absolute():
        path = Path(xdg) / "mpc_parafoil"
    else:
        path = Path.home() / ".cache" / "mpc_parafoil"
    path.mkdir(parents=True, exist_ok=True)
    return path


NOTICE_SOURCE_BYTES = 100_000
"""C source size from which a compile is announced on standard error: gcc builds generated
CasADi code at roughly 70-400 kB of source per second (``-O1`` to ``-O0`` on one core of the
development machine), so from here on a compile takes about a second or more."""


def find_compiler() -> str:
    """The C compiler to use: ``$CC``, else ``cc``, ``gcc`` or ``clang`` on the PATH."""
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return name
    raise CompileError("C compiler: expected cc, gcc or clang on the PATH (or $CC), got none")


HOST_FLAGS: tuple[str, ...] = ("-O3", "-march=native", "-ffp-contract=off")
"""Flags for code that runs on this machine only (the host-side hot paths): the instruction set of
the compiling CPU (its vector units), with floating-point contraction off so no multiply-add is
fused: without ``-ffast-math`` the results are then bit for bit those of ``-O2`` on any machine
(``tests/test_jit.py`` checks it). Libraries built with them are cached under a key that includes
the CPU's identity, so a cache folder shared between machines never hands one CPU another's code."""


def _host_tag() -> str:
    """The CPU's model name and feature flags (``/proc/cpuinfo``), else the platform's name."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        lines = []
    keep = [ln for ln in lines if ln.startswith(("model name", "flags", "Features", "CPU part"))]
    return "\n".join(dict.fromkeys(keep)) or f"{platform.machine()} {platform.processor()}"


def library(f: ca.Function, flags: tuple[str, ...] = ("-O2",), *, what: str | None = None) -> Path:
    """Path of the shared library of ``f``, compiling it only if the cache does not hold it.

    The cache key is the SHA-256 of the generated C source, the flags and the compiler name (and,
    with ``-march=native``, the CPU's identity), so the same Function (in any process) maps to the
    same file. The compile holds an exclusive lock on ``<entry>.lock`` (``fcntl.flock``): a second
    process wanting the same library waits, then loads the first one's. Compilation writes to
    process-unique temporary names and renames atomically, so readers never see a partial file.
    A source of :data:`NOTICE_SOURCE_BYTES` or more is announced by one line on standard error
    before it compiles (``what`` names it there; default the Function's name).

    Raises
    ------
    CompileError
        If no compiler is found or compilation fails.
    """
    cc = find_compiler()
    with tempfile.TemporaryDirectory() as tmp:
        cname = f"{f.name()}.c"
        gen = ca.CodeGenerator(cname, {"with_header": False})
        gen.add(f)
        gen.generate(tmp + os.sep)
        source = (Path(tmp) / cname).read_text()
    host = _host_tag() if "-march=native" in flags else ""
    key = hashlib.sha256((source + " ".join(flags) + cc + host).encode()).hexdigest()[:16]
    folder = cache_dir()
    lib = folder / f"{f.name()}_{key}.so"
    if lib.exists():
        return lib
    with open(folder / f"{f.name()}_{key}.lock", "a") as lock:
        if not _try_lock(lock):
            _notice(f"waiting for another process compiling {what or f.name()} "
                    f"(cached in {folder})")
            fcntl.flock(lock, fcntl.LOCK_EX)
        if lib.exists():  # built by the process that held the lock
            return lib
        if len(source) >= NOTICE_SOURCE_BYTES:
            _notice(f"compiling {what or f.name()} (first run only, cached in {folder})")
        _build(cc, flags, source, folder / f"{f.name()}_{key}", lib)
    return lib


def _try_lock(lock: IO[str]) -> bool:
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def _notice(message: str) -> None:
    """One line on standard error (the command line's prefix), flushed at once."""
    print(f"mpc-parafoil: {message}", file=sys.stderr, flush=True)


def _build(cc: str, flags: tuple[str, ...], source: str, stem: Path, lib: Path) -> None:
    """Compile ``source`` into ``lib`` through process-unique temporary files."""
    src = stem.with_name(stem.name + ".c")
    tag = f"{os.getpid()}.{threading.get_ident()}"
    tmp_src = stem.with_name(f"{stem.name}.{tag}.tmp.c")
    tmp_lib = stem.with_name(f"{stem.name}.{tag}.tmp.so")
    tmp_src.write_text(source)
    cmd = [cc, *flags, "-shared", "-fPIC", str(tmp_src), "-o", str(tmp_lib), "-lm"]
    try:
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False, timeout=600)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise CompileError(f"{' '.join(cmd)}: expected a compiled library, got {exc}") from exc
        if proc.returncode != 0:
            raise CompileError(
                f"{' '.join(cmd)}: expected exit code 0, got {proc.returncode}: "
                f"{proc.stderr.strip()[:2000]}"
            )
        os.replace(tmp_src, src)
        os.replace(tmp_lib, lib)
    finally:
        for leftover in (tmp_src, tmp_lib):
            leftover.unlink(missing_ok=True)


def compiled(f: ca.Function, flags: tuple[str, ...] = ("-O2",), *,
             what: str | None = None) -> ca.Function:
    """Return a natively compiled equivalent of ``f`` (same name, ports and numbers); ``what``
    names it in the notice of a long compile (see :func:`library`).

    Raises
    ------
    CompileError
        If no compiler is found or compilation fails.
    """
    return ca.external(f.name(), str(library(f, flags, what=what)))


def native(f: ca.Function, flags: tuple[str, ...] = ("-O2",), *,
           what: str | None = None) -> NativeFunction:
    """Compile ``f`` like :func:`compiled` and wrap the library for in-place calls on numpy arrays.

    Raises
    ------
    CompileError
        If compilation fails, or the library cannot be called through ctypes (a sparse port,
        an unexpected integer or real type).
    """
    return NativeFunction(f, library(f, flags, what=what))


def compiled_native(f: ca.Function) -> tuple[ca.Function, NativeFunction | None]:
    """Compile ``f`` once (``-O2``) as a CasADi Function and, when ctypes can call the library, as
    a :class:`NativeFunction` (else ``None``): the two share one library, so the same numbers.

    Raises
    ------
    CompileError
        If no compiler is found or compilation fails.
    """
    lib = library(f)
    try:
        nat = NativeFunction(f, lib)
    except CompileError:
        return ca.external(f.name(), str(lib)), None
    return nat.function, nat


class _Workspace:
    """Per-thread argument, result and work arrays of one :class:`NativeFunction`."""

    def __init__(self, sz_arg: int, sz_res: int, sz_iw: int, sz_w: int) -> None:
        self.arg = (ctypes.c_void_p * max(sz_arg, 1))()
        self.res = (ctypes.c_void_p * max(sz_res, 1))()
        self.iw = np.zeros(max(sz_iw, 1), dtype=np.int64)
        self.w = np.zeros(max(sz_w, 1), dtype=np.float64)
        self.iw_ptr = ctypes.c_void_p(self.iw.ctypes.data)
        self.w_ptr = ctypes.c_void_p(self.w.ctypes.data)


class NativeFunction:
    """A compiled CasADi Function called through ctypes on numpy buffers, in place.

    Every port must be dense. A port is passed as a C-contiguous float64 array whose flat
    (C-order) data are the port's entries in CasADi's column-major order: a ``(n, 12)`` C array
    is the ``12 x n`` matrix whose column ``k`` is row ``k``. Calls from several threads are safe
    (each thread gets its own work arrays) and run in parallel (ctypes releases the GIL).

    Parameters
    ----------
    f : casadi.Function
        The Function the library was generated from (for names and sizes).
    lib : Path
        Its shared library, from :func:`library`.

    Attributes
    ----------
    function : casadi.Function
        ``casadi.external`` of the same library, for ordinary CasADi calls.
    nnz_in, nnz_out : tuple of int
        Number of entries of each input and output port.
    """

    def __init__(self, f: ca.Function, lib: Path) -> None:
        name = f.name()
        for i in range(f.n_in()):
            if not f.sparsity_in(i).is_dense():
                raise CompileError(f"{name} input {i}: expected a dense port, got a sparse one")
        for i in range(f.n_out()):
            if not f.sparsity_out(i).is_dense():
                raise CompileError(f"{name} output {i}: expected a dense port, got a sparse one")
        try:
            self._lib = ctypes.CDLL(str(lib))
            entry = getattr(self._lib, name)
            work = getattr(self._lib, f"{name}_work")
        except (OSError, AttributeError) as exc:
            raise CompileError(f"{lib}: expected a loadable library exporting {name}, "
                               f"got {exc}") from exc
        for probe, want in (("casadi_int_size", 8), ("casadi_real_size", 8)):
            fn = getattr(self._lib, f"{name}_{probe}", None)
            if fn is not None:
                fn.restype = ctypes.c_int
                got = int(fn())
                if got != want:
                    raise CompileError(f"{name} {probe}: expected {want} bytes, got {got}")
        entry.restype = ctypes.c_int
        entry.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
                          ctypes.c_int]
        sizes = [ctypes.c_longlong(0) for _ in range(4)]
        work.restype = ctypes.c_int
        if work(*[ctypes.byref(s) for s in sizes]) != 0:
            raise CompileError(f"{name}_work: expected 0, got a failure")
        self._sizes = tuple(int(s.value) for s in sizes)
        incref = getattr(self._lib, f"{name}_incref", None)
        if incref is not None:
            incref.restype = None
            incref()
        self._entry = entry
        self._local = threading.local()
        self.name = name
        self.nnz_in = tuple(int(f.nnz_in(i)) for i in range(f.n_in()))
        self.nnz_out = tuple(int(f.nnz_out(i)) for i in range(f.n_out()))
        self.function = ca.external(name, str(lib))

    def _workspace(self) -> _Workspace:
        ws: _Workspace | None = getattr(self._local, "ws", None)
        if ws is None:
            ws = _Workspace(*self._sizes)
            self._local.ws = ws
        return ws

    def call_addresses(self, inputs: Sequence[int], outputs: Sequence[int]) -> None:
        """Call on raw buffer addresses (``0`` = NULL: input all zeros, output not wanted).

        No checks: the caller guarantees that each address points at ``nnz_in[i]`` (or
        ``nnz_out[i]``) float64 values that stay alive during the call.
        """
        ws = self._workspace()
        arg, res = ws.arg, ws.res
        for i, a in enumerate(inputs):
            arg[i] = a or None
        for i, r in enumerate(outputs):
            res[i] = r or None
        if self._entry(arg, res, ws.iw_ptr, ws.w_ptr, 0) != 0:
            raise CompileError(f"{self.name}: expected return code 0 from the native call")

    def __call__(
        self,
        inputs: Sequence[npt.NDArray[np.float64] | None],
        outputs: Sequence[npt.NDArray[np.float64] | None],
    ) -> None:
        """Evaluate, reading ``inputs`` and writing into the preallocated ``outputs``.

        Raises
        ------
        ModelError
            If a buffer is not a C-contiguous float64 array of the port's size (outputs must also
            be writable).
        """
        if len(inputs) != len(self.nnz_in) or len(outputs) != len(self.nnz_out):
            raise ModelError(f"{self.name}: expected {len(self.nnz_in)} inputs and "
                             f"{len(self.nnz_out)} outputs, got {len(inputs)} and {len(outputs)}")
        ins = [_address(self.name, "input", i, a, n, False)
               for i, (a, n) in enumerate(zip(inputs, self.nnz_in, strict=True))]
        outs = [_address(self.name, "output", i, a, n, True)
                for i, (a, n) in enumerate(zip(outputs, self.nnz_out, strict=True))]
        self.call_addresses(ins, outs)


def _address(
    name: str, kind: str, i: int, a: npt.NDArray[np.float64] | None, n: int, write: bool
) -> int:
    if a is None:
        return 0
    if (
        not isinstance(a, np.ndarray)
        or a.dtype != np.float64
        or not a.flags.c_contiguous
        or a.size != n
        or (write and not a.flags.writeable)
    ):
        raise ModelError(
            f"{name} {kind} {i}: expected a C-contiguous{' writable' if write else ''} float64 "
            f"array of {n} values, got {type(a).__name__} "
            f"{getattr(a, 'dtype', '')} of size {getattr(a, 'size', '?')}"
        )
    return int(a.ctypes.data)
