"""Driver paths: slow roll, orbits, speed channel, tacho-less, errors, OrderTrack output."""

import numpy as np
import pytest

from rotorlab.errors import RecordingError
from rotorlab.io import Recording
from rotorlab.ordertrack import OrderTrack
from rotorlab.signal.track import TrackOptions, track

FS = 5000.0
RUNOUT = 4e-6 * np.exp(-1j * np.radians(250.0))  # mechanical/electrical runout, 1X


def _x1(rpm):  # 1X response: single-DOF magnification, resonance 1000 rpm, zeta 0.1
    r = rpm / 1000.0
    return 30e-6 * r**2 / (1 - r**2 + 2j * 0.1 * r)


def _stepped(synth, rpms, *, runout=RUNOUT, speed_channel=False, tacho=True, noise=0.0):
    prof = synth.stepped(rpms, dwell_s=5.0, ramp_s=2.0)
    t = np.arange(int(prof.kt[-1] * FS)) / FS
    th = prof.theta(t)
    X = _x1(prof.rpm(t)) + runout
    # forward circular 1X whirl: y = Re(X e^{j th}), z = Re(-j X e^{j th}) (rotation +y -> +z)
    y = (X * np.exp(1j * th)).real
    z = (-1j * X * np.exp(1j * th)).real
    if noise:
        rng = np.random.default_rng(0)
        y, z = y + rng.normal(0, noise, t.size), z + rng.normal(0, noise, t.size)
    kw = {}
    if tacho:
        kw["tacho_times_s"] = prof.pulses()
    if speed_channel:
        ts = np.arange(int(prof.kt[-1] * 100)) / 100.0
        kw["speed_rpm"] = (prof.rpm(ts), 100.0)
    rec = Recording.from_arrays(
        probes={"disk_y": (y, FS, 0.0, 0.3), "disk_z": (z, FS, 90.0, 0.3)}, **kw
    )
    return prof, rec


def test_slow_roll_vector_subtraction(synth):
    rpms = [300.0, 600.0, 900.0, 1200.0]
    prof, rec = _stepped(synth, rpms)
    raw = track(rec, orders=(1,), options=TrackOptions(ramps=False)).to_dataframe()
    comp_tr = track(rec, orders=(1,), slow_roll_rpm=320.0, options=TrackOptions(ramps=False))
    comp = comp_tr.to_dataframe()
    assert comp_tr.slow_roll["speed_rpm"] == pytest.approx(300.0, abs=0.01)  # nearest dwell
    for rpm in rpms[1:]:
        r = comp[(comp.probe == "disk_y") & (np.abs(comp.speed_rpm - rpm) < 1)].iloc[0]
        # noise-free: compensated = X(rpm) - X(300 rpm) exactly (runout cancels)
        truth = _x1(rpm) - _x1(300.0)
        assert r.amplitude_m == pytest.approx(abs(truth), rel=1e-6)
        assert r.phase_deg == pytest.approx(np.degrees(-np.angle(truth)) % 360, abs=1e-4)
        assert r.slow_roll_rpm == pytest.approx(300.0, abs=0.01)
        r0 = raw[(raw.probe == "disk_y") & (np.abs(raw.speed_rpm - rpm) < 1)].iloc[0]
        assert r0.amplitude_m == pytest.approx(abs(_x1(rpm) + RUNOUT), rel=1e-6)
    assert any("slow-roll" in n for n in comp_tr.notes)


