"""Default blueprint of the rotorlab Rerun view (layout described in docs/rerun-view.md).

Left: one time-series view per probe (raw + 1X + 2X on ``time``), the speed with the
keyphasor marks, and for the current window (dwell or ramp) the orbit, the order vectors and the
spectrum. Right: the speed-axis comparison plots (amplitude and phase per probe, the
Campbell diagram) and the notes (what is shown and what was left out).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

#: Half width of the cursor-centred window of the probe traces [s].
SCOPE_HALF_WIDTH_S = 0.3


def build_blueprint(
    rrb: Any,
    *,
    probes: Sequence[str],
    shared_raw: bool = False,
    has_signals: bool,
    has_windows: bool,
    has_campbell: bool,
    compare_probes: Sequence[str],
    plot_bounds: tuple[list[float], list[float]],
) -> Any:
    """The :class:`rerun.blueprint.Blueprint` for the given content.

    ``shared_raw``: the raw traces of all ``probes`` are the series of one entity
    ``/signals`` (one row per sample instant); each probe's trace view then shows that
    entity with only its own series visible. Likewise for ``/signals/filtered`` (the 1X
    and 2X waveforms of all probes, 1X then 2X per probe, when they share one time grid),
    else the view shows ``/signals/<probe>/**`` (its own 1X, 2X).
    """
    import rerun as rr

    left = []
    scope = rr.VisibleTimeRange(
        "time",
        start=rr.TimeRangeBoundary.cursor_relative(seconds=-SCOPE_HALF_WIDTH_S),
        end=rr.TimeRangeBoundary.cursor_relative(seconds=SCOPE_HALF_WIDTH_S),
    )
    if has_signals:
        for k, p in enumerate(probes):
            # the shared entities (when logged) with only this probe's series visible
            own = [i == k for i in range(len(probes))]
            overrides = {
                "/signals/filtered": rr.SeriesLines.from_fields(
                    visible_series=[v for v in own for _ in (1, 2)]
                )
            }
            if shared_raw:
                overrides["/signals"] = rr.SeriesLines.from_fields(visible_series=own)
            left.append(
                rrb.TimeSeriesView(
                    origin=f"/signals/{p}",
                    contents=[
                        "+ /signals" if shared_raw else f"+ /signals/{p}",
                        "+ /signals/filtered",
                        f"+ /signals/{p}/**",
                    ],
                    overrides=overrides,
                    name=f"{p}: raw, 1X, 2X [um], time cursor +-{SCOPE_HALF_WIDTH_S:g} s",
                    plot_legend=rrb.PlotLegend(corner="RightTop"),
                    time_ranges=scope,
                )
            )
        left.append(
            rrb.TimeSeriesView(
                origin="/speed",
                name="speed [rpm] and keyphasor marks",
                plot_legend=rrb.PlotLegend(corner="LeftTop"),
                axis_x=rrb.TimeAxis(link="LinkToGlobal"),
            )
        )
    if has_windows:
        left.append(
            rrb.Horizontal(
                rrb.Spatial2DView(
                    origin="/window/orbit", name="orbit y-z [um] (z up): raw, 1X, 2X"
                ),
                rrb.Spatial2DView(
                    origin="/window/vectors", name="1X/2X vectors [um] (Re right, Im up)"
                ),
                rrb.BarChartView(
                    origin="/window/spectrum", name="full spectrum [um] vs [Hz], < 0: backward"
                ),
            )
        )
    bx, by = plot_bounds
    bounds = rrb.VisualBounds2D(x_range=bx, y_range=by)
    right = []
    for p in compare_probes:
        right.append(
            rrb.Horizontal(
                rrb.Spatial2DView(
                    origin=f"/compare/{p}/amplitude",
                    name=f"{p}: amplitude vs speed (points measured, lines model)",
                    visual_bounds=bounds,
                ),
                rrb.Spatial2DView(
                    origin=f"/compare/{p}/phase",
                    name=f"{p}: phase lag vs speed",
                    visual_bounds=bounds,
                ),
            )
        )
    notes = rrb.Tabs(
        rrb.TextDocumentView(origin="/notes", name="notes"),
        rrb.TextDocumentView(origin="/window/info", name="current window"),
    )
    if has_campbell:
        right.append(
            rrb.Horizontal(
                rrb.Spatial2DView(
                    origin="/compare/campbell",
                    name="Campbell: model branches, 1X/2X, resonances",
                    visual_bounds=bounds,
                ),
                notes,
            )
        )
    else:
        right.append(notes)
    root = (
        rrb.Horizontal(rrb.Vertical(*left), rrb.Vertical(*right)) if left else rrb.Vertical(*right)
    )
    return rrb.Blueprint(
        root,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline="time"),
        auto_views=False,
    )
