"""The driver's parts on their own: probe pairing, windowed read-ahead, flag statistics,
and the structure of the package (no private cross-module imports, no cycles)."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from rotorlab.io import Recording
from rotorlab.signal.flags import CLIP_BLOCK, clip_stats, growth_rate
from rotorlab.signal.pairs import orthogonal_pairs
from rotorlab.signal.readahead import read_ahead

SIGNAL = Path(__file__).resolve().parents[2] / "rotorlab" / "signal"


def _rec(probes):
    n = 2000
    x = np.sin(np.arange(n) * 0.01)
    return Recording.from_arrays(
        probes={name: (x, 1000.0, d, ax) for name, (d, ax) in probes.items()},
        tacho_times_s=np.arange(0.0, 2.0, 0.1),
    )


def test_orthogonal_pairs_rules():
    rec = _rec(
        {
            "a_y": (0.0, 0.3),
            "a_z": (90.0, 0.3),
            "b_y": (45.0, 0.5),
            "b_z": (170.0, 0.5),  # 125 deg from b_y: outside 60-120 deg
            "c_y": (-30.0, 0.7),
            "c_z": (30.0, 0.7),  # 60 deg: the edge is paired
            "d": (0.0, 0.9),  # alone at its axial position
        }
    )
    names = list(rec.probes)
    assert orthogonal_pairs(rec, names) == [("a_y", "a_z"), ("c_y", "c_z")]
    # a probe joins one pair at most; the order of the names decides
    rec3 = _rec({"p": (0.0, 0.1), "q": (90.0, 0.1), "r": (100.0, 0.1)})
    assert orthogonal_pairs(rec3, ["p", "q", "r"]) == [("p", "q")]
    assert orthogonal_pairs(rec3, ["p", "r", "q"]) == [("p", "r")]


@pytest.mark.parametrize("prefetch", [False, True])
def test_read_ahead_yields_each_window_in_order(prefetch):
    rec = _rec({"a": (0.0, 0.1), "b": (90.0, 0.1)})
    spans = [(0.0, 0.5), None, (0.25, 1.0), (1.5, 2.0)]
    got = list(read_ahead(rec, ["a", "b"], spans, prefetch=prefetch))
    assert len(got) == len(spans)
    assert got[1] == {}
    for span, sigs in zip(spans, got, strict=True):
        if span is None:
            continue
        ref = rec.read_many(["a", "b"], t_start=span[0], t_stop=span[1])
        for p in ("a", "b"):
            np.testing.assert_array_equal(sigs[p].samples, ref[p].samples)


def _clip_plain(x):
    hi, lo = x.max(), x.min()
    tol = 1e-12 * max(abs(hi), abs(lo), 1e-300)
    frac = max(np.count_nonzero(x >= hi - tol), np.count_nonzero(x <= lo + tol)) / x.size
    return float(frac), float(lo), float(hi)


@pytest.mark.parametrize("n", [10, 4 * CLIP_BLOCK - 1, 4 * CLIP_BLOCK, 100_003])
def test_clip_stats_blocks_equal_the_plain_count(n):
    rng = np.random.default_rng(n)
    noise = rng.standard_normal(n)
    clipped = np.clip(noise, -0.5, 0.7)  # flat tops in many blocks
    spikes = noise.copy()
    spikes[::997] = 9.0  # the maximum in every block, a few samples each
    spikes[-1] = -9.0  # the minimum only in the tail
    for x in (noise, clipped, spikes, np.full(n, 2.0)):
        assert clip_stats(x) == _clip_plain(x)


def test_growth_rate_is_the_least_squares_slope_of_the_log_envelope():
    t = np.linspace(0.0, 10.0, 50)
    e = 3e-6 * np.exp(0.4 * t) * (1.0 + 0.01 * np.sin(7.0 * t))
    ref = np.polyfit(t, np.log(e), 1)[0]
    assert growth_rate(t, e) == pytest.approx(ref, rel=1e-12)
    assert growth_rate(t, e) == pytest.approx(0.4, abs=2e-3)  # the ripple biases little
    e[::3] = 0.0  # non-positive values are left out
    assert growth_rate(t, e) == pytest.approx(np.polyfit(t[e > 0], np.log(e[e > 0]), 1)[0])
    assert np.isnan(growth_rate(t[:2], e[:2]))


def _imports(path: Path) -> list[tuple[str, str]]:
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("rotorlab"):
            out += [(node.module, a.name) for a in node.names]
        elif isinstance(node, ast.Import):
            out += [(a.name, "") for a in node.names if a.name.startswith("rotorlab")]
    return out


def test_signal_modules_import_no_private_names_and_form_no_cycle():
    graph: dict[str, set[str]] = {}
    for f in sorted(SIGNAL.glob("*.py")):
        mod = f"rotorlab.signal.{f.stem}"
        graph[mod] = set()
        for module, name in _imports(f):
            # private *modules* (rotorlab/_repr.py) are fine, private names of a module not
            target = SIGNAL.parents[1].joinpath(*module.split("."), name)
            is_module = target.with_suffix(".py").exists() or target.is_dir()
            assert is_module or not name.startswith("_"), f"{mod} imports {module}.{name}"
            if module.startswith("rotorlab.signal."):
                graph[mod].add(module)
        assert len(f.read_text().splitlines()) <= 600, f"{f.name} has more than 600 lines"
    state: dict[str, int] = {}

    def visit(m, path):
        state[m] = 1
        for d in graph.get(m, ()):
            assert state.get(d) != 1, f"import cycle {' -> '.join([*path, d])}"
            if d in graph and d not in state:
                visit(d, [*path, d])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [m])
