"""Test-wide settings.

BLAS threads: the machine has 2 cores and several tests run process pools; a
multi-threaded OpenBLAS under that load was measured 10-20x slower on
eigenproblems (280x280 complex eig: 10.8 s with 2 threads vs 0.46 s with 1 on a
loaded machine). Pin one BLAS thread per process unless the caller chose otherwise.
This must happen before numpy is first imported.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
