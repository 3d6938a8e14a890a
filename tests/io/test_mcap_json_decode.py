"""JSON SampleBlock decoding: the fast parser and the standard-library fallback agree bit for bit."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rotorlab.io.mcap import schema as ms


def test_fast_and_fallback_paths_decode_the_same_bits():
    rng = np.random.default_rng(3)
    x = rng.normal(size=5000) * 10.0 ** rng.integers(-300, 300, 5000)
    x[:4] = [5e-324, -0.0, 2.2250738585072014e-308, 1.7976931348623157e308]
    finite = ms.encode_sample_block_json(123, 20000.0, x)  # orjson path
    t0, fs, got = ms.decode_sample_block_json(finite)
    assert (t0, fs) == (123, 20000.0)
    assert np.array_equal(got.view(np.int64), x.view(np.int64))
    y = x.copy()
    y[[10, 11, 12]] = [np.nan, np.inf, -np.inf]  # Python's json writes NaN/Infinity tokens
    _, _, got = ms.decode_sample_block_json(ms.encode_sample_block_json(1, 1.0, y))
    assert np.array_equal(got.view(np.int64), y.view(np.int64))


def test_plain_blocks_match_the_standard_library_bit_for_bit():
    # the writer's own blocks (simdjson path) against json.loads, which rounds correctly
    rng = np.random.default_rng(7)
    x = rng.normal(size=3000) * 1e-5
    x[:5] = [0.0, -0.0, 1.0, 123456789.0, 5e-324]
    data = ms.encode_sample_block_json(1_768_471_200_000_000_000, 20000.0, x)
    t0, fs, got = ms.decode_sample_block_json(memoryview(b"pad" + data)[3:])
    ref = np.fromiter(json.loads(data)["samples"], dtype=np.float64)
    assert (t0, fs) == (1_768_471_200_000_000_000, 20000.0)
    assert np.array_equal(got.view(np.int64), ref.view(np.int64))
    assert np.array_equal(got.view(np.int64), x.view(np.int64))
    # integers in the array and a proto3-style string t0 decode as the general path does
    t0, _, got = ms.decode_sample_block_json(
        b'{"t0Ns": "42", "sampleRateHz": 10, "samples": [1, -2, 9007199254740993]}'
    )
    assert t0 == 42 and got.tolist() == [1.0, -2.0, float(9007199254740993)]


@pytest.mark.parametrize(
    ("payload", "words"),
    [
        (b"{not json", "not JSON"),
        (json.dumps({"t0_ns": 1, "sample_rate_hz": 1.0, "samples": "abc"}).encode(), "array"),
        (json.dumps({"t0_ns": 1, "sample_rate_hz": 1.0, "samples": [1.0, "x"]}).encode(), "array"),
        (
            json.dumps({"t0_ns": 1, "sample_rate_hz": 1.0, "samples": [1.0, [2.0]]}).encode(),
            "array",
        ),
        (json.dumps({"t0_ns": 1, "samples": [1.0]}).encode(), "sample_rate_hz"),
    ],
)
def test_malformed_json_blocks_are_decode_errors(payload, words):
    with pytest.raises(ms.DecodeError, match=words):
        ms.decode_sample_block_json(payload)
