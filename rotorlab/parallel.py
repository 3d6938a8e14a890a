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

    def map(
        self,
        fn: Callable[[Any], Any],
        iterable: Iterable[Any],
        *,
        progress: Callable[[int], None] | None = None,
    ) -> list[Any]:
        """Apply ``fn`` to every item, in order (``progress(1)`` after each)."""
        out = []
        for x in iterable:
            out.append(fn(x))
            if progress is not None:
                progress(1)
        return out

    def shutdown(self) -> None:
        """Nothing to release."""

    def __enter__(self) -> SerialExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()


class ProcessExecutor:
    """A ``multiprocessing`` pool with the spawn start method, chunked.

    Worker processes ignore SIGINT: Ctrl-C reaches the calling process only, and
    leaving the context manager on an exception (e.g. ``KeyboardInterrupt``)
    terminates the workers at once instead of waiting for their running tasks.
    Warnings raised in a worker are re-issued in the calling process (after the
    item's result arrives), so ``warnings.catch_warnings`` there sees them.

    Parameters
    ----------
    workers
        Number of worker processes.
    chunksize
        Items per task; default: about four chunks per worker.
    """

    kind = "process"

    def __init__(self, workers: int, *, chunksize: int | None = None) -> None:
        import multiprocessing
        import signal
        import threading

        self.workers = int(workers)
        self.chunksize = chunksize
        # ignored while the workers start, so that a Ctrl-C (sent to the whole process
        # group by a terminal) cannot interrupt their start-up either
        main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:
            self._pool = multiprocessing.get_context("spawn").Pool(
                self.workers, initializer=_ignore_sigint
            )
        finally:
            if main:
                signal.signal(signal.SIGINT, previous)

    def map(
        self,
        fn: Callable[[Any], Any],
        iterable: Iterable[Any],
        *,
        progress: Callable[[int], None] | None = None,
    ) -> list[Any]:
        """Apply ``fn`` to every item in the worker processes; results in input order.

        ``progress(1)`` is called as each result arrives (in input order).
        """
        import functools

        items = list(iterable)
        if not items:
            return []
        chunk = self.chunksize or max(1, math.ceil(len(items) / (4 * self.workers)))
        out: list[Any] = []
        for result, caught in self._pool.imap(
            functools.partial(_call_keeping_warnings, fn), items, chunksize=chunk
        ):
            _reissue(caught)
            out.append(result)
            if progress is not None:
                progress(1)
        return out

    def shutdown(self, *, terminate: bool = False) -> None:
        """Stop the worker processes (``terminate``: without waiting for running tasks)."""
        if terminate:
            self._pool.terminate()
        else:
            self._pool.close()
        self._pool.join()

    def __enter__(self) -> ProcessExecutor:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        self.shutdown(terminate=exc_type is not None)


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C is the parent's to handle."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _call_keeping_warnings(fn: Callable[[Any], Any], item: Any) -> tuple[Any, list[tuple]]:
    """``fn(item)`` and the warnings it raised, as picklable tuples."""
    from rotorlab._warnings import recorded_warnings

    with recorded_warnings() as caught:
        result = fn(item)
    return result, [(w.message, w.category, w.filename, w.lineno) for w in caught]


def _reissue(caught: list[tuple]) -> None:
    import warnings

    for message, category, filename, lineno in caught:
        warnings.warn_explicit(message, category, filename, lineno)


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

    def map(
        self,
        fn: Callable[[Any], Any],
        iterable: Iterable[Any],
        *,
        progress: Callable[[int], None] | None = None,
    ) -> list[Any]:
        """Apply ``fn`` to every item on the cluster; results in input order.

        ``progress(n)`` is called as each batch of ``n`` items arrives.
        """
        items = list(iterable)
        if not items:
            return []
        batch = self.batch or max(1, math.ceil(len(items) / (4 * self.workers)))
        chunks = [items[i : i + batch] for i in range(0, len(items), batch)]
        futures = self.client.map(_apply_chunk, [fn] * len(chunks), chunks, pure=False)
        out: list[Any] = []
        for future in futures:
            part = future.result()
            out.extend(part)
            if progress is not None:
                progress(len(part))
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


def map_items(
    executor: Any,
    fn: Callable[[Any], Any],
    items: Iterable[Any],
    *,
    progress: Callable[[int], None] | None = None,
    size: Callable[[Any], int] | None = None,
) -> list[Any]:
    """``fn`` over ``items`` on any executor, results in input order, with progress.

    Parameters
    ----------
    executor
        None (serial, in this process), an executor of this module, anything with
        ``.map(fn, iterable)`` or with ``.submit(fn, item)`` (``concurrent.futures``).
    progress
        Called with ``size(item)`` (default 1) as items finish (an executor whose
        ``map`` takes no ``progress=`` reports once, at the end).
    size
        Weight of an item for ``progress`` (e.g. ``len`` of a chunk of speeds).

    Raises
    ------
    RotorlabError
        When ``executor`` has neither ``.map`` nor ``.submit``.
    """
    import inspect

    items = list(items)
    weights = [1 if size is None else int(size(x)) for x in items]

    def report(n: int) -> None:
        if progress is not None:
            progress(n)

    if executor is None:
        out = []
        for x, n in zip(items, weights, strict=True):
            out.append(fn(x))
            report(n)
        return out
    if hasattr(executor, "map"):
        if progress is None:
            return list(executor.map(fn, items))
        try:
            takes = "progress" in inspect.signature(executor.map).parameters
        except (TypeError, ValueError):
            takes = False
        if not takes:
            out = list(executor.map(fn, items))
            report(sum(weights))
            return out
        done = [0]

        def advance(k: int) -> None:
            report(sum(weights[done[0] : done[0] + k]))
            done[0] += k

        return list(executor.map(fn, items, progress=advance))
    if hasattr(executor, "submit"):
        futures = [executor.submit(fn, x) for x in items]
        out = []
        for f, n in zip(futures, weights, strict=True):
            out.append(f.result())
            report(n)
        return out
    from rotorlab.errors import RotorlabError

    raise RotorlabError(
        f"executor {type(executor).__name__} has neither .map nor .submit", key="executor"
    )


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
        try:
            from distributed import Client
        except ModuleNotFoundError as exc:
            if exc.name is None or exc.name.split(".")[0] != "distributed":
                raise
            from rotorlab.errors import RotorlabError

            raise RotorlabError(
                f"a Dask scheduler ({dask_scheduler}) needs the 'distributed' package, which is "
                "not installed: install rotorlab's dask extra (pip install '.[dask]' in a "
                "rotorlab checkout, or pip install 'dask[distributed]')",
                key="dask_scheduler",
            ) from None
        return DaskExecutor(Client(dask_scheduler), batch=chunksize, owns_client=True)
    if workers is None or workers == 0:
        workers = os.cpu_count() or 1
    if workers < 0:
        raise ValueError(f"workers must be >= 0, got {workers}")
    if workers == 1:
        return SerialExecutor()
    return ProcessExecutor(workers, chunksize=chunksize)
