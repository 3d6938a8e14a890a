"""Executors for parameter sweeps and charts: serial, process pool, Dask distributed.

Every executor returned by :func:`get_executor` has ``.map(fn, iterable) -> list``
(results in input order) and ``.shutdown()``, and is a context manager. ``fn``
and the items must be picklable for the process and Dask executors (use
module-level functions and plain data).

Examples
--------
>>> from rotorlab.parallel import get_executor
>>> with get_executor(workers=1) as ex:
...     ex.map(abs, [-1, 2, -3])
[1, 2, 3]
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable
from typing import Any


class SerialExecutor:
    """Runs everything in the calling process (the default)."""

    workers = 1
    kind = "serial"

    def map(self, fn: Callable[[Any], Any], iterable: Iterable[Any]) -> list[Any]:
        """Apply ``fn`` to every item, in order."""
        return [fn(x) for x in iterable]

    def shutdown(self) -> None:
        """Nothing to release."""

    def __enter__(self) -> SerialExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()


class ProcessExecutor:
    """``concurrent.futures.ProcessPoolExecutor`` with the spawn start method, chunked.

    Parameters
    ----------
    workers
        Number of worker processes.
    chunksize
        Items per task; default: about four chunks per worker.
    """

    kind = "process"

    def __init__(self, workers: int, *, chunksize: int | None = None) -> None:
        import concurrent.futures
        import multiprocessing

        self.workers = int(workers)
        self.chunksize = chunksize
        self._pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=self.workers, mp_context=multiprocessing.get_context("spawn")
        )

    def map(self, fn: Callable[[Any], Any], iterable: Iterable[Any]) -> list[Any]:
        """Apply ``fn`` to every item in the worker processes; results in input order."""
        items = list(iterable)
        if not items:
            return []
        chunk = self.chunksize or max(1, math.ceil(len(items) / (4 * self.workers)))
        return list(self._pool.map(fn, items, chunksize=chunk))

    def shutdown(self) -> None:
        """Stop the worker processes."""
        self._pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> ProcessExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()


class DaskExecutor:
    """Adapter of a ``distributed.Client``: ``client.map`` then ``client.gather``.

    Parameters
    ----------
    client
        A connected ``distributed.Client`` (not closed by :meth:`shutdown` unless
        this adapter created it from an address).
    batch
        Items per Dask task (small tasks carry scheduler overhead).
    """

    kind = "dask"

    def __init__(self, client: Any, *, batch: int | None = None, owns_client: bool = False) -> None:
        self.client = client
        self.batch = batch
        self._owns = owns_client
        try:
            self.workers = max(1, len(client.scheduler_info().get("workers", {})))
        except Exception:  # pragma: no cover - info is optional
            self.workers = 1

    def map(self, fn: Callable[[Any], Any], iterable: Iterable[Any]) -> list[Any]:
        """Apply ``fn`` to every item on the cluster; results in input order."""
        items = list(iterable)
        if not items:
            return []
        batch = self.batch or max(1, math.ceil(len(items) / (4 * self.workers)))
        chunks = [items[i : i + batch] for i in range(0, len(items), batch)]
        futures = self.client.map(_apply_chunk, [fn] * len(chunks), chunks, pure=False)
        out: list[Any] = []
        for part in self.client.gather(futures):
            out.extend(part)
        return out

    def shutdown(self) -> None:
        """Close the client if this adapter opened it."""
        if self._owns:
            self.client.close()

    def __enter__(self) -> DaskExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()


def _apply_chunk(fn: Callable[[Any], Any], chunk: list[Any]) -> list[Any]:
    return [fn(x) for x in chunk]


def get_executor(
    *,
    workers: int | None = 1,
    dask_client: Any = None,
    dask_scheduler: str | None = None,
    chunksize: int | None = None,
) -> SerialExecutor | ProcessExecutor | DaskExecutor:
    """Choose an executor.

    Parameters
    ----------
    workers
        1 (default): serial. N > 1: a spawn process pool of N workers. 0 or ``None``:
        one worker per CPU (``os.cpu_count()``).
    dask_client
        A ``distributed.Client``; takes precedence over ``workers``.
    dask_scheduler
        Address of a Dask scheduler (``tcp://host:8786``); a client is opened
        (and closed by ``shutdown``).
    chunksize
        Items per task for the process / Dask executors.

    Returns
    -------
    SerialExecutor | ProcessExecutor | DaskExecutor
    """
    if dask_client is not None:
        return DaskExecutor(dask_client, batch=chunksize)
    if dask_scheduler:
        from distributed import Client

        return DaskExecutor(Client(dask_scheduler), batch=chunksize, owns_client=True)
    if workers is None or workers == 0:
        workers = os.cpu_count() or 1
    if workers < 0:
        raise ValueError(f"workers must be >= 0, got {workers}")
    if workers == 1:
        return SerialExecutor()
    return ProcessExecutor(workers, chunksize=chunksize)
