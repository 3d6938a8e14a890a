"""Stepped run-ups whose logger pauses between dwells (no samples, no pulses in the pause).

Truth: every dwell runs at an exactly constant speed, so the shaft angle is
theta = omega_k (t - t_k) + theta_k and the pulses are its exact 2 pi crossings;
probes are x0 + A1 cos(theta - phi1) + A2 cos(2 theta - phi2) + white noise 40 dB
below the synchronous power. Pauses are chosen so that the interval from the last
pulse before to the first pulse after is (close to) a whole number of revolutions of
the old speed -- the case a keyphasor cleaner would "repair" -- or a fraction.
"""

import numpy as np
import pytest

from rotorlab.io import Recording, RecordingMetadata
from rotorlab.io import SampleRun as Segment
from rotorlab.io.backend import ArrayBackend, ProbeInfo
from rotorlab.signal.keyphasor import clean_pulses
from rotorlab.signal.track import track

FS = 10_000.0
TWO_PI = 2.0 * np.pi
AMP_TOL, PH_TOL_DEG, RPM_TOL = 1e-3, 0.1, 0.05  # as tests/signal/test_track.py
TRUTH = {  # probe: (direction_deg, x0, A1, phi1_deg, A2, phi2_deg); A1 grows with the dwell index
    "disk_y": (0.0, 12e-6, 40e-6, 40.0, 10e-6, 300.0),
    "disk_z": (90.0, -5e-6, 30e-6, 130.0, 8e-6, 10.0),
}


def _a1(A1, k):
    return A1 * (1.0 + 0.25 * k)


def _paused_recording(rpms, pause_revs, *, dwell_s=4.0, tail_pulse=True, short=None):
    """Dwells of ``dwell_s`` at ``rpms``; after dwell k the logger pauses so that the
    interval from its last pulse to the next dwell's first pulse is ``pause_revs[k]``
    revolutions of dwell k. ``tail_pulse``: one pulse just after the last sample of
    each dwell (inside the pause). ``short = (k, n_samples)``: the probes of dwell k
    logged only ``n_samples`` samples while the keyphasor ran for the whole dwell."""
    rng = np.random.default_rng(3)
    xs = {p: [] for p in TRUTH}
    segs, pulses, start, t = [], [], 0, 0.0
    for k, rpm in enumerate(rpms):
        w = rpm * TWO_PI / 60.0
        T = TWO_PI / w
        n = int(dwell_s * FS)
        n_log = n if short is None or short[0] != k else short[1]
        tt = t + np.arange(n_log) / FS
        th = w * (tt - t)  # a pulse at the dwell's first sample
        for p, (_, x0, A1, f1, A2, f2) in TRUTH.items():
            s = _a1(A1, k) * np.cos(th - np.radians(f1)) + A2 * np.cos(2 * th - np.radians(f2))
            sigma = np.sqrt((_a1(A1, k) ** 2 + A2**2) / 2) / 100.0
            xs[p].append(x0 + s + rng.normal(0.0, sigma, n_log))
        segs.append(Segment(start, n_log, int(round(t * 1e9))))
        start += n_log
        t_end = t + (n - 1) / FS
        m = np.arange(int(np.floor((t_end - t) / T)) + 1)
        p_k = t + m * T
        if tail_pulse:  # the next pulse falls just after the last sample
            p_k = np.append(p_k, p_k[-1] + T)
        pulses.append(p_k)
        if k + 1 < len(rpms):
            t = p_k[-1] + pause_revs[k] * T  # next dwell starts with a pulse
    probes = {
        p: (
            ProbeInfo(p, "m", d, 0.2, FS, sum(a.size for a in xs[p]), 0.0, None, 0),
            np.concatenate(xs[p]),
        )
        for p, (d, *_) in TRUTH.items()
    }
    tacho = np.round(np.concatenate(pulses) * 1e9).astype(np.int64)
    meta = RecordingMetadata(dwell_setpoints_rpm=tuple(float(r) for r in rpms))
    return Recording(
        ArrayBackend(probes, tacho_ns=tacho, segments={p: segs for p in probes}, metadata=meta)
    )


RPMS = [600.0, 700.0, 800.0, 900.0, 1000.0, 1100.0]
# whole (10, 12 revolutions), nearly whole (7.05, 14.97) and fractional (8.5) pauses
PAUSES = [10.0, 7.05, 12.0, 8.5, 14.97]


def _check_dwells(df, rpms, skip=()):
    d = df[(df.segment == "dwell") & (df["flags"].fillna("") == "")]  # CSV: "" reads as NaN
    for k, rpm in enumerate(rpms):
        if k in skip:
            continue
        rows = d[np.abs(d.speed_rpm - rpm) < 1.0]
        assert len(rows) == 2 * 3, f"dwell {rpm} rpm: {len(rows)} rows"
        assert np.all(np.abs(rows.speed_rpm - rpm) <= RPM_TOL)
        for p, (_, x0, A1, f1, A2, f2) in TRUTH.items():
            r = rows[rows.probe == p].set_index("order")
            # offset SE <= 0.46 um / sqrt(32000) = 2.6 nm: 3e-8 is ~10 sigma
            assert r.loc[0, "amplitude_m"] == pytest.approx(x0, abs=3e-8)
            for n, A, phi in ((1, _a1(A1, k), f1), (2, A2, f2)):
                assert abs(r.loc[n, "amplitude_m"] / A - 1) <= AMP_TOL
                assert abs((r.loc[n, "phase_deg"] - phi + 180) % 360 - 180) <= PH_TOL_DEG
            assert r.loc[1, "n_revolutions"] >= 0.8 * 4.0 * rpm / 60.0


