"""What every correlation figure shares: the colours of the two sides, markers by flag,
units, the Figure factory (Agg canvas, no pyplot), shaded unstable ranges and the
per-probe, per-order curves of an order track.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from rotorlab.ordertrack import OrderTrack


#: Colours of the two sides (measured / predicted) used in every figure.
MEASURED_COLOR = "tab:blue"
PREDICTED_COLOR = "tab:red"
#: Marker per measured-point flag; the first flag word found wins.
FLAG_MARKERS: dict[str, tuple[str, str]] = {
    "": ("o", "clean"),
    "unstable": ("^", "unstable"),
    "clipped": ("x", "clipped"),
    "transient": ("s", "transient"),
    "sustained": ("v", "sustained nonsync (on the stopper)"),
    "tacholess": ("D", "tacholess (no phase)"),
}
#: Flag words in the order they pick a marker.
FLAG_ORDER = ("unstable", "clipped", "sustained", "transient", "tacholess")
#: µm pk-pk per metre 0-pk.
UM_PKPK = 2e6
#: Label of every phase axis.
PHASE_LABEL = "phase lag [deg]\n(keyphasor to + peak, lag down)"


@dataclass
class FigureSpec:
    """One report figure: file name (``*.png``), title, caption and the Figure."""

    name: str
    title: str
    caption: str
    figure: Figure


def new_figure(
    nrows: int = 1, ncols: int = 1, *, size: tuple[float, float] = (8.0, 5.0), **kw: Any
) -> tuple[Figure, np.ndarray]:
    """A constrained-layout Figure on an Agg canvas and its ``(nrows, ncols)`` axes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def range_pairs(ranges: Any) -> list[tuple[float, float]]:
    """(lo, hi) rpm pairs from UnstableRange-like objects or tuples."""
    out = []
    for r in ranges or ():
        if hasattr(r, "lo_rpm"):
            out.append((float(r.lo_rpm), float(r.hi_rpm)))
        else:
            lo, hi = r
            out.append((float(lo), float(hi)))
    return out


def shade_ranges(ax: Any, measured: Any = (), predicted: Any = (), *, label_side: str = "") -> None:
    """Shade measured (blue, hatched) and predicted (red) unstable ranges on ``ax``."""
    for i, (lo, hi) in enumerate(range_pairs(predicted)):
        ax.axvspan(
            lo,
            hi,
            color=PREDICTED_COLOR,
            alpha=0.12,
            lw=0,
            label="predicted unstable" if i == 0 else None,
        )
    for i, (lo, hi) in enumerate(range_pairs(measured)):
        ax.axvspan(
            lo,
            hi,
            facecolor="none",
            edgecolor=MEASURED_COLOR,
            hatch="///",
            alpha=0.5,
            lw=0.8,
            label=f"{label_side or 'measured'} unstable" if i == 0 else None,
        )


def flag_key(flags: str) -> str:
    """The flag word (of :data:`FLAG_ORDER`) that picks a measured point's marker."""
    words = {w.strip() for w in str(flags).split(",") if w.strip()}
    for f in FLAG_ORDER:
        if f in words:
            return f
    return ""


def order_curve(
    track: OrderTrack | None, probe: str, order: int, *, segment: str | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Sorted (rpm, amplitude_m, phase_deg, flags) of one probe and order."""
    if track is None or len(track) == 0:
        return None
    mask = (track.probe == probe) & (track.order == order)
    if segment == "ramp" and "segment" not in track.extra:
        return None  # no ramp rows in a track without segments
    if segment is not None and "segment" in track.extra:
        seg = track.extra["segment"].astype(str)
        mask &= (seg == segment) if segment != "dwell" else (seg != "ramp")
    if not np.any(mask):
        return None
    idx = np.flatnonzero(mask)
    idx = idx[np.argsort(track.speed_rpm[idx], kind="stable")]
    return (
        track.speed_rpm[idx],
        track.amplitude_m[idx],
        track.phase_deg[idx],
        track.flags[idx].astype(str),
    )
