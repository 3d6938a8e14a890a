"""The figure set of a correlation report: measured vs predicted order tracks, ranges,
resonances, updating (:func:`correlation_figures`).

The figures themselves: :mod:`rotorlab.viz.bode_plots` (Bode and polar overlays),
:mod:`rotorlab.viz.campbell_plots` (Campbell diagram, range bars),
:mod:`rotorlab.viz.update_plots` (model updating); shared colours, markers and the
Figure factory: :mod:`rotorlab.viz.correlation_style`.

Only matplotlib's object-oriented API is used (Agg canvas, no pyplot, no backend
switching); matplotlib is imported inside the functions. Every function takes
plain OrderTracks and feature objects (anything with ``lo_rpm``/``hi_rpm`` for a
range, ``speed_rpm``/``order``/``probe`` for a resonance), so the figures work for
recordings and for test logs alike.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.viz.bode_plots import plot_bode, plot_polar
from rotorlab.viz.campbell_plots import plot_campbell_correlation, plot_range_bars
from rotorlab.viz.correlation_style import FigureSpec, order_curve
from rotorlab.viz.update_plots import plot_update

if TYPE_CHECKING:  # pragma: no cover
    from rotorlab.ordertrack import OrderTrack


def _orders_present(track: OrderTrack | None, wanted: Sequence[int]) -> list[int]:
    if track is None or len(track) == 0:
        return []
    have = set(np.unique(track.order).tolist())
    return [o for o in wanted if o in have]


def correlation_figures(result: Any, *, orders: Sequence[int] = (1, 2)) -> list[FigureSpec]:
    """Every figure of a correlation report, in report order.

    Parameters
    ----------
    result
        A :class:`rotorlab.correlate.result.CorrelationResult`.
    orders
        Orders drawn as Bode plots (those present in the measured track, or in the
        prediction for a test log).

    Returns
    -------
    list of FigureSpec
    """
    meas = getattr(result, "measured", None)
    pred = getattr(result, "predicted", None)
    kind = getattr(result, "measured_kind", "recording")
    mlabel = "test log" if kind == "testlog" else "measured"
    base = meas if meas is not None and len(meas) else pred
    specs: list[FigureSpec] = []
    probes: list[str] = []
    if base is not None:
        probes = list(dict.fromkeys(str(p) for p in base.probe))
    bode_orders = _orders_present(base, orders)
    directions: dict[str, float] = {}
    for r in list(result.predicted_resonances or ()) + list(result.measured_resonances or ()):
        if np.isfinite(getattr(r, "direction_deg", np.nan)):
            directions.setdefault(str(r.probe), float(r.direction_deg))
    for probe in probes:
        for order in bode_orders:
            if order_curve(meas, probe, order) is None and order_curve(pred, probe, order) is None:
                continue
            fig = plot_bode(
                meas,
                pred,
                probe=probe,
                order=order,
                measured_ranges=result.measured_ranges,
                predicted_ranges=result.predicted_ranges,
                measured_resonances=result.measured_resonances,
                predicted_resonances=result.predicted_resonances,
                measured_label=mlabel,
                probe_direction_deg=directions.get(probe, float("nan")),
            )
            specs.append(
                FigureSpec(
                    name=f"bode_{_safe(probe)}_{order}X.png",
                    title=f"Bode {probe} {order}X",
                    caption=(
                        f"{order}X amplitude (µm pk-pk) and phase lag (deg, increasing downward) "
                        f"at {probe}: "
                        + (
                            f"{mlabel} dwell points as markers (shape = flag), ramps as a thin "
                            "line, "
                            if kind != "testlog"
                            else "observed resonance bands of the test log shaded blue, "
                        )
                        + "prediction as a red line (dotted where the model is unstable); "
                        f"shaded: unstable ranges (red predicted, blue hatched {mlabel}); "
                        "vertical lines: resonance peaks."
                    ),
                    figure=fig,
                )
            )
    if 1 in bode_orders and meas is not None and len(meas):
        for probe in probes:
            specs.append(
                FigureSpec(
                    name=f"polar_{_safe(probe)}_1X.png",
                    title=f"Polar {probe} 1X",
                    caption=(
                        f"1X vector at {probe}: radius µm pk-pk, angle = phase lag (0° at top, "
                        "lag increasing clockwise), measured dwells (labels in rpm) vs prediction."
                    ),
                    figure=plot_polar(meas, pred, probe=probe, order=1, measured_label=mlabel),
                )
            )
    rng_speed = None
    if base is not None and len(base):
        rng_speed = (float(np.min(base.speed_rpm)), float(np.max(base.speed_rpm)))
    specs.append(
        FigureSpec(
            name="campbell.png",
            title="Campbell diagram",
            caption=(
                "Model natural frequencies (fixed frame, rad/s) vs speed with the excitation "
                f"lines; filled circles: {mlabel} resonances, open: predicted; shaded: unstable "
                f"ranges (red predicted, blue hatched {mlabel})."
            ),
            figure=plot_campbell_correlation(
                getattr(result, "campbell", None),
                measured_resonances=result.measured_resonances,
                predicted_resonances=result.predicted_resonances,
                measured_ranges=result.measured_ranges,
                predicted_ranges=result.predicted_ranges,
                speed_range_rpm=rng_speed,
                measured_label=mlabel,
            ),
        )
    )
    specs.append(
        FigureSpec(
            name="ranges.png",
            title="Unstable ranges",
            caption=(
                f"Unstable speed ranges, {mlabel} (blue) vs predicted (red), one row per pair, "
                f"with edge errors ({mlabel} − predicted) and overlap (Jaccard index)."
            ),
            figure=plot_range_bars(result.range_pairs, measured_label=mlabel),
        )
    )
    if getattr(result, "update", None) is not None:
        specs.append(
            FigureSpec(
                name="update.png",
                title="Model updating",
                caption=(
                    "Left: each updated parameter as final/initial value with its 1σ "
                    "uncertainty (orange at a bound). Right: mismatch metrics before (grey) "
                    "and after (green) updating, relative to before, with the values."
                ),
                figure=plot_update(result.update),
            )
        )
    return specs


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
