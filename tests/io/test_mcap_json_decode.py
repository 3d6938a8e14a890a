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


@pytest.mark.parametrize(
    ("payload", "words"),
    [
        (b"{not json", "not JSON"),
        (json.dumps({"t0_ns": 1, "sample_rate_hz": 1.0, "samples": "abc"}).encode(), "array"),
        (json.dumps({"t0_ns": 1, "sample_rate_hz": 1.0, "samples": [1.0, "x"]}).encode(), "array"),
        (json.dumps({"t0_ns": 1, "samples": [1.0]}).encode(), "sample_rate_hz"),
    ],
)
def test_malformed_json_blocks_are_decode_errors(payload, words):
    with pytest.raises(ms.DecodeError, match=words):
        ms.decode_sample_block_json(payload)