def test_orbits_forward_and_resonance(synth):
    rpms = [600.0, 800.0, 950.0, 1000.0, 1050.0, 1200.0, 1400.0]
    _, rec = _stepped(synth, rpms, runout=0.0)
    tr = track(rec, orders=(1,), options=TrackOptions(ramps=False))
    orbs = [o for o in tr.orbits if o.order == 1]
    assert len(orbs) == len(rpms)
    for o in orbs:  # circular forward whirl of radius |X|
        assert o.whirl == "forward"
        assert o.forward_m == pytest.approx(abs(_x1(o.speed_rpm)), rel=1e-6)
        assert o.backward_m < 1e-6 * o.forward_m
    # resonance speed: the dwell with the largest 1X (1000 rpm), phase turning through ~90
    res = [r for r in tr.resonances if r.probe == "disk_y"]
    assert len(res) == 1 and res[0].speed_rpm == pytest.approx(1000.0, abs=1.0)
    # phase lag of X = 30 r^2/(1 - r^2 + 0.2 j r): 950 -> 1050 rpm changes by
    # arg terms: exact difference from the formula
    expect = np.degrees(np.angle(_x1(950.0)) - np.angle(_x1(1050.0)))
    assert res[0].phase_change_deg == pytest.approx(expect, abs=1e-3)
    ot = tr.to_ordertrack()
    assert isinstance(ot, OrderTrack) and ot.source == "measured"
    assert {"n_revolutions", "nonsync_rms_m", "growth_rate_1_per_s"} <= set(ot.extra)
    back = OrderTrack.from_dataframe(ot.to_dataframe())
    assert np.allclose(back.amplitude_m, ot.amplitude_m, equal_nan=True)


def test_speed_channel_and_tacholess_are_marked(synth):
    prof, rec = _stepped(synth, [600.0, 1200.0], speed_channel=True, tacho=False, noise=1e-7)
    tr = track(rec, orders=(1,), options=TrackOptions(ramps=False))
    assert tr.speed_source == "speed_channel"
    df = tr.to_dataframe()
    d = df[(df.segment == "dwell") & (df.probe == "disk_y")].sort_values("speed_rpm")
    assert all("tacholess" in f for f in d["flags"])
    # amplitude from the integrated speed channel (100 Hz samples of the exact profile):
    # angle error over a dwell ~1e-4 rad -> amplitude to 1e-4
    for rpm, (_, r) in zip((600.0, 1200.0), d.iterrows(), strict=True):
        assert r.speed_rpm == pytest.approx(rpm, abs=0.05)
        assert r.amplitude_m == pytest.approx(abs(_x1(rpm) + RUNOUT), rel=1e-3)
    # pure tacho-less: one constant-speed segment; speed from the 1X line
    t = np.arange(int(10 * FS)) / FS
    y = 20e-6 * np.cos(2 * np.pi * 1234.0 / 60 * t - 1.0) + 5e-6 * np.cos(
        4 * np.pi * 1234.0 / 60 * t
    )
    rec2 = Recording.from_arrays(probes={"p": (y, FS, 0.0, 0.0)})
    with pytest.raises(RecordingError, match="tacho-less rpm range"):
        track(rec2)
    tr2 = track(rec2, orders=(1, 2), options=TrackOptions(tacholess_rpm_range=(600.0, 1800.0)))
    assert tr2.speed_source == "tacholess"
    d2 = tr2.to_dataframe()
    # 10 s record, zero padded 4x + parabolic peak: speed within 0.05 rpm; amplitudes 0.1 %
    assert d2.speed_rpm.iloc[0] == pytest.approx(1234.0, abs=0.05)
    assert d2[d2.order == 1].amplitude_m.iloc[0] == pytest.approx(20e-6, rel=1e-3)
    assert d2[d2.order == 2].amplitude_m.iloc[0] == pytest.approx(5e-6, rel=1e-3)
    assert all("tacholess" in f for f in d2["flags"])


def test_unknown_probe_error(synth):
    _, rec = _stepped(synth, [600.0])
    with pytest.raises(RecordingError, match="no probe 'nope'"):
        track(rec, probes=["nope"])


