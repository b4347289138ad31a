"""Executors that fly a study's drops: a local process pool, or a Dask distributed cluster.

The runner takes any :class:`concurrent.futures.Executor`. :func:`open_executor` turns the
command line's ``--workers K`` and ``--executor SPEC`` into one:

* ``process`` (default): a :class:`~concurrent.futures.ProcessPoolExecutor` of ``K`` workers
  started with ``spawn`` (no state inherited from the parent; each worker builds the vehicle
  model once and keeps it);
* ``serial``: the drops run one after the other in this process (``K`` is ignored);
* ``dask://HOST:PORT``: the ``concurrent.futures`` face of a Dask ``Client`` connected to a
  running scheduler (``dask scheduler`` plus ``dask worker`` processes that can import
  ``mpc_parafoil``); needs the optional extra ``dask``.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any, TypeVar

from mpc_parafoil.errors import StudyError

__all__ = ["SerialExecutor", "open_executor"]

T = TypeVar("T")


class SerialExecutor(Executor):
    """Runs each submitted call at once, in the calling process (for tests and replays)."""

    def submit(self, fn: Callable[..., T], /, *args: Any, **kwargs: Any) -> Future[T]:
        """Call ``fn(*args, **kwargs)`` now and return a finished future."""
        future: Future[T] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # handed back through the future, as any executor does
            future.set_exception(exc)
        return future


@contextmanager
def open_executor(spec: str = "process", workers: int = 1) -> Iterator[Executor]:
    """An executor for ``spec``, shut down on leaving the context.

    Parameters
    ----------
    spec : str
        ``process``, ``serial`` or ``dask://HOST:PORT`` (module docstring).
    workers : int
        Processes of the pool (``process`` only), >= 1.

    Yields
    ------
    concurrent.futures.Executor

    Raises
    ------
    StudyError
        If ``spec`` is none of these, ``workers < 1``, Dask is not installed or its scheduler
        cannot be reached.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise StudyError(f"--workers: expected an integer >= 1, got {workers!r}")
    if spec == "serial":
        yield SerialExecutor()
        return
    if spec == "process":
        pool = ProcessPoolExecutor(max_workers=workers,
                                   mp_context=multiprocessing.get_context("spawn"))
        try:
            yield pool
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    if spec.startswith("dask://"):
        address = spec[len("dask://"):]
        if not address:
            raise StudyError(f"--executor: expected dask://HOST:PORT, got {spec!r}")
        try:
            from distributed import Client
        except ImportError as exc:
            raise StudyError("--executor dask://...: expected Dask installed (pip install "
                             "'mpc_parafoil[dask]'), got no module 'distributed'") from exc
        try:
            client = Client(f"tcp://{address}", timeout=10)
        except (OSError, TimeoutError) as exc:
            raise StudyError(f"--executor: expected a Dask scheduler at tcp://{address}, got "
                             f"{type(exc).__name__}: {exc}") from exc
        try:
            yield client.get_executor(pure=False)
        finally:
            client.close()
        return
    raise StudyError(f"--executor: expected 'process', 'serial' or dask://HOST:PORT, "
                     f"got {spec!r}")
