"""rotorlab's BLAS thread policy holds for the Python API, whatever the import order."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from rotorlab._threads import BLAS_VARIABLES

PROBE = (
    "import json, threadpoolctl; "
    "print(json.dumps(sorted({d['num_threads'] for d in threadpoolctl.threadpool_info() "
    "if d['user_api'] == 'blas'})))"
)


def _threads(code: str, **env: str) -> list[int]:
    clean = {k: v for k, v in os.environ.items() if k not in BLAS_VARIABLES}
    clean.pop("ROTORLAB_BLAS_THREADS", None)
    clean.update(env)
    out = subprocess.run(
        [sys.executable, "-c", f"{code}; {PROBE}"],
        capture_output=True,
        text=True,
        env=clean,
        timeout=120,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


needs_2_cores = pytest.mark.skipif(
    (os.cpu_count() or 1) < 2, reason="BLAS defaults to one thread on a 1-core machine"
)


@needs_2_cores
def test_numpy_alone_uses_more_than_one_thread():
    # the baseline: without rotorlab the policy under test would make no difference
    assert max(_threads("import numpy")) > 1


@pytest.mark.parametrize("code", ["import rotorlab, numpy", "import numpy, rotorlab"])
def test_import_rotorlab_pins_one_thread_before_or_after_numpy(code):
    assert _threads(code) == [1]


@needs_2_cores
def test_policy_is_overridable():
    assert max(_threads("import rotorlab, numpy", ROTORLAB_BLAS_THREADS="default")) > 1
    assert _threads("import rotorlab, numpy", OPENBLAS_NUM_THREADS="2") == [2]
    assert _threads("import numpy, rotorlab", ROTORLAB_BLAS_THREADS="2") == [2]