def test_dwell_spectra_and_waterfall(synth):
    # forward 1X whirl (circular, radius |X|) plus a backward circular line of 2 um at
    # 0.45 x running speed on the y/z pair: the full-spectrum waterfall must show the
    # 1X at +f_rot and the non-synchronous line at -0.45 f_rot (backward), amplitudes
    # within 2 % (flat-top window; 0.5 Hz resolution; the line frequencies fall between bins)
    rpms = [600.0, 900.0]
    prof = synth.stepped(rpms, dwell_s=8.0, ramp_s=2.0)
    t = np.arange(int(prof.kt[-1] * FS)) / FS
    th = prof.theta(t)
    X = _x1(prof.rpm(t))
    r = X * np.exp(1j * th)  # forward: y + j z = X e^{j theta}
    w_ns = 0.45 * prof.omega(t)
    r = r + 2e-6 * np.exp(-1j * np.cumsum(w_ns) / FS)  # backward line
    rec = Recording.from_arrays(
        probes={"disk_y": (r.real, FS, 0.0, 0.3), "disk_z": (r.imag, FS, 90.0, 0.3)},
        tacho_times_s=prof.pulses(),
    )
    tr = track(rec, orders=(1,), options=TrackOptions(ramps=False, spectra=True))
    wf = tr.waterfall("disk_y+disk_z")
    assert np.allclose(wf.speed_rpm, rpms, atol=0.1)
    for i, rpm in enumerate(rpms):
        f_rot = rpm / 60.0
        row = wf.amplitude_m[i]
        k1 = np.argmin(np.abs(wf.freq_hz - f_rot))
        kb = np.argmin(np.abs(wf.freq_hz + 0.45 * f_rot))
        assert row[k1] == pytest.approx(abs(_x1(rpm)), rel=0.02)
        assert row[kb] == pytest.approx(2e-6, rel=0.02)
        # nothing at the mirror frequencies (forward line shows no backward image)
        assert row[np.argmin(np.abs(wf.freq_hz + f_rot))] < 1e-3 * row[k1]
    single = tr.waterfall("disk_y")
    assert (
        single.amplitude_m.shape[0] == 2 and len(single.to_dataframe()) == single.amplitude_m.size
    )
    with pytest.raises(ValueError, match="no spectra"):
        tr.waterfall("nope")


def test_growth_rate_on_long_dwell_with_subsampled_revolution_stats(synth):
    # 30 s dwell at 1200 rpm (~600 revolutions: per-revolution statistics on every 4th
    # revolution) with a non-synchronous line at 7.7 Hz growing as exp(0.1 t) from 1 um,
    # white noise 1 um: the band-passed envelope gives the growth rate to 0.01 1/s, below
    # the 0.2 1/s threshold -> not unstable. Same line at exp(0.3 t) -> unstable.
    prof = synth.stepped([1200.0], dwell_s=30.0, ramp_s=1.0)
    t = np.arange(int(prof.kt[-1] * FS)) / FS
    th = prof.theta(t)
    noise = np.random.default_rng(0).normal(0, 1e-6, t.size)
    for s, unstable in ((0.1, False), (0.3, True)):
        x = 50e-6 * np.cos(th) + 1e-6 * np.exp(s * t) * np.cos(2 * np.pi * 7.7 * t) + noise
        rec = Recording.from_arrays(probes={"p": (x, FS, 0.0, 0.0)}, tacho_times_s=prof.pulses())
        d = track(rec, orders=(1,)).to_dataframe()
        assert d.n_revolutions.iloc[0] > 500
        assert d.growth_rate_1_per_s.iloc[0] == pytest.approx(s, abs=0.01)
        assert ("unstable" in d["flags"].iloc[0]) is unstable


