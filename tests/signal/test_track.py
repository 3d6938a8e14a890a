"""Driver-level acceptance: Recording -> track() -> rows, flags, evidence."""

import numpy as np
import pytest

from rotorlab.io import Recording
from rotorlab.ordertrack import PHASE_CONVENTION
from rotorlab.signal.flags import FlagOptions
from rotorlab.signal.track import TrackOptions, track

FS = 20_000.0
AMP_TOL, PH_TOL_DEG, RPM_TOL = 1e-3, 0.1, 0.05
TRUTH = {  # probe: (x0, [(order, A, phi_deg)])
    "disk_y": (12e-6, [(1, 50e-6, 40.0), (2, 30e-6, 300.0)]),
    "disk_z": (-5e-6, [(1, 40e-6, 130.0), (2, 25e-6, 10.0)]),
}


def _noise(comps):  # SNR 20 dB w.r.t. the synchronous AC power
    return np.sqrt(sum(A**2 for _, A, _ in comps) / 2 / 100)


def _rec(synth, prof, truth, *, pulses=None, fs=FS, meta=None, seed=10, extra=None):
    t = np.arange(int(prof.kt[-1] * fs)) / fs
    th = prof.theta(t)
    probes = {}
    for k, (name, (x0, comps)) in enumerate(truth.items()):
        x = synth.signal(t, th, x0=x0, comps=comps, noise_rms=_noise(comps), seed=seed + k)
        if extra is not None:
            x = extra(name, t, th, x)
        probes[name] = (x, fs, 90.0 * k, 0.2)
    return Recording.from_arrays(
        probes=probes, tacho_times_s=prof.pulses() if pulses is None else pulses, metadata=meta
    )


def _dwell_profile(synth):
    # 5 s at 900 rpm, 2 s ramp, 40 s at 1200 rpm with +-0.5 rpm wobble (0.5 s knots)
    rng = np.random.default_rng(7)
    kt = [0.0, 5.0, 7.0] + [7.0 + 0.5 * k for k in range(1, 81)]
    kr = [900.0, 900.0, 1200.0] + list(1200.0 + rng.uniform(-0.5, 0.5, 80))
    return synth.Profile(kt, kr)


@pytest.mark.parametrize("corrupt", [False, True])
def test_track_dwell_acceptance(synth, corrupt):
    prof = _dwell_profile(synth)
    p = prof.pulses()
    if corrupt:  # 1 % missed + 1 % doubled + 5 us jitter
        p, n_miss, n_dbl = synth.corrupt_pulses(p, missed=0.01, doubled=0.01, jitter_s=5e-6)
    rec = _rec(synth, prof, TRUTH, pulses=p)
    tr = track(rec, orders=(0, 1, 2))
    if corrupt:
        assert tr.pulse_repair.n_missed_inserted == n_miss
        assert tr.pulse_repair.n_doubles_removed == n_dbl
    df = tr.to_dataframe()
    d = df[(df.segment == "dwell") & (df.speed_rpm > 1100)]
    assert len(d) == 6 and (d["flags"] == "").all()
    ta, tb = d.t_start_s.iloc[0], d.t_stop_s.iloc[0]
    # speed: the dwell's mean speed vs the exact angle increment over the same window
    assert abs(d.speed_rpm.iloc[0] - prof.mean_rpm(ta, tb)) <= RPM_TOL
    assert d.n_revolutions.iloc[0] >= 780  # settled part of the 40 s dwell (800 revs)
    print(
        f"\n[dwell corrupt={corrupt}] speed error {d.speed_rpm.iloc[0] - prof.mean_rpm(ta, tb):+.5f} rpm"
    )
    for name, (x0, comps) in TRUTH.items():
        rows = d[d.probe == name].set_index("order")
        assert rows.loc[0, "amplitude_m"] == pytest.approx(x0, abs=5e-8)  # 10 sigma
        for n, A, phi in comps:
            r = rows.loc[n]
            print(
                f"  {name} {n}X: amplitude error {(r.amplitude_m / A - 1) * 100:+.4f} % "
                f"(SE {r.amplitude_std_m / A * 100:.4f} %), phase error "
                f"{(r.phase_deg - phi + 180) % 360 - 180:+.4f} deg (SE {r.phase_std_deg:.4f} deg)"
            )
            # LS standard errors at most a quarter of the tolerances
            assert r.amplitude_std_m / A < AMP_TOL / 4 and r.phase_std_deg < PH_TOL_DEG / 4
            assert abs(r.amplitude_m / A - 1) <= AMP_TOL
            assert abs((r.phase_deg - phi + 180) % 360 - 180) <= PH_TOL_DEG
    assert (df.phase_convention == PHASE_CONVENTION).all()
    # nonsync RMS of a white-noise residual = the noise RMS (1 %, 8e5 samples)
    y = d[d.probe == "disk_y"].iloc[0]
    assert y.nonsync_rms_m == pytest.approx(_noise(TRUTH["disk_y"][1]), rel=0.01)


