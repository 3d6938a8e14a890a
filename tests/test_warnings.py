"""Warnings recorded in two threads at once stay with the thread that raised them."""

from __future__ import annotations

import threading
import time
import warnings

from rotorlab import _warnings
from rotorlab._warnings import recorded_warnings


def _two_threads() -> dict[str, list[str]]:
    a_in, b_trying = threading.Event(), threading.Event()
    out: dict[str, list[str]] = {}

    def a() -> None:
        with recorded_warnings() as caught:
            a_in.set()
            b_trying.wait(2.0)
            time.sleep(0.05)  # without the lock, B is inside its block by now
            warnings.warn("from A", UserWarning, stacklevel=1)
        out["a"] = [str(w.message) for w in caught]

    def b() -> None:
        a_in.wait(5.0)
        b_trying.set()
        with recorded_warnings() as caught:
            time.sleep(0.3)  # A leaves its block meanwhile (without the lock: restores the filters)
            warnings.warn("from B", UserWarning, stacklevel=1)
        out["b"] = [str(w.message) for w in caught]

    threads = [threading.Thread(target=a), threading.Thread(target=b)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10.0)
    return out


def test_each_thread_records_its_own_warnings():
    assert _two_threads() == {"a": ["from A"], "b": ["from B"]}


def test_without_the_lock_the_warnings_are_swapped(monkeypatch):
    # the failure the lock prevents (a threaded Dask worker correlating two recordings counted
    # one recording's warning in the other's report): shows that the test above can fail
    import contextlib

    monkeypatch.setattr(_warnings, "_LOCK", contextlib.nullcontext())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # B's warning escapes to the outer filters: keep quiet
        out = _two_threads()
    assert out != {"a": ["from A"], "b": ["from B"]}
    assert out["a"] == []  # A's warning went into B's record
