"""The Campbell diagram of the model with measured and predicted resonances and unstable
ranges, and the bar chart of the paired unstable ranges.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.viz.correlation_style import (
    MEASURED_COLOR,
    PREDICTED_COLOR,
    new_figure,
    range_pairs,
    shade_ranges,
)

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure


def plot_campbell_correlation(
    campbell: Any,
    *,
    measured_resonances: Any = (),
    predicted_resonances: Any = (),
    measured_ranges: Any = (),
    predicted_ranges: Any = (),
    speed_range_rpm: tuple[float, float] | None = None,
    measured_label: str = "measured",
    max_frequency_rad_s: float | None = None,
) -> Figure:
    """Campbell diagram of the model with measured resonances and both sides' ranges.

    With a :class:`~rotorlab.solve.results.CampbellResult` the model's branches are
    drawn (:func:`rotorlab.viz.plots.plot_campbell`); without one, only the excitation
    lines. A resonance of order n at speed N sits at frequency ``n * N`` on its
    excitation line (markers: measured filled, predicted open).
    """
    fig, ax = new_figure(1, 1, size=(8.0, 5.6))
    ax = ax[0, 0]
    k = np.pi / 30.0
    res_all = list(measured_resonances or ()) + list(predicted_resonances or ())
    orders = sorted({int(r.order) for r in res_all} | {1, 2})
    if campbell is not None:
        from rotorlab.viz.plots import plot_campbell

        view = campbell
        if max_frequency_rad_s is None:
            max_frequency_rad_s = 1.1 * max(orders) * float(np.max(campbell.speeds_rad_s))
        if hasattr(campbell, "below"):
            try:
                view = campbell.below(max_frequency_rad_s)
            except Exception:  # noqa: BLE001 - a plotting view only; fall back to all branches
                view = campbell
        plot_campbell(view, ax=ax, orders=orders, unstable=[])
        shade_ranges(ax, (), predicted_ranges)
        ax.set_ylim(0, max_frequency_rad_s)
        lo, hi = float(campbell.speeds_rpm[0]), float(campbell.speeds_rpm[-1])
    else:
        if speed_range_rpm is None:
            sp = [float(r.speed_rpm) for r in res_all] + [
                x for rg in range_pairs(measured_ranges) + range_pairs(predicted_ranges) for x in rg
            ]
            speed_range_rpm = (0.0, 1.1 * max(sp)) if sp else (0.0, 1000.0)
        lo, hi = speed_range_rpm
        rpm = np.linspace(lo, hi, 50)
        for n in orders:
            ax.plot(rpm, n * rpm * k, "-", color="0.5", lw=0.8, label=f"{n}X excitation")
            ax.annotate(f"{n}X", (rpm[-1], n * rpm[-1] * k), fontsize=7, color="0.4")
        shade_ranges(ax, (), predicted_ranges)
        ax.set_xlabel("shaft speed [rpm]")
        ax.set_ylabel("frequency, fixed frame [rad/s]")
        ax.set_ylim(bottom=0)
        ax.set_title(
            "resonances on their excitation lines (no model Campbell available)", fontsize=9
        )
        ax.grid(True, alpha=0.3)
    for i, (a, b) in enumerate(range_pairs(measured_ranges)):
        ax.axvspan(
            a,
            b,
            facecolor="none",
            edgecolor=MEASURED_COLOR,
            hatch="///",
            alpha=0.5,
            lw=0.8,
            label=f"{measured_label} unstable" if i == 0 else None,
        )
    for rs, mfc, name in (
        (measured_resonances, MEASURED_COLOR, measured_label),
        (predicted_resonances, "white", "predicted"),
    ):
        first = True
        for r in rs or ():
            n = int(r.order)
            ax.plot(
                float(r.speed_rpm),
                n * float(r.speed_rpm) * k,
                "o",
                ms=6 if mfc != "white" else 10,  # filled measured dot visible inside the ring
                mec=MEASURED_COLOR if mfc != "white" else PREDICTED_COLOR,
                mfc=mfc if mfc != "white" else "none",
                mew=1.5,
                ls="none",
                zorder=6 if mfc != "white" else 5,
                label=f"{name} resonance" if first else None,
            )
            band = getattr(r, "band_rpm", None)
            if band is not None and mfc != "white":
                ax.plot(
                    [band[0], band[1]],
                    [n * band[0] * k, n * band[1] * k],
                    "-",
                    color=MEASURED_COLOR,
                    lw=4,
                    alpha=0.5,
                    solid_capstyle="butt",
                )
            first = False
    ax.set_xlim(lo, hi)
    ax.legend(fontsize=7, loc="upper left", ncols=2)
    return fig


def plot_range_bars(range_pairs: Any, *, measured_label: str = "measured") -> Figure:
    """Horizontal bars of every unstable-range pair: measured above, predicted below.

    Each row is one pair (or an unpaired range); the label gives the edge errors
    and the overlap (Jaccard index).
    """
    pairs = list(range_pairs or ())
    fig, ax = new_figure(1, 1, size=(8.0, 1.2 + 0.55 * max(len(pairs), 1)))
    ax = ax[0, 0]
    if not pairs:
        ax.text(
            0.5,
            0.5,
            "no unstable ranges on either side",
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
        ax.set_yticks([])
        ax.set_xlabel("shaft speed [rpm]")
        return fig
    labels = []
    xs = []
    for i, p in enumerate(pairs):
        y = len(pairs) - 1 - i
        for rng, dy, color, name in (
            (getattr(p, "measured", None), 0.17, MEASURED_COLOR, measured_label),
            (getattr(p, "predicted", None), -0.17, PREDICTED_COLOR, "predicted"),
        ):
            if rng is None:
                continue
            lo, hi = float(rng.lo_rpm), float(rng.hi_rpm)
            xs += [lo, hi]
            ax.barh(
                y + dy,
                hi - lo,
                left=lo,
                height=0.3,
                color=color,
                alpha=0.75,
                label=name if i == 0 or not ax.get_legend_handles_labels()[1].count(name) else None,
            )
            for edge, unc in (
                (lo, getattr(rng, "lo_uncertainty_rpm", np.nan)),
                (hi, getattr(rng, "hi_uncertainty_rpm", np.nan)),
            ):
                if np.isfinite(unc) and unc > 0:
                    ax.errorbar(edge, y + dy, xerr=unc, color="k", lw=0.8, capsize=2)
        status = getattr(p, "status", "")
        if status == "paired":
            labels.append(
                f"Δlo {p.lo_error_rpm:+.0f}, Δhi {p.hi_error_rpm:+.0f} rpm, J={p.jaccard:.2f}"
            )
        else:
            labels.append(status.replace("_", " "))
    ax.set_yticks(range(len(pairs)))
    ax.set_yticklabels(labels[::-1], fontsize=7)
    ax.set_xlabel("shaft speed [rpm]")
    span = max(xs) - min(xs) if xs else 1.0
    ax.set_xlim(min(xs) - 0.05 * span, max(xs) + 0.05 * span)
    ax.set_ylim(-0.6, len(pairs) - 0.4)
    ax.grid(True, axis="x", alpha=0.3)
    ax.set_title(f"unstable speed ranges: {measured_label} (blue) vs predicted (red)", fontsize=9)
    handles, names = ax.get_legend_handles_labels()
    uniq = dict(zip(names, handles, strict=True))
    fig.legend(
        uniq.values(), uniq.keys(), loc="outside lower center", ncols=2, fontsize=7, frameon=False
    )
    return fig
