"""BLAS thread policy of rotorlab (the Python API and the CLI alike).

rotorlab's sweeps are many small dense eigenproblems, parallelised over speeds with
processes. A multi-threaded BLAS on top oversubscribes small machines: on 2 cores
under load, eigenproblems were measured 10-20x slower with 2 BLAS threads than with
one. So ``import rotorlab`` limits BLAS to one thread per process:

* ``ROTORLAB_BLAS_THREADS`` unset: one thread, unless the user already set
  ``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS`` or ``MKL_NUM_THREADS`` (then those rule);
* ``ROTORLAB_BLAS_THREADS=N``: N threads (overrides those variables);
* ``ROTORLAB_BLAS_THREADS=default``: leave BLAS alone.

Before numpy is imported this sets the environment variables (inherited by worker
processes); after, it applies the limit to the loaded BLAS with threadpoolctl.
"""

from __future__ import annotations

import os
import sys
import warnings

#: Environment variables read by OpenBLAS, OpenMP and MKL.
BLAS_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def blas_thread_target() -> int | None:
    """Threads rotorlab asks BLAS for, or ``None`` to leave BLAS alone (see module doc)."""
    raw = os.environ.get("ROTORLAB_BLAS_THREADS", "").strip()
    if raw.lower() == "default":
        return None
    if raw:
        try:
            n = int(raw)
            if n < 1:
                raise ValueError
            return n
        except ValueError:
            warnings.warn(
                f"ROTORLAB_BLAS_THREADS={raw!r}: expected a positive integer or 'default'; using 1",
                RuntimeWarning,
                stacklevel=2,
            )
            return 1
    if any(os.environ.get(v) for v in BLAS_VARIABLES):
        return None  # the user chose; respect it
    return 1


def pin_blas_threads() -> int | None:
    """Apply the policy to this process; returns the thread count set (``None``: untouched)."""
    n = blas_thread_target()
    if n is None:
        return None
    explicit = bool(os.environ.get("ROTORLAB_BLAS_THREADS", "").strip())
    for var in BLAS_VARIABLES:
        if explicit:
            os.environ[var] = str(n)
        else:
            os.environ.setdefault(var, str(n))
    if "numpy" in sys.modules:  # too late for the variables: limit the loaded library
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=n, user_api="blas")
    return n
