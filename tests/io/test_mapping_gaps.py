"""Shared mapping TOML on the MCAP side, and zero-length gaps in summaries."""

import dataclasses

import numpy as np
import pytest

from rotorlab.errors import MappingError
from rotorlab.io import Recording
from rotorlab.io.backend import ArrayBackend, ProbeInfo, SampleRun
from rotorlab.io.mapping import COMMON_KEYS, MAT_KEYS, MCAP_KEYS
from rotorlab.io.matlab.layout import MatProbeMap
from rotorlab.io.mcap.mapping import load_mapping

_PROBE_KEYS, _MAT_KEYS = COMMON_KEYS | MCAP_KEYS, MAT_KEYS

SHARED = """
[probes.disk_y]
variable = "data.ch1"        # .mat side
t0_s = 0.5                   # .mat side only
t0_variable = "data.t0"      # .mat side only
sample_rate_variable = "data.Fs"
topic = "/laser/h"           # MCAP side
field = "value"
unit = "mm"
direction_deg = 0
sample_rate_hz = 2000

[tacho]
variable = "data.kp"
topic = "/kp"
unit = "ms"
"""


def test_mcap_mapping_ignores_mat_only_keys(tmp_path):
    m = tmp_path / "shared.toml"
    m.write_text(SHARED)
    mp = load_mapping(m)
    ch = mp.probes["disk_y"]
    assert (ch.topic, ch.field, ch.unit, ch.sample_rate_hz) == ("/laser/h", "value", "mm", 2000)
    assert mp.tacho.topic == "/kp"


def test_mat_only_keys_cover_every_mat_probe_field():
    # every .mat probe key that the MCAP side does not know itself is in the ignore list,
    # so a mapping valid for .mat never fails on the MCAP side (no drift between the two)
    mat = {f.name for f in dataclasses.fields(MatProbeMap)} | {"unit_key"}
    assert mat - _PROBE_KEYS <= _MAT_KEYS


def test_truly_unknown_key_fails_with_suggestion(tmp_path):
    m = tmp_path / "typo.toml"
    m.write_text(SHARED.replace("sample_rate_hz = 2000", "sample_rate_hzz = 2000"))
    with pytest.raises(MappingError) as ei:
        load_mapping(m)
    msg = str(ei.value)
    assert "typo.toml" in msg and "probes.disk_y.sample_rate_hzz" in msg
    assert "did you mean 'sample_rate_hz'" in msg


def _segmented(fs, seg_lengths, gaps_s):
    """One probe whose uniform segments are separated by gaps_s (0 = end to end)."""
    segs, start, t_ns = [], 0, 1_000_000_000
    for k, n in enumerate(seg_lengths):
        segs.append(SampleRun(start, n, int(round(t_ns))))
        start += n
        t_ns += n * 1e9 / fs + (gaps_s[k] * 1e9 if k < len(gaps_s) else 0.0)
    info = ProbeInfo("y", "m", 0.0, 0.2, fs, start, 0.0, None, segs[0].t0_ns)
    x = np.zeros(start)
    return Recording(ArrayBackend({"y": (info, x)}, segments={"y": segs}))


@pytest.mark.parametrize("fs", [2000.0, 3000.0])  # 3 kHz: period 333333.3 ns, t0 rounded to ns
def test_summary_reports_only_real_gaps(fs):
    rec = _segmented(fs, [5000, 4000, 3000, 2000], [0.0, 0.25, 0.0])
    s = rec.summary()
    # one real gap of 0.25 s (rounding of t0 to whole ns: < 1 ns); end-to-end joins are none
    assert len(s.gaps) == 1
    assert s.gaps[0]["sample"] == 9000
    assert s.gaps[0]["gap_s"] == pytest.approx(0.25, abs=1e-9)
    gap_warnings = [w for w in s.warnings if w.startswith("gap")]
    assert len(gap_warnings) == 1 and "0.000000 s" not in gap_warnings[0]
