"""Recording the warnings of one block of code, safely when threads run such blocks at once.

``warnings.catch_warnings`` swaps the process-global filter list and ``showwarning`` (Python
< 3.14): two threads recording at once lose or swap each other's warnings (seen with a
threaded Dask worker correlating two recordings: one report counted the other's warning).
Every recording block of rotorlab goes through :func:`recorded_warnings`, which holds one
re-entrant lock for the block's duration, so blocks in different threads of one process run
one after the other (worker processes are unaffected).
"""

from __future__ import annotations

import contextlib
import threading
import warnings
from collections.abc import Iterator

_LOCK = threading.RLock()


@contextlib.contextmanager
def recorded_warnings() -> Iterator[list[warnings.WarningMessage]]:
    """``warnings.catch_warnings(record=True)`` with ``simplefilter("always")``, serialised
    across threads (re-entrant: nested blocks in one thread are fine)."""
    with _LOCK, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield caught
