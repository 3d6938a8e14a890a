"""Ramp-window spectra of the Rerun view: one batched Welch call equals the project's
full spectrum of each span alone."""

from __future__ import annotations

import numpy as np


def test_ramp_spectra_equal_full_spectrum_per_span():
    """Spans of two lengths (two Welch calls), a span too short for 4 revolutions (left
    out), both rotation senses; each equals ``full_spectrum`` of that span with the same
    power-of-two segment to 1e-12 (same arithmetic, batched over spans: only rounding
    of the FFT may differ) and its forward line is the true circular component."""
    from rotorlab.signal.orbit import full_spectrum, to_yz
    from rotorlab.viz.rerun_windows import RAMP_SPECTRUM_RES_HZ, ramp_spectra

    fs, dirs, pair = 4000.0, [45.0, 135.0], ("a", "b")
    rng = np.random.default_rng(2)
    spans, rpm = {}, {}
    for j, (n, r) in enumerate([(8000, 900.0), (8000, 1200.0), (6000, 600.0), (100, 600.0)]):
        t = np.arange(n) / fs
        w = 2 * np.pi * r / 60
        y = 30e-6 * np.cos(w * t) + 1e-6 * rng.standard_normal(n)
        z = 30e-6 * np.sin(w * t) + 1e-6 * rng.standard_normal(n)
        d = np.radians(dirs)
        p1, p2 = (np.cos(d[i]) * y + np.sin(d[i]) * z for i in (0, 1))
        spans[j] = {"a": [p1[: n // 2], p1[n // 2 :]], "b": [p2]}  # pieces join
        rpm[j] = r
    for sign in (1, -1):
        got = ramp_spectra(spans, pair, dirs, fs, sign, rpm)
        assert sorted(got) == [0, 1, 2]  # span 3: 100 samples < 4 revolutions
        for j, sp in got.items():
            (fsp,) = sp.values()
            p1 = np.concatenate(spans[j]["a"])
            y, z = to_yz(p1, spans[j]["b"][0], direction1_deg=dirs[0], direction2_deg=dirs[1])
            n = 2 ** int(np.floor(np.log2(min(y.size, fs / RAMP_SPECTRUM_RES_HZ))))
            ref = full_spectrum(y, z, fs, nperseg=n, rotation_sign=sign, speed_rpm=rpm[j])
            np.testing.assert_array_equal(fsp.freq_hz, ref.freq_hz)
            for a, b in ((fsp.forward_m, ref.forward_m), (fsp.backward_m, ref.backward_m)):
                np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * b.max())
            assert fsp.speed_rpm == rpm[j]
            # positive rotation: the forward line at 1X carries the 30 um circle (flat top:
            # within 1 %; the noise adds < 0.1 um per bin)
            k = np.argmin(np.abs(fsp.freq_hz - rpm[j] / 60))
            line = (fsp.forward_m if sign > 0 else fsp.backward_m)[k]
            assert abs(line - 30e-6) < 0.01 * 30e-6
