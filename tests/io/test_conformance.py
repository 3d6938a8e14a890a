"""Conformance of every registered recording format (like MNE's shared reader test).

Parametrized over every format in :mod:`rotorlab.io.registry` that can both write
and read, plus MCAP variants (JSON encoding, lz4, file without rotorlab.index).
Checks: round trip write -> read is bit-exact (samples in the file unit, keyphasor
ns, speed), probe descriptions and metadata survive, lazy windows / block streaming /
probe subsets agree with one eager read, and writing the read recording again
gives the same recording. Formats without a writer (e.g. ``mat-folder``) reuse
:func:`check_recording` from their own tests.
"""

import numpy as np
import pytest

from rotorlab.io import Recording, formats, read_recording, write_recording

FS = 2000.0
T0 = 1_765_432_100.25  # epoch seconds: relative times must still be exact


def reference_recording() -> Recording:
    """Two probes (m and mm), keyphasor, speed channel, metadata; 3.2 s at 2 kHz."""
    rng = np.random.default_rng(11)
    n = 6400
    t = np.arange(n) / FS
    w = 2 * np.pi * 12.5  # 750 rpm
    y = 15e-6 * np.cos(w * t - 0.4) + 1e-7 * rng.normal(size=n)
    z = 15e-3 * np.sin(w * t - 0.4) + 1e-4 * rng.normal(size=n)  # mm
    return Recording.from_arrays(
        probes={
            "disk_y": (y, FS, 0.0, 0.3),
            "disk_z": {
                "samples": z,
                "sample_rate_hz": FS,
                "direction_deg": 90.0,
                "axial_position_m": 0.3,
                "unit": "mm",
            },
        },
        tacho_times_s=T0 + 0.0173 + np.arange(40) * 0.08,
        speed_rpm=(750.0 + rng.normal(size=32), 10.0),
        metadata={
            "rig": "thesis Laval rig",
            "rotor_model": "laval_aniso",
            "rotation_sense": "positive_x",
            "gravity_direction_deg": 90.0,
            "dwell_setpoints_rpm": [750.0],
            "notes": "conformance",
        },
        t0_s=T0,
    )


def check_recording(orig: Recording, back: Recording) -> None:
    """Assert ``back`` holds exactly what ``orig`` holds (bit-exact samples)."""
    assert set(back.probes) == set(orig.probes)
    for name, po in orig.probes.items():
        pb = back.probes[name]
        assert (pb.unit, pb.sample_rate_hz, pb.n_samples) == (
            po.unit,
            po.sample_rate_hz,
            po.n_samples,
        )
        assert pb.direction_deg == po.direction_deg and pb.axial_position_m == po.axial_position_m
        assert pb.t0_ns == po.t0_ns, name
        np.testing.assert_array_equal(back.read_raw(name), orig.read_raw(name))
    assert back.start_ns == orig.start_ns
    np.testing.assert_array_equal(back.tacho_times_ns(), orig.tacho_times_ns())
    if orig.has_speed:
        np.testing.assert_array_equal(back.speed().samples, orig.speed().samples)
        assert back.speed().t0_s == orig.speed().t0_s
    mo, mb = orig.metadata, back.metadata
    for key in (
        "rig",
        "rotor_model",
        "rotation_sense",
        "gravity_direction_deg",
        "dwell_setpoints_rpm",
        "notes",
    ):
        assert getattr(mb, key) == getattr(mo, key), key


def check_lazy_matches_eager(rec: Recording) -> None:
    """Windows, blocks and subsets agree with one eager read of each probe."""
    eager = {n: rec.read(n) for n in rec.probes}
    for n, sig in eager.items():
        times = sig.times()
        for a, b in [(0.0, 0.5), (0.7771, 1.2345), (1.0, 1.0), (2.9, 99.0), (-5.0, 0.01)]:
            w = rec.read(n, t_start=a, t_stop=b)
            sel = (times >= a - 1e-12) & (times < b - 1e-12)  # same half-open window
            np.testing.assert_array_equal(w.samples, sig.samples[sel])
            if w.samples.size:
                # relative times in float64: rounding only (<< 1/FS = 0.5 ms)
                np.testing.assert_allclose(w.times(), times[sel], rtol=0, atol=1e-9)
    names = list(rec.probes)
    blocks = list(rec.iter_blocks(block_s=0.37, t_start=0.2, t_stop=3.0))
    assert all(b.n_samples <= round(0.37 * FS) for b in blocks)
    for n in names:
        got = np.concatenate([b.samples[n] for b in blocks])
        win = rec.read(n, t_start=0.2, t_stop=3.0).samples
        np.testing.assert_array_equal(got, win)
    sub = rec.read_many([names[-1]], t_start=1.0, t_stop=2.0)
    assert list(sub) == [names[-1]]
    np.testing.assert_array_equal(
        sub[names[-1]].samples, rec.read(names[-1], t_start=1.0, t_stop=2.0).samples
    )
    one = list(rec.iter_blocks([names[0]], block_s=1.0))
    np.testing.assert_array_equal(
        np.concatenate([b.samples[names[0]] for b in one]), eager[names[0]].samples
    )
    # keyphasor window: half-open, relative seconds
    tk = rec.tacho_times()
    np.testing.assert_array_equal(
        rec.tacho_times(t_start=1.0, t_stop=2.0), tk[(tk >= 1.0) & (tk < 2.0)]
    )


_CASES = [(name, {}) for name, spec in sorted(formats().items()) if spec.reader and spec.writer]
_CASES += [
    ("mcap", {"encoding": "json"}),
    ("mcap", {"compression": "lz4", "message_samples": 1000, "chunk_messages": 3}),
    ("mcap", {"write_index": False, "compression": "none"}),
]


@pytest.fixture(scope="module")
def reference():
    return reference_recording()


@pytest.mark.parametrize(
    "fmt,options",
    _CASES,
    ids=[f"{f}{'-' + '-'.join(map(str, o.values())) if o else ''}" for f, o in _CASES],
)
def test_format_conformance(reference, tmp_path, fmt, options):
    suffix = "" if formats()[fmt].directory else ".mcap" if fmt.startswith("mcap") else ".mat"
    p = write_recording(reference, tmp_path / f"rec{suffix}", format=fmt, **options)
    with read_recording(p, format=fmt) as back:
        check_recording(reference, back)
        check_lazy_matches_eager(back)
        p2 = write_recording(back, tmp_path / f"again{suffix}", format=fmt, **options)
    with read_recording(p2, format=fmt) as again:
        check_recording(reference, again)


def test_reference_itself_is_consistent(reference):
    check_lazy_matches_eager(reference)