def test_setpoint_segments_without_speed_reference():
    # A folder-of-dwell-files layout: one probe segment per set-point (gaps between them),
    # no keyphasor, no speed channel; set-points in the metadata. The speed is refined from
    # the 1X line within +-5 % of each set-point (10 s per dwell at 2 kHz; 4x zero padding +
    # parabolic peak -> 0.05 rpm), amplitudes to 0.1 %, rows flagged tacholess.
    from rotorlab.io.backend import ArrayBackend, ProbeInfo, RecordingMetadata
    from rotorlab.io.backend import SampleRun as Segment

    fs, dur = 2000.0, 10.0
    setp = [600.0, 900.0]
    true_rpm = [603.0, 897.5]  # the rig did not hit the set-points exactly
    amps = [20e-6, 35e-6]
    parts, segs, start = [], [], 0
    for k, (rpm, A) in enumerate(zip(true_rpm, amps, strict=True)):
        t = np.arange(int(dur * fs)) / fs
        parts.append(
            A * np.cos(2 * np.pi * rpm / 60 * t - 0.4) + 2e-6 * np.cos(4 * np.pi * rpm / 60 * t)
        )
        segs.append(Segment(start, t.size, int(k * 100e9)))  # dwells 100 s apart
        start += t.size
    x = np.concatenate(parts)
    info = ProbeInfo("p", "m", 0.0, 0.0, fs, x.size, 0.0, None, 0)
    be = ArrayBackend(
        {"p": (info, x)},
        metadata=RecordingMetadata(dwell_setpoints_rpm=tuple(setp)),
        segments={"p": segs},
    )
    tr = track(Recording(be), orders=(1, 2))
    assert tr.speed_source == "setpoint"
    d = tr.to_dataframe()
    one = d[d.order == 1].sort_values("speed_rpm")
    np.testing.assert_allclose(one.speed_rpm, true_rpm, atol=0.05)
    np.testing.assert_allclose(one.amplitude_m, amps, rtol=1e-3)
    assert all("tacholess" in f for f in d["flags"])
    assert not (d["flags"] == "no_data").any()  # both set-points have a dwell


def test_unrequested_offset_is_not_nonsynchronous(synth):
    # noise-free 1X with a 3 um static offset, orders=(1,) only: the offset is fitted
    # internally, so the residual is rounding and no dwell is flagged. (The residual RMS
    # comes from the LS identity x'x - beta'B'x: cancellation leaves ~sqrt(eps) ~ 1e-6 of
    # the signal RMS, i.e. <= 1e-9 m here -- still 1e-5 below the 0.1 % judging floor.)
    prof = synth.stepped([600.0, 1200.0], dwell_s=6.0, ramp_s=1.0)
    t = np.arange(int(prof.kt[-1] * FS)) / FS
    x = 3e-6 + 50e-6 * np.cos(prof.theta(t) - 0.7)
    rec = Recording.from_arrays(probes={"p": (x, FS, 0.0, 0.0)}, tacho_times_s=prof.pulses())
    d = track(rec, orders=(1,), options=TrackOptions(ramps=False)).to_dataframe()
    assert list(d.order) == [1, 1] and (d["flags"] == "").all()
    assert (d.nonsync_rms_m < 1e-9).all()
    np.testing.assert_allclose(d.amplitude_m, 50e-6, rtol=1e-9)


def test_options_fields_are_kept_unless_given_as_keywords(synth):
    # TrackOptions(orders=(1,)) alone must track order 1 only (the keyword defaults used to
    # overwrite the options with orders 0, 1, 2); a keyword given explicitly still wins.
    _, rec = _stepped(synth, [600.0, 900.0])
    only1 = track(rec, options=TrackOptions(orders=(1,), ramps=False)).to_dataframe()
    assert sorted(set(only1.order)) == [1]
    both = track(rec, orders=(1, 2), options=TrackOptions(orders=(1,), ramps=False))
    assert sorted(set(both.to_dataframe().order)) == [1, 2]
    sr = track(rec, options=TrackOptions(orders=(1,), slow_roll_rpm=600.0, ramps=False))
    assert sr.slow_roll["speed_rpm"] == pytest.approx(600.0, abs=0.01)
    default = track(rec, options=TrackOptions(ramps=False)).to_dataframe()
    assert sorted(set(default.order)) == [0, 1, 2]
