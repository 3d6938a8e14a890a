"""MCAP reader/writer: round trips, laziness, foreign layouts, third-party tools."""

import json
import shutil
import subprocess

import numpy as np
import pytest

from rotorlab.errors import MappingError
from rotorlab.io import Recording, read_recording, write_recording
from rotorlab.io.mcap import schema as ms

FS = 5000.0


@pytest.fixture(scope="module")
def rec():
    rng = np.random.default_rng(7)
    n = 123_457  # not a multiple of the message size
    y = rng.normal(size=n) * 1e-5
    z = rng.normal(size=n) * 1e-2  # mm
    t0 = 1_765_000_000.0  # Unix-epoch clock: relative times must stay exact
    pulses = t0 + np.arange(0.013, n / FS, 0.04)
    return Recording.from_arrays(
        probes={
            "disk_y": (y, FS, 0.0, 0.2),
            "disk_z": {
                "samples": z,
                "sample_rate_hz": FS,
                "direction_deg": 90.0,
                "axial_position_m": 0.2,
                "unit": "mm",
                "sensor": "laser",
            },
        },
        tacho_times_s=pulses,
        speed_rpm=(np.linspace(1490.0, 1510.0, 240), 10.0),
        metadata={
            "rig": "laval",
            "rotor_model": "laval_aniso",
            "dwell_setpoints_rpm": [1500.0],
            "gravity_direction_deg": 90.0,
            "extra": {"operator": "x"},
        },
        t0_s=t0,
    )


def _same(a, b):
    for name in a.probes:
        np.testing.assert_array_equal(a.read_raw(name), b.read_raw(name))  # bit-exact
        pa, pb = a.probes[name], b.probes[name]
        assert (pa.unit, pa.direction_deg, pa.axial_position_m, pa.sample_rate_hz, pa.sensor) == (
            pb.unit,
            pb.direction_deg,
            pb.axial_position_m,
            pb.sample_rate_hz,
            pb.sensor,
        )
        assert pa.t0_ns == pb.t0_ns
    np.testing.assert_array_equal(a.tacho_times_ns(), b.tacho_times_ns())
    np.testing.assert_array_equal(a.speed().samples, b.speed().samples)
    assert a.metadata == b.metadata


@pytest.mark.parametrize(
    "encoding,compression", [("protobuf", "zstd"), ("protobuf", "lz4"), ("json", "zstd")]
)
def test_round_trip_bit_exact(rec, tmp_path, encoding, compression):
    p = write_recording(rec, tmp_path / "r.mcap", encoding=encoding, compression=compression)
    with read_recording(p) as back:
        _same(rec, back)
        assert back.backend.warnings() == []  # rotorlab file: opened from its index


def test_window_reads_only_needed_chunks(rec, tmp_path):
    p = write_recording(rec, tmp_path / "r.mcap", message_samples=1000, chunk_messages=8)
    with read_recording(p) as back:
        f = back.backend.file
        opened = []
        orig = f.chunk_data
        f.chunk_data = lambda k: (opened.append(k), orig(k))[1]
        s = back.read("disk_y", t_start=10.0, t_stop=10.5)
        # 0.5 s = 2500 samples = 3 messages of 1000, inside one 8-message chunk (1.6 s) or two
        assert 1 <= len(set(opened)) <= 2
        topics = {f._chunk_topics(f.chunks[k]) for k in opened}
        assert topics == {"/probe/disk_y"}  # no chunk of another channel decompressed
        np.testing.assert_array_equal(
            s.samples, rec.read("disk_y", t_start=10.0, t_stop=10.5).samples
        )
        assert s.t0_s == pytest.approx(10.0, abs=1e-12)


