"""Flag rules of rotorlab.signal.flags on their evidence (closed cases)."""

from __future__ import annotations

from rotorlab.signal.flags import FlagOptions, point_flags

OPT = FlagOptions()


def _flags(**kw):
    base = dict(clip_frac=0.0, x_min_m=-1e-3, x_max_m=1e-3, options=OPT)
    return point_flags(**{**base, **kw})


def test_white_noise_growth_is_not_judged():
    # 1 um rms noise on a 1 mm signal: ratio at min_nonsync_ratio (1e-3); its "envelope"
    # over a dozen revolutions can show 0.5 1/s of growth, but a white residual has no
    # line (prominence ~1-2 < 10): neither unstable nor transient
    kw = dict(nonsync_rms_m=1.0e-6, sync_rms_m=7.07e-4)
    assert _flags(growth_1_per_s=0.5, nonsync_prominence=1.8, **kw) == []
    assert _flags(growth_1_per_s=-0.5, nonsync_prominence=1.8, **kw) == []
    # the same growth with a clear line is an instability; unknown prominence: judged
    assert _flags(growth_1_per_s=0.5, nonsync_prominence=500.0, **kw) == ["unstable"]
    assert _flags(growth_1_per_s=0.5, **kw) == ["unstable"]


def test_sustained_and_ringdown():
    line = dict(nonsync_prominence=1e6, sync_rms_m=1e-3)
    # steady line at 30 % of the synchronous RMS: a limit cycle, not growth
    assert _flags(growth_1_per_s=0.01, nonsync_rms_m=3e-4, **line) == ["sustained"]
    # below sustained_ratio (10 %): nothing
    assert _flags(growth_1_per_s=0.01, nonsync_rms_m=5e-5, **line) == []
    # decaying at 0.5 1/s: transient, not sustained
    assert _flags(growth_1_per_s=-0.5, nonsync_rms_m=3e-4, **line) == ["transient"]
    # dominating nonsync: unstable unless it rings down faster than 1 1/s
    assert _flags(growth_1_per_s=-0.5, nonsync_rms_m=2e-3, **line) == ["unstable", "transient"]
    assert _flags(growth_1_per_s=-1.2, nonsync_rms_m=2e-3, **line) == ["transient"]
