"""Executors: serial, spawn process pool, Dask distributed (real in-process cluster)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorlab.parallel import DaskExecutor, ProcessExecutor, SerialExecutor, get_executor


def _growth_at(rpm: float) -> float:
    # a real Hill evaluation (module level so that it pickles for the process pool / Dask)
    from rotorlab.model.laval_periodic import LavalParameters, laval_periodic_system
    from rotorlab.solve.hill import eigen_hill

    p = LavalParameters(mass_kg=2.125, k_eta_s=22242.3, k_zeta_s=16000.0, k_yb=11.52e3, k_zb=93.3e6)
    sysm = laval_periodic_system(p, frame="fixed", stiffness="linearized")
    return eigen_hill(sysm, rpm * math.pi / 30, harmonics=1, criterion="max_real").max_growth


RPMS = [300.0, 328.0, 620.0, 700.0, 760.0, 900.0, 1000.0]


def test_serial_is_default_and_ordered():
    ex = get_executor()
    assert isinstance(ex, SerialExecutor)
    assert ex.map(abs, [-3, 1, -2]) == [3, 1, 2]


@pytest.mark.slow  # 5 s on a loaded 2-core machine
def test_process_pool_matches_serial_exactly():
    # identical code, identical inputs -> bit-identical floats, in input order
    serial = [_growth_at(r) for r in RPMS]
    with get_executor(workers=2, chunksize=2) as ex:
        assert isinstance(ex, ProcessExecutor)
        assert ex.map(_growth_at, RPMS) == serial
        assert ex.map(_growth_at, []) == []
    assert max(serial) > 1.0  # the list crosses unstable ranges, so the comparison is not trivial


def test_dask_client_matches_serial_exactly():
    import distributed  # installed with the test extra (dask[distributed])

    serial = [_growth_at(r) for r in RPMS]
    with distributed.Client(
        processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None
    ) as client:
        ex = get_executor(dask_client=client, chunksize=3)
        assert isinstance(ex, DaskExecutor)
        out = ex.map(_growth_at, RPMS)
        ex.shutdown()  # must not close a client it did not open
        assert client.status == "running"
    np.testing.assert_array_equal(out, serial)


def test_bad_worker_count():
    with pytest.raises(ValueError, match="workers"):
        get_executor(workers=-2)
