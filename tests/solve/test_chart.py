"""Stability charts (figures 4.10-4.14 style) against closed forms and across executors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorlab.errors import RotorlabError
from rotorlab.parallel import get_executor
from rotorlab.solve.chart import ChartResult, chart_system, compute_chart

SPEEDS = np.linspace(0.5, 1.5, 41)


def _isotropic_closed_form(ratio: float, mu_s: float, D: float, W: np.ndarray) -> np.ndarray:
    """Unstable mask for mu_b = 0 (isotropic bearings): constant in the rotating frame.

    Series stiffnesses k_i,bs = k0b k_i / (k0b + k_i) (eq. 3.23 with 2 k_b = k0b), then the
    damped Laval criterion eq. (4.19) with omega_av, mu of the series system and
    D' = d / (2 m omega_av,bs) = D / omega_av,bs (the chart's D refers to the shaft's omega_av = 1).
    """
    ke, kz = 1 + mu_s, 1 - mu_s
    ke, kz = ratio * ke / (ratio + ke), ratio * kz / (ratio + kz)
    wav2 = 0.5 * (ke + kz)
    mu = (ke - kz) / (ke + kz)
    Dp = D / math.sqrt(wav2)
    return wav2**2 * (1 - mu**2) - 2 * wav2 * W**2 + 4 * Dp**2 * wav2 * W**2 + W**4 < 0


def test_isotropic_bearing_slices_match_closed_form():
    # mu_b = 0 slices, undamped and damped, three stiffness ratios. Every grid point away
    # from a closed-form edge (|criterion| small: within 2e-3 in speed ratio) must be
    # classified like the closed form: the chart is Hill in the fixed frame (periodic there),
    # the closed form is the constant rotating-frame problem, so this is an independent check.
    res = compute_chart(
        mu_s=[0.1, 0.3],
        mu_b=[0.0],
        speed_ratio=SPEEDS,
        stiffness_ratio=[10.0, 1.0, 0.1],
        damping=[0.0, 0.05],
    )
    assert res.growth.shape == (3, 2, 1, 2, SPEEDS.size)
    n_checked = 0
    for i, ratio in enumerate(res.stiffness_ratio):
        for j, D in enumerate(res.damping):
            for k, mus in enumerate(res.mu_s):
                ref = _isotropic_closed_form(ratio, mus, D, SPEEDS)
                near = _isotropic_closed_form(
                    ratio, mus, D, SPEEDS * (1 + 2e-3)
                ) != _isotropic_closed_form(ratio, mus, D, SPEEDS * (1 - 2e-3))
                got = res.unstable[i, j, 0, k]
                assert np.array_equal(got[~near], ref[~near]), (ratio, D, mus)
                n_checked += int(ref[~near].sum())
    assert n_checked > 20  # plenty of unstable points were compared


def test_circular_shaft_on_anisotropic_bearings_is_stable():
    # mu_s = 0: constant coefficients in the fixed frame, conservative -> never unstable
    res = compute_chart(
        mu_s=[0.0], mu_b=[0.3, 0.8], speed_ratio=SPEEDS, stiffness_ratio=[1.0], damping=[0.0]
    )
    assert not res.unstable.any()
    assert np.max(np.abs(res.growth)) < 1e-8


def test_damping_shrinks_the_unstable_region_and_bearing_anisotropy_splits_it():
    # Thesis figures 4.11 / 4.13: damping only stabilizes; with mu_b > 0 more than one zone.
    res = compute_chart(
        mu_s=[0.2],
        mu_b=[0.75],
        speed_ratio=np.linspace(0.2, 1.6, 141),
        stiffness_ratio=[1.0],
        damping=[0.0, 0.02],
    )
    und, damped = res.unstable[0, 0, 0, 0], res.unstable[0, 1, 0, 0]
    assert und.sum() > damped.sum() > 0
    assert not np.any(damped & ~und)
    zones = np.count_nonzero(np.diff(und.astype(int)) == 1)
    assert zones >= 2


@pytest.mark.slow
def test_process_pool_gives_the_same_chart():
    kw = dict(
        mu_s=[0.1, 0.3], mu_b=[0.5], speed_ratio=SPEEDS[::4], stiffness_ratio=[1.0], damping=[0.0]
    )
    a = compute_chart(**kw)
    with get_executor(workers=2) as ex:
        b = compute_chart(**kw, executor=ex, batches=2)
    np.testing.assert_array_equal(a.growth, b.growth)


def test_save_load_and_dataframe(tmp_path):
    res = compute_chart(
        mu_s=[0.2],
        mu_b=[0.0, 0.5],
        speed_ratio=SPEEDS[::8],
        stiffness_ratio=[10.0],
        stiffness="linearized",
    )
    p = res.save(tmp_path / "chart.npz")
    back = ChartResult.load(p)
    np.testing.assert_array_equal(back.growth, res.growth)
    assert back.info["stiffness"] == "linearized"
    df = res.to_dataframe()
    assert list(df.columns[:5]) == ["k0b_over_k0s", "damping_ratio", "mu_b", "mu_s", "speed_ratio"]
    assert len(df) == res.growth.size
    csv = res.save(tmp_path / "chart.csv")
    text = csv.read_text()
    # the first line is the header; the info items are constant columns
    assert text.startswith("k0b_over_k0s,") and "growth_over_omega_av" in text.splitlines()[0]
    import pandas as pd

    back_df = pd.read_csv(csv)
    assert len(back_df) == res.growth.size and (back_df["criterion"] == "basic").all()
    assert (back_df["stiffness"] == "linearized").all()
    with pytest.raises(RotorlabError, match=r"\.csv or \.npz"):
        res.save(tmp_path / "chart.txt")


def test_bad_grid_values():
    with pytest.raises(ValueError, match="mu_s"):
        chart_system(1.0, 0.0, 0.0, 1.2)
    with pytest.raises(ValueError, match="speed ratios"):
        compute_chart(mu_s=[0.1], mu_b=[0.0], speed_ratio=[0.0, 1.0])


def test_progress_bar_goes_to_stderr(capsys):
    compute_chart(
        mu_s=[0.1, 0.2],
        mu_b=[0.0],
        speed_ratio=[0.9, 1.0],
        stiffness_ratio=[1.0],
        progress=True,
        batches=2,
    )
    cap = capsys.readouterr()
    assert "chart" in cap.err and "point" in cap.err and cap.out == ""


def test_figure_4_11_upper_limit_claim_linearized_vs_exact():
    # Thesis §4.1.2 on figure 4.11 (k0b = k0s, linearized stiffness): "the bearing anisotropy
    # does not affect the upper stability limit". Measured here, mu_s = 0.2, mu_b = 0 / 0.9:
    # linearized upper limit 0.837 / 0.880 (5 % change: the claim holds roughly), exact model
    # 0.739 / 0.829 (12 %: the exact series stiffness does not support it). Edges by brentq to
    # 1e-6; thresholds 6 % and 10 % sit between the two measured behaviours.
    import scipy.optimize

    from rotorlab.solve.hill import eigen_hill

    def upper(stiffness: str, mu_b: float) -> float:
        s = chart_system(1.0, 0.0, mu_b, 0.2, stiffness=stiffness)
        W = np.arange(0.6, 1.0, 0.01)
        g = np.array([eigen_hill(s, w).max_growth for w in W])
        i = int(np.nonzero(g > 1e-8)[0].max())
        return scipy.optimize.brentq(
            lambda w: eigen_hill(s, w).max_growth - 1e-8, W[i], W[i + 1], xtol=1e-6
        )

    lin = [upper("linearized", b) for b in (0.0, 0.9)]
    ex = [upper("exact", b) for b in (0.0, 0.9)]
    assert abs(lin[1] / lin[0] - 1) < 0.06
    assert ex[1] / ex[0] - 1 > 0.10
    # mu_b = 0 has a closed form (isotropic bearings): sqrt(k0b k_eta / (k0b + k_eta)) = sqrt(1.2/2.2)
    assert ex[0] == pytest.approx(math.sqrt(1.2 / 2.2), abs=1e-5)