@pytest.mark.parametrize("corrupt", [False, True])
def test_track_ramp_100_rpm_per_s(synth, corrupt):
    # run-up 300 -> 1500 rpm at 100 rpm/s. 1X = 10 um runout at 20 deg + 50 um * H(r)
    # with H the single-DOF magnification r^2/sqrt((1-r^2)^2+(2 zeta r)^2), zeta = 0.2,
    # r = rpm/1000; 2X = 10 um at 30 deg. Noise at 40 dB below the 1X+2X power: SE of an
    # 8-revolution block with ~410 independent samples <= 0.1 % of the amplitude.
    # Error budget of the block average: the block spans ~48 rpm at 1000 rpm; the
    # amplitude curvature over a half-power width of 2*zeta*1000 = 400 rpm gives
    # <= 0.3 % bias; the 1 % acceptance tolerance is therefore met with margin.
    zeta = 0.2
    prof = synth.Profile([0.0, 2.0, 14.0, 16.0], [300.0, 300.0, 1500.0, 1500.0])

    def x1(rpm):
        r = rpm / 1000.0
        H = r**2 / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)
        phi = np.arctan2(2 * zeta * r, 1 - r**2)
        return 10e-6 * np.exp(-1j * np.radians(20.0)) + 50e-6 * H * np.exp(-1j * phi)

    def extra(name, t, th, x):
        X1 = x1(prof.rpm(t))
        x2 = 10e-6 * np.cos(2 * th - np.radians(30.0))
        s = (X1 * np.exp(1j * th)).real + x2
        rms = np.sqrt(np.mean(s**2))
        return s + np.random.default_rng(5).normal(0, rms / 100, t.size)

    p = prof.pulses()
    if corrupt:
        p, _, _ = synth.corrupt_pulses(p, missed=0.01, doubled=0.01, jitter_s=5e-6)
    rec = _rec(synth, prof, {"disk_y": (0.0, [])}, pulses=p, extra=extra)
    tr = track(rec, orders=(0, 1, 2))
    df = tr.to_dataframe()
    ramp = df[(df.segment == "ramp") & (df.speed_rpm > 350) & (df.speed_rpm < 1450)]
    one = ramp[ramp.order == 1]
    assert len(one) > 30  # 8-rev blocks, 50 % overlap: ~47 over the 191-revolution run-up
    truth = x1(one.speed_rpm.to_numpy())
    err = np.abs(one.amplitude_m.to_numpy() / np.abs(truth) - 1)
    e2 = np.abs(ramp[ramp.order == 2].amplitude_m.to_numpy() / 10e-6 - 1)
    print(
        f"\n[ramp 100 rpm/s corrupt={corrupt}] {len(one)} blocks: max 1X amplitude error "
        f"{err.max() * 100:.3f} %, max 2X amplitude error {e2.max() * 100:.3f} %"
    )
    assert err.max() <= 1e-2
    dphi = (one.phase_deg.to_numpy() - np.degrees(-np.angle(truth)) + 180) % 360 - 180
    assert np.abs(dphi).max() <= 1.0  # 1 % amplitude ~ 0.6 deg; same budget
    two = ramp[ramp.order == 2]
    assert np.abs(two.amplitude_m / 10e-6 - 1).max() <= 1e-2
    # the resonance is found near 1000 rpm / sqrt(1 - 2 zeta^2) = 1043 rpm (peak of
    # |runout + H|; the runout vector shifts it by a few rpm) within one block (~50 rpm)
    res = [r for r in tr.resonances if r.probe == "disk_y"]
    assert len(res) == 1 and res[0].speed_rpm == pytest.approx(1043.0, abs=60.0)


def _unstable_profile(synth, rpms, dwell_s=6.0):
    return synth.stepped(rpms, dwell_s=dwell_s, ramp_s=1.0)


