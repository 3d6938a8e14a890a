"""welch_psd (cached ShortTimeFFT) is scipy.signal.welch (Hann, 50 %, density, mean)."""

import numpy as np
import pytest
from scipy.signal import welch

from rotorlab.signal.nonsync import welch_psd


@pytest.mark.parametrize(
    "shape, nper", [((2, 64000), 16384), ((2, 9000), 9000), ((3, 70001), 8192), ((9001,), 9001)]
)
def test_welch_psd_equals_scipy_welch(shape, nper):
    x = np.random.default_rng(3).standard_normal(shape)
    f1, p1 = welch(x, fs=20000.0, nperseg=nper, detrend=False, axis=-1)
    f2, p2 = welch_psd(x, 20000.0, nper)
    # same scipy computation in the same order: equal to rounding (1e-12 relative)
    np.testing.assert_allclose(f2, f1, rtol=0, atol=0)
    np.testing.assert_allclose(p2, p1, rtol=1e-12)
