import numpy as np
import pytest

from rotorlab.signal.orbit import full_spectrum, order_orbit, to_yz, waterfall


def test_order_orbit_forward_backward_closed_form():
    # y + j z = F e^{j theta} + B e^{-j theta} with F = 3, B = 1 (complex phases a, b):
    # y = Re(Y e^{j theta}) with Y = F e^{ja} + conj(B e^{jb}), Z = -j(F e^{ja} - conj(B e^{jb}))
    F, B, a, b = 3.0, 1.0, 0.4, 1.1
    f, bk = F * np.exp(1j * a), B * np.exp(1j * b)
    Y, Z = f + np.conj(bk), -1j * (f - np.conj(bk))
    th = np.linspace(0, 2 * np.pi, 1000, endpoint=False)
    y_direct = (f * np.exp(1j * th) + bk * np.exp(-1j * th)).real
    assert np.allclose((Y * np.exp(1j * th)).real, y_direct)
    o = order_orbit(Y, Z, order=1, speed_rpm=1000.0)
    assert o.forward_m == pytest.approx(F) and o.backward_m == pytest.approx(B)
    assert o.whirl == "forward" and o.semi_major_m == pytest.approx(4.0)
    assert o.semi_minor_m == pytest.approx(2.0)
    o2 = order_orbit(Y, Z, order=1, speed_rpm=1000.0, rotation_sign=-1)
    assert o2.whirl == "backward"
    df = o.to_dataframe()
    r = np.hypot(df.y_m, df.z_m)
    assert r.max() == pytest.approx(4.0, rel=1e-4) and r.min() == pytest.approx(2.0, rel=1e-4)


def test_to_yz_from_skewed_pair():
    y, z = np.array([1.0, -2.0]), np.array([0.5, 3.0])
    d1, d2 = 45.0, 135.0
    p1 = y * np.cos(np.radians(d1)) + z * np.sin(np.radians(d1))
    p2 = y * np.cos(np.radians(d2)) + z * np.sin(np.radians(d2))
    yy, zz = to_yz(p1, p2, direction1_deg=d1, direction2_deg=d2)
    assert np.allclose(yy, y) and np.allclose(zz, z)
    with pytest.raises(ValueError, match="parallel"):
        to_yz(p1, p2, direction1_deg=10.0, direction2_deg=15.0)


def test_full_spectrum_separates_forward_and_backward_lines():
    # forward circle radius 2 at 20 Hz, backward radius 0.5 at 35 Hz; the flat-top window
    # keeps line amplitudes within 0.1 % wherever the line falls between bins -> 0.5 %.
    fs = 2000.0
    t = np.arange(int(20 * fs)) / fs
    r = 2.0 * np.exp(2j * np.pi * 20.0 * t) + 0.5 * np.exp(-2j * np.pi * 35.0 * t)
    fsp = full_spectrum(r.real, r.imag, fs, nperseg=4096)
    i20 = np.argmin(np.abs(fsp.freq_hz - 20.0))
    i35 = np.argmin(np.abs(fsp.freq_hz - 35.0))
    assert fsp.forward_m[i20] == pytest.approx(2.0, rel=5e-3)
    assert fsp.backward_m[i35] == pytest.approx(0.5, rel=5e-3)
    # nothing of the forward line leaks to the backward side (flat-top sidelobes < -90 dB)
    assert fsp.backward_m[i20] < 1e-4 and fsp.forward_m[i35] < 1e-4
    # swapping the rotation sense swaps the labels
    rev = full_spectrum(r.real, r.imag, fs, nperseg=4096, rotation_sign=-1)
    assert rev.backward_m[i20] == pytest.approx(2.0, rel=5e-3)


def test_waterfall_rows_peak_at_1x():
    fs = 1000.0
    t = np.arange(8192) / fs
    rows = [(rpm, 1e-5 * np.cos(2 * np.pi * rpm / 60 * t)) for rpm in (600.0, 1200.0, 1800.0)]
    wf = waterfall(rows, fs, probe="disk_y", nperseg=4096, f_max_hz=100.0)
    peaks = wf.freq_hz[np.argmax(wf.amplitude_m, axis=1)]
    assert np.allclose(peaks, [10.0, 20.0, 30.0], atol=fs / 4096)
    assert np.allclose(wf.amplitude_m.max(axis=1), 1e-5, rtol=5e-3)
    assert len(wf.to_dataframe()) == 3 * wf.freq_hz.size