def test_unstable_flag_follows_growth_rate(synth):
    # A non-synchronous component at 0.43 x running speed, restarting at each dwell start
    # with 20 % of the 1X amplitude and growing as exp(s t). Threshold 0.2 1/s.
    rpms = [600.0, 700.0, 800.0, 900.0, 1000.0, 1100.0]
    rates = [0.0, 0.05, 0.4, 1.0, 0.1, -0.6]
    prof = _unstable_profile(synth, rpms)
    fs = 10_000.0
    starts = [0.0] + [6.0 + 7.0 * j for j in range(len(rpms) - 1)]
    starts = [s + (1.0 if j else 0.0) for j, s in enumerate(starts)]

    def extra(name, t, th, x):
        y = x.copy()
        for j, (t0, s) in enumerate(zip(starts, rates, strict=True)):
            t1 = t0 + (6.0 if j == 0 else 6.0)
            m = (t >= t0) & (t < t1)
            f_ns = 0.43 * rpms[j] / 60.0
            y[m] += 10e-6 * np.exp(s * (t[m] - t0)) * np.cos(2 * np.pi * f_ns * t[m])
        return y

    truth = {"disk_y": (0.0, [(1, 50e-6, 40.0), (2, 10e-6, 0.0)])}
    rec = _rec(
        synth,
        prof,
        truth,
        fs=fs,
        extra=extra,
        meta={"dwell_setpoints_rpm": rpms[:3] + [850.0] + rpms[3:]},
    )
    opt = TrackOptions(flags=FlagOptions(growth_threshold_1_per_s=0.2))
    tr = track(rec, orders=(0, 1, 2), options=opt)
    df = tr.to_dataframe()
    d = df[(df.segment == "dwell") & (df.order == 1)].sort_values("speed_rpm")
    assert len(d) == len(rpms)
    flagged = ["unstable" in f.split(",") for f in d["flags"]]
    assert flagged == [s > 0.2 for s in rates]
    # evidence: the measured growth rates follow the truth. The nonsync line holds most of
    # the residual power, so its envelope is taken band-passed (+-f_rot/8): the white noise
    # (3.6 um rms broadband) leaves ~0.1 um in the band, below the decaying component's
    # final 10 um * e^{-0.6*6} = 0.27 um -> within 0.05 1/s
    print(
        "\n[unstable] true growth",
        rates,
        "measured",
        np.round(d.growth_rate_1_per_s.to_numpy(), 3).tolist(),
        "flags",
        list(d["flags"]),
    )
    np.testing.assert_allclose(d.growth_rate_1_per_s, rates, atol=0.05)
    # dominant non-synchronous frequency = 0.43 X within the Welch resolution (f_rot / 8)
    f_ns = 0.43 * d.speed_rpm.to_numpy() / 60.0
    assert np.all(np.abs(d.nonsync_freq_hz - f_ns) <= d.speed_rpm / 60.0 / 8)
    # decaying component: transient, not unstable
    assert "transient" in d["flags"].iloc[-1].split(",")
    # skipped set-point 850 inside the unstable range -> no_data row, range 800..900 rpm
    nd = df[df["flags"] == "no_data"]
    assert set(nd.speed_rpm) == {850.0}
    assert len(tr.unstable_ranges_rpm) == 1
    lo, hi = tr.unstable_ranges_rpm[0]
    assert lo == pytest.approx(800.0, abs=1.0) and hi == pytest.approx(900.0, abs=1.0)


def test_clipped_flag_only_where_clipped(synth):
    prof = synth.stepped([600.0, 900.0], dwell_s=5.0, ramp_s=1.0)
    fs = 10_000.0

    def extra(name, t, th, x):
        if name != "disk_y":
            return x
        y = x.copy()
        m = t > 6.0  # second dwell: stopper contact at 90 % of the 1X peak
        y[m] = np.minimum(y[m], 0.9 * 50e-6)
        return y

    truth = {"disk_y": (0.0, [(1, 50e-6, 40.0)]), "disk_z": (0.0, [(1, 50e-6, 130.0)])}
    rec = _rec(synth, prof, truth, fs=fs, extra=extra)
    df = track(rec, orders=(1,)).to_dataframe()
    d = df[df.segment == "dwell"].sort_values(["probe", "speed_rpm"])
    clipped = [("clipped" in f.split(",")) for f in d["flags"]]
    assert clipped == [False, True, False, False]  # disk_y 600, 900; disk_z 600, 900
    # clip fraction of a sine cut at 90 % (plus noise): ~ arccos(0.9)/pi = 14 %
    assert d.clip_fraction.iloc[1] == pytest.approx(np.arccos(0.9) / np.pi, abs=0.03)
    # a stated sensor range flags the whole recording where it is reached
    opt = TrackOptions(orders=(1,), flags=FlagOptions(sensor_range_m=(-1.0, 0.9 * 50e-6)))
    df2 = track(rec, orders=(1,), options=opt).to_dataframe()
    d2 = df2[(df2.segment == "dwell") & (df2.probe == "disk_y")]
    assert all("clipped" in f for f in d2["flags"])
