"""Bad MCAP inputs (tests/data/bad/mcap_*): clear errors naming file, channel, offset, expectation.

Every test also checks that the input file is unchanged (hash before/after).
"""

import hashlib
import sys
from pathlib import Path

import numpy as np
import pytest

from rotorlab.errors import RecordingError
from rotorlab.io import read_recording

BAD = Path(__file__).resolve().parents[1] / "data" / "bad"


def _digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.fixture
def bad():
    """Return (path, check) where check() asserts the file was not modified."""
    seen = {}

    def get(name):
        p = BAD / name
        seen[p] = _digest(p)
        return p

    yield get
    for p, h in seen.items():
        assert _digest(p) == h, f"{p} was modified"


# (file, error regex parts that must all appear: file name, channel/key, offset, expectation)
ERRORS = [
    ("mcap_empty.mcap", ["mcap_empty.mcap", "at byte 0", "empty file", "expected an MCAP file"]),
    (
        "mcap_not_mcap.mcap",
        ["mcap_not_mcap.mcap", "at byte 0", "not an MCAP file", "expected magic"],
    ),
    (
        "mcap_truncated.mcap",
        [
            "mcap_truncated.mcap",
            "at byte 16205",
            "truncated",
            "Chunk record",
            "expected a complete MCAP",
            "--recover",
        ],
    ),
    (
        "mcap_wrong_schema.mcap",
        [
            "mcap_wrong_schema.mcap",
            "[/probe/disk_y]",
            "sensor_msgs.Range",
            "expected rotorlab.SampleBlock",
        ],
    ),
    (
        "mcap_bad_fields.mcap",
        [
            "mcap_bad_fields.mcap",
            "[/probe/disk_y]",
            "'samples' is repeated float",
            "expected repeated double",
        ],
    ),
    (
        "mcap_missing_schema.mcap",
        [
            "mcap_missing_schema.mcap",
            "[/probe/disk_y]",
            "no schema",
            "expected schema rotorlab.SampleBlock",
        ],
    ),
    (
        "mcap_nonmonotonic.mcap",
        [
            "mcap_nonmonotonic.mcap",
            "[/probe/disk_y]",
            "at message 3",
            "non-monotonic",
            "t = 1.100000 s",
            "expected t0_ns >=",
        ],
    ),
    (
        "mcap_duplicate_ts.mcap",
        [
            "mcap_duplicate_ts.mcap",
            "[/probe/disk_y]",
            "at message 3",
            "duplicate timestamp",
            "expected strictly increasing",
        ],
    ),
    (
        "mcap_tacho_nonmonotonic.mcap",
        [
            "mcap_tacho_nonmonotonic.mcap",
            "[/tacho]",
            "at pulse 7",
            "non-monotonic",
            "expected strictly increasing",
        ],
    ),
    (
        "mcap_unknown_unit.mcap",
        ["mcap_unknown_unit.mcap", "[disk_y]", "unknown unit 'inch'", "expected one of"],
    ),
    (
        "mcap_missing_unit.mcap",
        ["mcap_missing_unit.mcap", "[disk_z]", "no unit", "expected one of"],
    ),
]


@pytest.mark.parametrize("name,parts", ERRORS, ids=[e[0] for e in ERRORS])
def test_bad_file_is_a_clear_error(bad, name, parts):
    p = bad(name)
    with pytest.raises(RecordingError) as exc:
        read_recording(p)
    msg = str(exc.value)
    assert str(p) in msg
    for part in parts:
        assert part in msg, (part, msg)


@pytest.mark.parametrize("name", ["mcap_corrupt_chunk.mcap", "mcap_corrupt_zstd.mcap"])
def test_corrupted_chunk_fails_on_read_with_crc(bad, name):
    p = bad(name)
    with read_recording(p) as rec:  # opening reads only the index: fine
        rec.read("disk_y")  # disk_y's chunks are intact
        with pytest.raises(RecordingError) as exc:
            rec.read("disk_z")
    msg = str(exc.value)
    for part in (str(p), "[/probe/disk_z]", "at byte", "CRC mismatch", "expected 0x"):
        assert part in msg, (part, msg)


