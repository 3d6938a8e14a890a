"""Campbell lines at low speed: one mode is one branch, not a hand-over between copies.

At low speed a mode's energy spreads over its copies ``lambda + j 2 u Omega``; tracked
from low speed only, a branch could start on the copy one harmonic below (``418 - 2
Omega`` on laval_aniso, a descending fragment 402 -> 385 rad/s over 70-160 rpm) and hand
over to the mode's own line when that copy's share fell below ``LINE_SHARE_MIN``.

Criterion (a hand-over by a copy jump): a drawn branch that ends at a grid speed while
another starts at the next one, the new start lying within ``TOL`` of the old end
shifted by ``2 u Omega`` (``u = +-1, +-2``). A physical line moves by at most ~4 rad/s
per rad/s (tests/solve/test_campbell_lines.py), 3.1 rad/s over a 7.5 rpm step, while
``2 Omega >= 25 rad/s`` above 120 rpm: ``TOL = 0.25 * 2 Omega`` separates a copy jump
from a gap in one line. Checked over 120-330 rpm (below 120 rpm the 418 rad/s line holds less
than 20 % of the mode's energy, is not drawn, and only the spread copies are; at 345-360
rpm the ~427 and ~283 rad/s modes are ``4 Omega`` apart and veer, a hand-over between two
modes, not copies) and below 500 rad/s (the modes the diagram is read for; the ~1000
rad/s modes above are spread at these speeds too).
"""

from pathlib import Path

import numpy as np
import pytest

from rotorlab.errors import ConvergenceWarning
from rotorlab.model import load_model
from rotorlab.solve.campbell_diagram import campbell
from rotorlab.units import RPM_TO_RAD_S

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"


def _copy_handovers(res, *, rpm_min, rpm_max, f_max):
    shown = res.shown()
    w = res.speeds_rad_s
    side = np.any(res.whirl == "sideband", axis=0)
    lines = np.flatnonzero((res.mode_numbers > 0) & ~side)
    d = np.isfinite(shown)
    out = []
    for s in np.flatnonzero((res.speeds_rpm >= rpm_min) & (res.speeds_rpm <= rpm_max)):
        for b in lines:
            if not d[s, b] or d[s - 1, b] or shown[s, b].imag > f_max:
                continue
            for a in lines:
                if a == b or not d[s - 1, a] or d[s, a]:
                    continue
                jump = shown[s, b].imag - shown[s - 1, a].imag
                u = round(jump / (2 * w[s]))
                if 1 <= abs(u) <= 2 and abs(jump - 2 * u * w[s]) < 0.25 * 2 * w[s]:
                    out.append((float(res.speeds_rpm[s]), float(shown[s - 1, a].imag), u))
    return out


def test_laval_aniso_low_speed_lines_are_not_copies():
    # FE rotor of Appendix F.1 (reduced sweep): before, the ~418 rad/s mode was drawn as
    # a descending fragment (its copy one harmonic below) up to 157.5 rpm, then jumped
    # 386 -> 418 rad/s into a new branch
    # below ~70 rpm the higher modes are not converged by U = 10 and are left out, with a warning
    with pytest.warns(ConvergenceWarning, match="not reported"):
        res = campbell(
            load_model(MODELS / "laval_aniso.toml"), np.arange(0, 400.1, 7.5) * RPM_TO_RAD_S
        )
    assert _copy_handovers(res, rpm_min=120.0, rpm_max=330.0, f_max=500.0) == []
    # and that mode is one drawn branch from 120 rpm up to the veering with the ~285 rad/s
    # mode near 217.5 rpm (420 - 6 Omega = 284.6 rad/s there: the exponent's energy moves
    # to that copy for one grid speed)
    shown = res.shown()
    band = (res.speeds_rpm >= 120.0) & (res.speeds_rpm <= 210.0)
    inside = [
        b
        for b in np.flatnonzero(res.mode_numbers > 0)
        if np.all((shown[band, b].imag > 410.0) & (shown[band, b].imag < 440.0))
    ]
    assert len(inside) == 1
