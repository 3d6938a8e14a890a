"""Test-wide settings.

BLAS threads: the machine has 2 cores and several tests run process pools; a
multi-threaded OpenBLAS under that load was measured 10-20x slower on
eigenproblems (280x280 complex eig: 10.8 s with 2 threads vs 0.46 s with 1 on a
loaded machine). Importing rotorlab applies its BLAS thread policy (one thread per
process unless the caller chose otherwise; rotorlab._threads) — here before numpy is
first imported, so the worker processes inherit it.
"""

import rotorlab  # noqa: F401
