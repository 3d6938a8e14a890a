"""Windowed reading of a recording with a read-ahead worker thread."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from rotorlab.io import Recording, Signal

__all__ = ["read_ahead"]


def read_ahead(
    recording: Recording,
    probes: Sequence[str],
    spans_s: Sequence[tuple[float, float] | None],
    *,
    prefetch: bool = True,
) -> Iterator[dict[str, Signal]]:
    """Samples of ``probes`` in each time span, one window after the other.

    Parameters
    ----------
    recording
        The recording (:meth:`~rotorlab.io.Recording.read_many` is called once per span).
    probes
        Probe names.
    spans_s
        ``(t_start, t_stop)`` in seconds per window, or ``None`` for a window with
        nothing to read (an empty dict is yielded for it).
    prefetch
        Read the next window in a worker thread while the caller processes the current
        one (decompression and numpy release the GIL, so reading and computing
        overlap when a core is free). At most two windows are held.

    Yields
    ------
    dict of str to Signal
        The window's signals, in the order of ``spans_s``.
    """
    names = list(probes)

    def read(span):
        if span is None:
            return {}
        return recording.read_many(names, t_start=span[0], t_stop=span[1])

    if not prefetch or len(spans_s) < 2:
        for span in spans_s:
            yield read(span)
        return
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="rotorlab-read") as pool:
        fut = pool.submit(read, spans_s[0])
        for i in range(len(spans_s)):
            sigs = fut.result()
            if i + 1 < len(spans_s):
                fut = pool.submit(read, spans_s[i + 1])
            yield sigs
            del sigs
