"""rotorlab: rotordynamics test-rig correlation toolkit.

Importing :mod:`rotorlab` is cheap: it does not import matplotlib, pandas or
rerun. Subpackages mirror the data flow::

    io -> signal -> model / solve -> correlate -> viz / report

Public names listed in ``_LAZY`` are resolved on first attribute access.

BLAS threads: importing rotorlab limits BLAS to one thread per process (sweeps run in
processes; see :mod:`rotorlab._threads`); set ``ROTORLAB_BLAS_THREADS=N`` or
``ROTORLAB_BLAS_THREADS=default`` to choose otherwise.
"""

from __future__ import annotations

from rotorlab._lazy import lazy_attributes
from rotorlab._threads import pin_blas_threads

pin_blas_threads()

__version__ = "0.1.0"

# name -> "module:attribute"; resolved lazily by __getattr__ (PEP 562).
_LAZY: dict[str, str] = {
    "OrderTrack": "rotorlab.ordertrack:OrderTrack",
    "correlate": "rotorlab.correlate:",  # callable package: rotorlab.correlate(...)
    "RotorlabError": "rotorlab.errors:RotorlabError",
    "load_model": "rotorlab.model:load_model",
    "read_recording": "rotorlab.io:read_recording",
}


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())
