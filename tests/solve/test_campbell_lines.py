"""Campbell diagrams of periodic systems: continuous lines, sidebands only where defined.

Continuity criterion: between neighbouring grid speeds a drawn line moves by at most
``SLOPE_MAX`` rad/s per rad/s of speed. Physical lines move far slower (a sideband
``2 Omega - f`` at 2; the square-root locking at tongue edges and the veering of the
two modes below ~130 rpm measured <= 3.9 on laval2dof_aniso), while a swap between the
~70 and ~95 rad/s modes (or a jump of the Hill copy) is 25 rad/s or more per step:
24 rad/s per rad/s on a 10 rpm grid.
"""

from pathlib import Path

import numpy as np
import pytest

from rotorlab.model import load_model
from rotorlab.solve.campbell_diagram import campbell
from rotorlab.units import RPM_TO_RAD_S

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"
RPM = RPM_TO_RAD_S  # rad/s per rpm
SLOPE_MAX = 6.0


def _max_slope(res, top=np.inf):
    shown = res.shown()
    worst = 0.0
    for b in np.flatnonzero(res.mode_numbers > 0):
        f = shown[:, b].imag
        ok = np.isfinite(f[1:]) & np.isfinite(f[:-1]) & (f[1:] < top) & (f[:-1] < top)
        if ok.any():
            worst = max(
                worst, float(np.max(np.abs(np.diff(f))[ok] / np.diff(res.speeds_rad_s)[ok]))
            )
    return worst


def test_laval2dof_aniso_lines_are_continuous():
    res = campbell(load_model(MODELS / "laval2dof_aniso.toml"), np.arange(0, 1200.1, 10) * RPM)
    assert res.defined is not None
    assert _max_slope(res) <= SLOPE_MAX
    shown = res.shown()
    # the two modes (~70 and ~95 rad/s, Table F.2's rotor on anisotropic bearings) are one
    # line each from 0 to 600 rpm (below the first tongue): no swap, no gap
    low = res.speeds_rpm <= 600
    for lo, hi in ((60.0, 80.0), (85.0, 105.0)):
        inside = []
        for b in np.flatnonzero(res.mode_numbers > 0):
            f = shown[low, b].imag
            fin = np.isfinite(f)
            if fin.sum() >= 0.9 * f.size and np.all((f[fin] > lo) & (f[fin] < hi)):
                inside.append(b)
        assert len(inside) == 1, (lo, hi)
    # sidebands: only where they exist (2 Omega above the parent line), each 2 Omega - f
    side = res.whirl == "sideband"
    f = np.where(side, shown.imag, np.nan)
    two = 2 * res.speeds_rad_s[:, None]
    assert np.all(
        (f[np.isfinite(f)] > 0) & (f[np.isfinite(f)] < two.repeat(f.shape[1], 1)[np.isfinite(f)])
    )
    assert not np.any(np.isfinite(f[res.speeds_rpm < 330]))  # 2 Omega < 70 rad/s: none


@pytest.mark.slow
def test_fe_laval_aniso_lines_are_continuous():
    # F.2-type FE rotor (6 s), Hill auto U: before, the basic-copy choice jumped near 220 and
    # 360 rpm (the ~285 and ~420 rad/s modes) -- a 10 rpm grid across both
    res = campbell(load_model(MODELS / "laval_aniso.toml"), np.arange(180, 400.1, 10) * RPM)
    assert _max_slope(res, top=500.0) <= SLOPE_MAX


def test_below_masks_with_complex_nan():
    # the plot's frequency limit: points above it must vanish, not fall to 0 rad/s (a real
    # NaN in a complex array keeps Im = 0: the vertical strokes above 1000 rpm on FE models)
    res = campbell(load_model(MODELS / "laval2dof_aniso.toml"), np.arange(0, 400.1, 50) * RPM)
    low = res.below(80.0)
    f = low.eigenvalues.imag
    assert np.all(np.isnan(f) | (f <= 80.0))
    assert not np.any(np.isfinite(low.shown().imag) & (low.shown().imag == 0.0))
    assert np.all(~low.defined | np.isfinite(low.eigenvalues))