def test_truncated_recover_salvages_complete_chunks_and_reports_extent(bad):
    from mcap.exceptions import McapError
    from mcap.reader import NonSeekingReader, SeekingReader

    p = bad("mcap_truncated.mcap")
    # what the mcap library does with this file (why we wrap it): the seeking reader
    # misreads the cut chunk as a huge record, the non-seeking one yields a prefix then raises
    with open(p, "rb") as f, pytest.raises(McapError, match="length"):
        list(SeekingReader(f).iter_messages())
    n_lib = 0
    with open(p, "rb") as f, pytest.raises(McapError):
        for _ in NonSeekingReader(f).iter_messages(log_time_order=False):
            n_lib += 1
    with read_recording(p, recover=True) as rec:
        info = rec.backend.salvaged
        assert info["valid_bytes"] == 16205 and info["file_bytes"] == p.stat().st_size
        warn = [w for w in rec.summary().warnings if w.startswith("recovered")]
        assert len(warn) == 1 and "salvaged bytes 0-16205" in warn[0] and "0.500000 s" in warn[0]
        # independent check: same number of messages as the library's valid prefix
        # (2 probes x 1000 samples in 500-sample messages, plus 1 tacho message)
        n_ours = sum(p_.n_samples // 500 for p_ in rec.probes.values()) + 1
        assert n_ours == n_lib == 5
        # salvaged samples are exactly the generator's first 1000 samples
        sys.path.insert(0, str(BAD.parent))
        try:
            import make_bad_inputs as mbi
        finally:
            sys.path.pop(0)
        y, z, _ = mbi.signals()
        np.testing.assert_array_equal(rec.read("disk_y").samples, y[:1000])
        np.testing.assert_array_equal(rec.read("disk_z").samples, z[:1000])


def test_missing_keyphasor_is_usable_with_warning(bad):
    with read_recording(bad("mcap_no_keyphasor.mcap")) as rec:
        assert rec.tacho_times() is None and not rec.has_tacho
        assert any("no keyphasor (/tacho)" in w for w in rec.summary().warnings)


def test_keyphasor_dropout_reported_with_time(bad):
    with read_recording(bad("mcap_keyphasor_dropout.mcap")) as rec:
        w = [w for w in rec.summary().warnings if "dropout" in w]
        # pulses at 1.5 s and 1.6 s were removed: interval 1.4 -> 1.7 s is 3 revolutions
        assert w == [
            "keyphasor dropout after t = 1.400000 s: interval 0.300000 s, expected about 0.100000 s"
        ]


def test_nan_run_reported_with_offsets_and_kept(bad):
    with read_recording(bad("mcap_nan_run.mcap")) as rec:
        summ = rec.summary(scan=True)
        assert summ.nan_runs == [
            {"probe": "disk_z", "start_sample": 1234, "n_samples": 66, "t_s": 1.234}
        ]
        assert any("NaN run in probe disk_z: samples 1234-1299" in w for w in summ.warnings)
        z = rec.read("disk_z").samples
        assert z.size == 3000 and np.isnan(z[1234:1300]).all() and np.isfinite(z[:1234]).all()
        assert not rec.summary(scan=False).nan_runs  # only reported when scanned (documented)


def test_mismatched_rates_reported_not_resampled(bad):
    with read_recording(bad("mcap_mismatched_rates.mcap")) as rec:
        assert rec.probes["disk_y"].sample_rate_hz == 1000.0
        assert rec.probes["disk_z"].sample_rate_hz == 800.0
        assert rec.read("disk_z").samples.size == 2400  # as stored
        assert any(
            "different sample rates" in w and "800.0 Hz" in w for w in rec.summary().warnings
        )
        with pytest.raises(RecordingError, match=r"\[disk_z\].*never resamples"):
            next(rec.iter_blocks())


def test_committed_corpus_is_what_the_script_makes(tmp_path):
    sys.path.insert(0, str(BAD.parent))
    try:
        import make_bad_inputs as mbi
    finally:
        sys.path.pop(0)
    made = mbi.make_bad_mcap(tmp_path)
    assert {m.name for m in made} == set(mbi.CASES) | {"mcap_cases.json"}
    for m in made:
        assert m.read_bytes() == (BAD / m.name).read_bytes(), m.name


def test_chunk_crc_function_is_zlibs_crc32():
    """The chunk check's CRC (ISA-L when installed) is MCAP's CRC-32: zlib's polynomial.

    Checked on buffers whose lengths hit every tail case of a SIMD kernel (0-300 bytes) and
    on a chunk-sized buffer, against :func:`zlib.crc32` (the MCAP writer's CRC)."""
    import zlib

    from rotorlab.io.mcap.file import crc32

    rng = np.random.default_rng(7)
    data = rng.integers(0, 256, 5_000_003, dtype=np.uint8).tobytes()
    assert crc32(data) == zlib.crc32(data)
    for n in range(301):
        assert crc32(data[:n]) == zlib.crc32(data[:n]), n
    assert crc32(memoryview(data)[3:1003]) == zlib.crc32(data[3:1003])
