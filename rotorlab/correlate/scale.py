"""Speed-scale fit: the factor ``f`` with ``N_meas ~ f * N_pred`` over paired resonances.

Weighted least squares with the measured uncertainties ``sigma_i`` (floor 0.1 rpm):
``f = sum(m p / s^2) / sum(p^2 / s^2)``; its standard error is ``1 / sqrt(sum(p^2 / s^2))``
scaled by ``sqrt(chi^2 / (n - 1))`` when that is larger than 1 (scatter beyond the
stated uncertainties). If the modes' masses are right, the stiffness that would move the
predicted resonances onto the measured ones is ``f^2`` times the model's (natural
frequencies scale with the square root of stiffness).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rotorlab.correlate.result import ResonancePair, SpeedScaleFit


def speed_scale(pairs: Sequence[ResonancePair], *, floor_rpm: float = 0.1) -> SpeedScaleFit | None:
    """Fit the speed scale over the ``"paired"`` pairs; ``None`` without any pair."""
    used = [p for p in pairs if p.status == "paired"]
    if not used:
        return None
    m = np.array([p.measured.speed_rpm for p in used])
    pr = np.array([p.predicted.speed_rpm for p in used])
    s = np.array(
        [
            max(p.measured.uncertainty_rpm, floor_rpm)
            if math.isfinite(p.measured.uncertainty_rpm)
            else 1.0
            for p in used
        ]
    )
    w = 1.0 / s**2
    f = float(np.sum(w * m * pr) / np.sum(w * pr**2))
    std = 1.0 / math.sqrt(float(np.sum(w * pr**2)))
    if len(used) > 1:
        chi2 = float(np.sum(w * (m - f * pr) ** 2)) / (len(used) - 1)
        std *= max(1.0, math.sqrt(chi2))
    return SpeedScaleFit(
        factor=f,
        std=std,
        n_pairs=len(used),
        stiffness_factor=f * f,
        stiffness_factor_std=2.0 * f * std,
    )
