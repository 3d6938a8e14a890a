"""Dwell/ramp segments of a speed trace as a table.

The detector itself (:func:`segment_speed`, :class:`Segment`) lives in
:mod:`rotorlab.segmentation`, one level below io and signal, so the recording summary and the
order tracker use the same one; it is re-exported here for the signal package.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from rotorlab.segmentation import Segment, segment_speed

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

__all__ = ["Segment", "segment_speed", "segments_to_dataframe"]


def segments_to_dataframe(segments: list[Segment]) -> pd.DataFrame:
    """Table of segments with unit-suffixed columns."""
    import pandas as pd

    return pd.DataFrame(
        {
            "kind": [s.kind for s in segments],
            "t_start_s": [s.t_start_s for s in segments],
            "t_stop_s": [s.t_stop_s for s in segments],
            "duration_s": [s.duration_s for s in segments],
            "mean_rpm": [s.mean_rpm for s in segments],
            "std_rpm": [s.std_rpm for s in segments],
            "min_rpm": [s.min_rpm for s in segments],
            "max_rpm": [s.max_rpm for s in segments],
            "rate_rpm_per_s": [s.rate_rpm_per_s for s in segments],
            "n_revolutions": [s.n_revolutions for s in segments],
            "settle_s": [s.settle_s for s in segments],
        }
    )