def test_cleaner_inserts_no_pulses_in_sample_pauses():
    # 600 rpm, then a pause of exactly 10 revolutions of that speed before 700 rpm: without
    # the pause information it looks like 9 missed pulses (and is "repaired"); with it, it
    # is a gap in the pulse train.
    T1, T2 = 0.1, 60.0 / 700.0
    a = np.arange(40) * T1
    b = a[-1] + 10 * T1 + np.arange(40) * T2
    p = np.concatenate([a, b])
    _, rep0 = clean_pulses(p)
    assert rep0.n_missed_inserted == 9  # the defect this guards against
    out, rep = clean_pulses(p, sample_gaps_s=np.array([[a[-1] + 0.5e-3, b[0] - 0.5e-3]]))
    assert rep.n_missed_inserted == 0 and rep.n_doubles_removed == 0
    assert rep.n_outliers_removed == 0
    np.testing.assert_array_equal(out, p)
    assert rep.gap_after.tolist() == [39]
    # a big speed step across a pause (+40 %, beyond the cleaner's 30 % tolerance): the
    # local period is seeded again, no pulse after the pause is taken for a double
    c = a[-1] + 3.3 * T1 + np.arange(40) * T1 / 1.4
    q = np.concatenate([a, c])
    out, rep = clean_pulses(q, sample_gaps_s=np.array([[a[-1] + 1e-3, c[0] - 1e-3]]))
    np.testing.assert_array_equal(out, q)
    assert rep.gap_after.tolist() == [39] and not rep.repaired


def test_stepped_run_up_with_logger_pauses():
    rec = _paused_recording(RPMS, PAUSES)
    tr = track(rec, orders=(0, 1, 2))
    df = tr.to_dataframe()
    assert tr.pulse_repair.n_missed_inserted == 0
    assert tr.pulse_repair.n_doubles_removed == 0
    assert tr.pulse_repair.n_gaps == len(PAUSES)
    _check_dwells(df, RPMS)
    assert not (df["flags"] == "no_data").any()
    assert (df["reason"] == "").all()


def test_dwell_with_too_few_revolutions_is_no_data_and_run_goes_on(tmp_path):
    # the probes of the 800 rpm dwell logged 0.12 s (1.6 revolutions) while the keyphasor
    # ran for 4 s: that dwell cannot be fitted; the five others are tracked as usual
    rec = _paused_recording(RPMS, PAUSES, short=(2, 1200))
    tr = track(rec, orders=(0, 1, 2))
    df = tr.to_dataframe()
    _check_dwells(df, RPMS, skip=(2,))
    bad = df[df["flags"] == "no_data"]
    assert len(bad) == 6 and np.all(np.abs(bad.speed_rpm - 800.0) < 0.5)
    assert bad.amplitude_m.isna().all()
    reason = bad["reason"].iloc[0]
    assert "800.0 rpm" in reason and "whole revolution" in reason, reason
    assert any(reason in n for n in tr.notes)


def test_cli_track_paused_mcap(tmp_path, capsys):
    from rotorlab.cli import main
    from rotorlab.io.mcap.writer import write_recording

    path = write_recording(
        _paused_recording(RPMS, PAUSES, short=(2, 1200)), tmp_path / "paused.mcap"
    )
    out = tmp_path / "track.csv"
    assert main(["track", str(path), "--no-ramps", "--csv", str(out)]) == 0
    text = capsys.readouterr().out
    assert "no_data: dwell 800.0 rpm" in text
    import pandas as pd

    df = pd.read_csv(out)
    _check_dwells(df, RPMS, skip=(2,))
    assert (df.loc[df["flags"] == "no_data", "reason"].str.contains("800.0 rpm")).all()


def test_summary_pause_is_not_a_dropout():
    rec = _paused_recording(RPMS, PAUSES)
    s = rec.summary()
    assert not [w for w in s.warnings if "dropout" in w], s.warnings
    assert len([w for w in s.warnings if w.startswith("gap in probe disk_y")]) == len(PAUSES)
    assert s.speed_range_rpm == pytest.approx((600.0, 1100.0), abs=0.01)
    assert len(s.dwell_steps) == len(RPMS)
    # a real dropout inside a dwell is still reported
    t = rec.tacho_times()
    keep = np.ones(t.size, bool)
    keep[10:13] = False
    rec2 = Recording(
        ArrayBackend(
            {p: (rec.probes[p], rec.read_raw(p)) for p in rec.probes},
            tacho_ns=np.round(t[keep] * 1e9).astype(np.int64),
            segments={p: rec.segments(p) for p in rec.probes},
        )
    )
    assert len([w for w in rec2.summary().warnings if "dropout" in w]) == 1