def test_windows_in_any_order_read_the_same_samples(rec, tmp_path):
    """The chunk cache drops the chunks a window has passed (the last one stays for the
    next window): windows read in file order, backwards, overlapping and interleaved between
    probes give exactly the samples of one whole read, and a passed chunk is decompressed
    again only when a later window needs it."""
    p = write_recording(rec, tmp_path / "r.mcap", message_samples=1000, chunk_messages=4)
    with read_recording(p) as back:
        full = {q: back.read_raw(q) for q in back.probes}
        f = back.backend.file
        n = full["disk_y"].size
        rng = np.random.default_rng(3)
        edges = np.sort(rng.integers(0, n, 40))
        spans = list(zip(edges[:-1], edges[1:], strict=True))
        spans += spans[::-1] + [(0, n), (n // 3, n // 3 + 7000), (n // 3 - 50, n // 3 + 50)]
        for a, b in spans:
            for q in ("disk_y", "disk_z"):
                np.testing.assert_array_equal(back.read_raw(q, start=a, stop=b), full[q][a:b])
        assert len(f._cache) <= f._cache_size
        # a sequential read keeps only its last chunk of the probe
        back.read_raw("disk_y")
        topics = [f._chunk_topics(f.chunks[k]) for k in f._cache]
        assert topics.count("/probe/disk_y") == 1


def test_decoders_agree_with_protobuf_runtime():
    x = np.random.default_rng(1).normal(size=4321)
    data = ms.encode_sample_block(-5, 20000.0, x)
    fast = ms.decode_sample_block(data)
    ref = ms.decode_sample_block_upb(data)
    assert fast[0] == ref[0] == -5 and fast[1] == ref[1] == 20000.0
    np.testing.assert_array_equal(fast[2], ref[2])


@pytest.mark.parametrize("t0", [0, 1, 1_768_471_200_000_000_000, -5, 2**63 - 1, -(2**63)])
@pytest.mark.parametrize("rate", [0.0, 20000.0])
@pytest.mark.parametrize("n", [0, 1, 10_000])
def test_writer_layout_fast_path_agrees_with_protobuf_runtime(t0, rate, n):
    """Every t0/rate/length corner (zero fields are omitted by proto3, negative t0 is a
    10-byte varint, an empty block has no samples field): the writer-order fast path or,
    where it does not apply, the general field loop gives the upb values; a message with
    an extra or reordered field goes the general way and still decodes."""
    x = np.random.default_rng(n).normal(size=n)
    data = ms.encode_sample_block(t0, rate, x)
    ref = ms.decode_sample_block_upb(data)
    for d in (data, memoryview(data), data + b"\x28\x07"):  # trailing unknown varint field 5
        got = ms.decode_sample_block(d)
        assert got[0] == ref[0] == t0 and got[1] == ref[1] == rate
        np.testing.assert_array_equal(got[2], ref[2])
        assert ms.decode_sample_block(d, header_only=True) == (t0, rate, n)
    if n:  # truncated inside the samples: an error, not a short block
        with pytest.raises(ms.DecodeError, match="runs past the message end"):
            ms.decode_sample_block(data[:-3])


def test_third_party_json_without_index_or_summary(rec, tmp_path):
    """A simple logger: JSON messages, no rotorlab.index, no summary section."""
    from mcap.writer import IndexType, Writer

    p = tmp_path / "logger.mcap"
    y = rec.read_raw("disk_y")[:20000]
    with open(p, "wb") as f:
        w = Writer(
            f,
            use_summary_offsets=False,
            index_types=IndexType.NONE,
            use_statistics=False,
            repeat_channels=False,
            repeat_schemas=False,
        )
        w.start()
        sid = w.register_schema(
            ms.SAMPLE_BLOCK, "jsonschema", json.dumps(ms.SAMPLE_BLOCK_JSONSCHEMA).encode()
        )
        cid = w.register_channel(
            "/probe/disk_y",
            "json",
            sid,
            {"unit": "m", "direction_deg": "0", "axial_position_m": "0.2"},
        )
        for k in range(0, 20000, 2500):
            t0 = 1_000_000_000 + k * 200_000
            body = {"t0_ns": str(t0), "sample_rate_hz": FS, "samples": y[k : k + 2500].tolist()}
            w.add_message(cid, t0, json.dumps(body).encode(), t0)
        w.finish()
    with read_recording(p) as back:
        np.testing.assert_array_equal(back.read_raw("disk_y"), y)
        assert back.tacho_times() is None
        warns = back.summary().warnings
        assert any("scanning" in w or "no summary" in w for w in warns), warns
        assert any("no keyphasor" in w for w in warns)


def test_chunks_shared_by_channels_stay_cached_across_probe_reads(rec, tmp_path):
    """A logger that puts both probes' messages in the same chunks (the mcap library's
    default layout): after a window of disk_y, the window of disk_z over the same span
    decompresses no chunk again (the cache drops passed chunks only when they hold the
    read channel alone)."""
    from mcap.writer import Writer

    p = tmp_path / "mixed.mcap"
    y, z = rec.read_raw("disk_y")[:40000], rec.read_raw("disk_z")[:40000]
    with open(p, "wb") as f:
        w = Writer(f, chunk_size=200_000)
        w.start()
        sid = w.register_schema(ms.SAMPLE_BLOCK, "protobuf", ms.file_descriptor_set())
        meta = {"unit": "m", "direction_deg": "0", "axial_position_m": "0.2"}
        cids = [w.register_channel(f"/probe/{q}", "protobuf", sid, meta) for q in ("y", "z")]
        for k in range(0, 40000, 2500):
            t0 = 1_000_000_000 + k * 200_000
            for cid, x in zip(cids, (y, z), strict=True):
                w.add_message(cid, t0, ms.encode_sample_block(t0, FS, x[k : k + 2500]), t0)
        w.finish()
    with read_recording(p) as back:
        f = back.backend.file
        assert all(len(c.message_index_offsets) == 2 for c in f.chunks) and len(f.chunks) >= 3
        f._cache.clear()  # opening scanned every chunk (no rotorlab.index)
        missed = []  # chunks decompressed
        orig = f.chunk_data
        f.chunk_data = lambda k: (missed.append(k) if k not in f._cache else None, orig(k))[1]
        a = back.read_raw("y", start=5000, stop=30000)
        n_y = len(missed)
        b = back.read_raw("z", start=5000, stop=30000)
        np.testing.assert_array_equal(a, y[5000:30000])
        np.testing.assert_array_equal(b, z[5000:30000])
        assert 2 <= n_y <= f._cache_size  # the window spans several chunks
        assert len(missed) == n_y  # disk_z's read of the same span found them all cached


def test_foreign_layout_needs_mapping_and_mapping_reads_it(tmp_path):
    """One value per message, protobuf-free JSON with other topic/field names."""
    from mcap.writer import Writer

    p = tmp_path / "foreign.mcap"
    vals = np.round(np.sin(np.arange(500) * 0.1), 6)
    with open(p, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("Reading", "jsonschema", b'{"type":"object"}')
        cid = w.register_channel("/laser/h", "json", sid)
        kid = w.register_channel("/kp", "json", sid)
        for i, v in enumerate(vals):
            t = 2_000_000_000 + i * 1_000_000  # 1 kHz
            w.add_message(
                cid,
                t,
                json.dumps({"value_mm": v, "stamp": {"sec": 2, "nsec": i * 1_000_000}}).encode(),
                t,
            )
        for i in range(5):
            t = 2_000_000_000 + i * 100_000_000
            w.add_message(kid, t, b"{}", t)
        w.finish()
    with pytest.raises(MappingError) as exc:
        read_recording(p)
    msg = str(exc.value)
    assert str(p) in msg and "/laser/h [Reading (jsonschema), json, 500 messages]" in msg
    mapping = {
        "probes": {
            "disk_y": {
                "topic": "/laser/h",
                "field": "value_mm",
                "time_field": "stamp",
                "unit": "mm",
                "direction_deg": 0,
                "sample_rate_hz": 1000,
            }
        },
        "tacho": {"topic": "/kp"},
    }
    with read_recording(p, mapping=mapping) as back:
        s = back.read("disk_y")
        np.testing.assert_array_equal(s.samples, vals * 1e-3)
        assert back.probes["disk_y"].sample_rate_hz == 1000.0
        np.testing.assert_allclose(back.tacho_times(), np.arange(5) * 0.1, atol=1e-12)
    bad = dict(mapping, probes={"disk_y": dict(mapping["probes"]["disk_y"], topic="/nope")})
    with pytest.raises(MappingError, match=r"names topics \['/nope'\].*topics found: .*/laser/h"):
        read_recording(p, mapping=bad)


def test_mapping_file_errors_name_the_key(tmp_path):
    m = tmp_path / "map.toml"
    m.write_text('[probes.disk_y]\ntopic = "/a"\nfield = "v"\nunit = "inch"\ndirection_deg = 0\n')
    from rotorlab.io.mcap.mapping import load_mapping

    with pytest.raises(
        MappingError, match=r"map.toml \[probes.disk_y.unit\].*'inch'.*expected one of"
    ):
        load_mapping(m)


@pytest.mark.skipif(shutil.which("rerun") is None, reason="rerun CLI not installed")
def test_rerun_accepts_rotorlab_files(rec, tmp_path):
    p = write_recording(rec, tmp_path / "r.mcap")
    out = tmp_path / "r.rrd"
    env = {"RERUN_ANALYTICS": "0", "PATH": "/usr/bin:/bin"}
    r = subprocess.run(
        [shutil.which("rerun"), "mcap", "check", str(p)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    import re

    status = re.findall(r"^(\w+)\s+\d+\s+\d+\s+(/\S+)", r.stdout, re.M)
    assert sorted(status) == [
        ("ok", "/probe/disk_y"),
        ("ok", "/probe/disk_z"),
        ("ok", "/speed"),
        ("ok", "/tacho"),
    ], r.stdout
    r = subprocess.run(
        [shutil.which("rerun"), "mcap", "convert", str(p), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert r.returncode == 0 and out.stat().st_size > 0, r.stderr
    assert "/probe/disk_y" in r.stderr + r.stdout


def test_foreign_protobuf_schema_timestamped_probe(tmp_path):
    """Another protobuf schema, one value per message, no sample rate -> timestamped probe."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    from mcap.writer import Writer

    F = descriptor_pb2.FieldDescriptorProto
    fd = descriptor_pb2.FileDescriptorProto(
        name="acme/laser.proto", package="acme", syntax="proto3"
    )
    m = fd.message_type.add(name="Laser")
    m.field.add(name="value", number=1, type=F.TYPE_FLOAT, label=F.LABEL_OPTIONAL)
    m.field.add(name="stamp_us", number=2, type=F.TYPE_INT64, label=F.LABEL_OPTIONAL)
    pool = descriptor_pool.DescriptorPool()
    pool.Add(fd)
    Laser = message_factory.GetMessageClass(pool.FindMessageTypeByName("acme.Laser"))
    fds = descriptor_pb2.FileDescriptorSet(file=[fd]).SerializeToString()
    stamps_us = np.cumsum(np.r_[0, np.full(99, 250), 400, np.full(99, 250)])  # irregular once
    vals = np.float32(np.linspace(-1, 1, stamps_us.size))  # float32 on the wire
    p = tmp_path / "acme.mcap"
    with open(p, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("acme.Laser", "protobuf", fds)
        cid = w.register_channel("/acme/laser", "protobuf", sid)
        for i, (s, v) in enumerate(zip(stamps_us, vals, strict=True)):
            msg = Laser(value=float(v), stamp_us=int(s))
            w.add_message(cid, 5_000_000 + i, msg.SerializeToString(), 5_000_000 + i)
        w.finish()
    mapping = {
        "probes": {
            "disk_z": {
                "topic": "/acme/laser",
                "field": "value",
                "time_field": "stamp_us",
                "time_unit": "us",
                "unit": "mm",
                "direction_deg": 90,
            }
        }
    }
    with read_recording(p, mapping=mapping) as rec:
        assert rec.probes["disk_z"].sample_rate_hz is None
        s = rec.read("disk_z", t_start=0.02, t_stop=0.03)
        sel = (stamps_us >= 20_000) & (stamps_us < 30_000)
        np.testing.assert_array_equal(s.samples, vals[sel].astype(np.float64) * 1e-3)  # exact
        np.testing.assert_allclose(s.times(), stamps_us[sel] * 1e-6, rtol=0, atol=1e-12)
        blocks = list(rec.iter_blocks(block_s=0.05))
        np.testing.assert_array_equal(
            np.concatenate([b.samples["disk_z"] for b in blocks]), vals.astype(np.float64) * 1e-3
        )
