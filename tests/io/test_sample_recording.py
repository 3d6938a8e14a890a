"""The bundled sample recording (recordings/sample_runup.mcap) holds what its script claims."""

import sys
from pathlib import Path

import numpy as np
import pytest

from rotorlab.io import read_recording

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "recordings" / "sample_runup.mcap"


@pytest.fixture(scope="module")
def model():
    sys.path.insert(0, str(ROOT / "analysis"))
    try:
        import make_sample_recording as m
    finally:
        sys.path.pop(0)
    return m


def test_sample_is_small_and_complete():
    assert SAMPLE.stat().st_size < 5e6
    with read_recording(SAMPLE) as rec:
        s = rec.summary()
        assert [p["name"] for p in s.probes] == ["disk_y", "disk_z"]
        assert all(p["sample_rate_hz"] == 5000.0 and p["unit"] == "mm" for p in s.probes)
        assert s.warnings == []
        sp = rec.metadata.dwell_setpoints_rpm
        # dwell detection from the keyphasor alone finds every set-point; pulse times are
        # interpolated on the 5 kHz grid -> speeds within 0.5 rpm
        found = [d.speed_rpm for d in s.dwell_steps]
        assert len(found) == len(sp)
        np.testing.assert_allclose(found, sp, atol=0.5)


@pytest.mark.parametrize("rpm", [330.0, 450.0, 1000.0])
def test_dwell_harmonics_match_the_model(model, rpm):
    """Least-squares 0X/1X/2X fit on a dwell vs the script's harmonic balance."""
    with read_recording(SAMPLE) as rec:
        d = [d for d in rec.summary().dwell_steps if abs(d.speed_rpm - rpm) < 1][0]
        a, b = d.t_start_s + 0.1, d.t_stop_s - 0.1
        pulses = rec.tacho_times(t_start=a - 1.0, t_stop=b + 1.0)
        X = model.harmonics(rpm * 2 * np.pi / 60)
        n = model.N_ORD
        for j, probe in enumerate(("disk_y", "disk_z")):
            sig = rec.read(probe, t_start=a, t_stop=b)
            t = sig.times()
            # shaft angle: 2 pi per pulse interval, theta = 0 (mod 2 pi) at each pulse
            theta = 2 * np.pi * np.interp(t, pulses, np.arange(pulses.size))
            cols = [np.ones_like(t)]
            for order in (1, 2, 3):
                cols += [np.cos(order * theta), np.sin(order * theta)]
            coef = np.linalg.lstsq(np.column_stack(cols), sig.samples, rcond=None)[0]
            x1 = coef[1] - 1j * coef[2]  # x = Re(x1 e^{i theta}) -> x1 = 2 X_{+1}
            x2 = coef[3] - 1j * coef[4]
            # tolerance 2 um (measured <= 0.7 um, amplitudes 0.2-8.7 mm): noise 1 um rms over
            # >10^4 samples and 0.3 um A/D steps give < 0.1 um; ns-rounded, grid-interpolated
            # pulse times and ramp leakage at the dwell edges make up the rest
            assert coef[0] == pytest.approx(X[n, j].real, abs=2e-6)
            assert abs(x1 - 2 * X[n + 1, j]) < 2e-6
            assert abs(x2 - 2 * X[n + 2, j]) < 2e-6
