"""The arrow columns the view builds itself (for speed) equal rerun's own, type and values.

The viewer silently ignores a component whose arrow type differs from the one it expects
(even in field nullability: a strips column with nullable items drew "No data available"
in the orbit view), so every hand-built column is compared with what rerun-sdk's own
constructors produce for the same data.
"""

from __future__ import annotations

import numpy as np
import pytest

rr = pytest.importorskip("rerun")


def _arrow(columns):
    return [c.as_arrow_array() for c in columns]


def test_scalar_column_equals_scalars_columns():
    from rotorlab.viz.rerun_signals import scalar_column

    x = np.random.default_rng(0).standard_normal(1000)
    offsets = np.arange(5000, dtype=np.int32)  # reusable, longer than needed
    (ref,) = _arrow(rr.Scalars.columns(scalars=x))
    for col in (scalar_column(rr, x), scalar_column(rr, x, offsets)):
        assert col.component_descriptor() == rr.Scalars.descriptor_scalars()
        got = col.as_arrow_array()
        assert got.type == ref.type and got.equals(ref)


def test_scalar_column_of_several_series_equals_scalars_columns():
    """(n, k) values: one row per sample instant carrying k scalars (k series)."""
    from rotorlab.viz.rerun_signals import scalar_column

    x = np.random.default_rng(1).standard_normal((1000, 2))
    (ref,) = _arrow(rr.Scalars.columns(scalars=x))
    got = scalar_column(rr, x).as_arrow_array()
    assert got.type == ref.type and got.equals(ref)
    assert len(got) == 1000 and got[3].as_py() == list(x[3])


def test_strips_column_equals_linestrips_columns():
    from rotorlab.viz.rerun_signals import strips_column

    rng = np.random.default_rng(1)
    paths = [rng.standard_normal((5, 2)), None, rng.standard_normal((181, 2)), None]
    strips = [p for p in paths if p is not None]
    (ref,) = _arrow(rr.LineStrips2D.columns(strips=strips).partition([1, 0, 1, 0]))
    got = strips_column(rr, paths)
    assert got.component_descriptor() == rr.LineStrips2D.descriptor_strips()
    assert got.as_arrow_array().type == ref.type
    assert got.as_arrow_array().equals(ref)


def test_tensor_column_equals_bar_chart_values():
    from rotorlab.viz.rerun_signals import tensor_column

    rng = np.random.default_rng(2)
    rows = [rng.random(n) for n in (1, 7, 300)]
    ref = [
        {
            b.component_descriptor().component: b.as_arrow_array()
            for b in rr.BarChart(r).as_component_batches()
        }["BarChart:values"]
        for r in rows
    ]
    got = tensor_column(rr, rr.BarChart.descriptor_values(), rows).as_arrow_array()
    want = rr.ComponentColumn(rr.BarChart.descriptor_values(), _Batch(ref)).as_arrow_array()
    assert got.type == want.type and got.equals(want)


class _Batch:
    def __init__(self, arrays):
        import pyarrow as pa

        self._arr = pa.concat_arrays(arrays)

    def as_arrow_array(self):
        return self._arr


def test_ns_time_column_equals_time_column():
    from rotorlab.viz.rerun_signals import NsTimeColumn

    t = np.arange(1000) / 20_000.0 + 12.5
    ref = rr.TimeColumn("time", duration=t).as_arrow_array()
    got = NsTimeColumn.from_seconds(t)
    assert got.timeline_name() == "time"
    assert got.as_arrow_array().type == ref.type
    np.testing.assert_array_equal(
        got.as_arrow_array().cast("int64").to_numpy(), ref.cast("int64").to_numpy()
    )
