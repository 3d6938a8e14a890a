"""Figures of a model update: how the parameters and the residual moved per iteration."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.viz.correlation_style import new_figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure


def plot_update(update: Any) -> Figure:
    """Model updating: parameter changes (final / initial, ±1σ) and metrics before/after."""
    params = list(getattr(update, "parameters", ()) or ())
    before = dict(getattr(update, "before", {}) or {})
    after = dict(getattr(update, "after", {}) or {})
    keys = [
        k
        for k in before
        if k in after
        and not k.startswith("n_")  # counts (pairs, residuals) are listed in the table only
        and before[k] is not None
        and after[k] is not None
        and np.isfinite(before[k])
        and np.isfinite(after[k])
    ]
    fig, axes = new_figure(
        1, 2, size=(11.0, 1.8 + 0.55 * max(len(params), len(keys), 2)), width_ratios=(1, 1)
    )
    ax_p, ax_m = axes[0, 0], axes[0, 1]
    if params:
        y = np.arange(len(params))[::-1]
        ratio = np.array([p.final / p.initial if p.initial else np.nan for p in params])
        err = np.array(
            [abs(p.std / p.initial) if p.initial and np.isfinite(p.std) else 0.0 for p in params]
        )
        colors = ["tab:orange" if p.at_bound else "tab:green" for p in params]
        ax_p.barh(y, ratio - 1.0, left=1.0, color=colors, alpha=0.8, height=0.35)
        ax_p.errorbar(ratio, y, xerr=err, fmt="none", color="k", lw=0.8, capsize=3)
        labels = []
        for p, rr in zip(params, ratio, strict=True):
            unit = getattr(p, "unit", "") or ""
            change = f"x{rr:.3g}" if np.isfinite(rr) else "initial 0: no ratio"
            labels.append(
                f"{p.key}\n{p.initial:.4g} → {p.final:.4g} {unit} ({change}"
                + (", at bound)" if p.at_bound else ")")
            )
        ax_p.axvline(1.0, color="k", lw=0.8)
        fin = np.concatenate((ratio - err, ratio + err, [1.0]))
        fin = fin[np.isfinite(fin)]
        half = max(0.05, 1.15 * float(np.max(np.abs(fin - 1.0))))
        ax_p.set_xlim(1.0 - half, 1.0 + half)
        ax_p.set_ylim(-0.7, len(params) - 0.3)
        ax_p.set_yticks(y)
        ax_p.set_yticklabels(labels, fontsize=7)
        ax_p.set_xlabel("final / initial value [-] (±1σ; orange: at a bound)")
        ax_p.grid(True, axis="x", alpha=0.3)
        ax_p.set_title("updated parameters", fontsize=9)
    else:
        ax_p.text(0.5, 0.5, "no parameters", ha="center", va="center", transform=ax_p.transAxes)
        ax_p.set_axis_off()
    if keys:
        y = np.arange(len(keys))[::-1]
        b = np.array([before[k] for k in keys], dtype=float)
        a = np.array([after[k] for k in keys], dtype=float)
        scale = np.where(np.abs(b) > 0, np.abs(b), 1.0)
        ax_m.barh(y + 0.15, b / scale, height=0.28, color="0.6", label="before")
        ax_m.barh(y - 0.15, a / scale, height=0.28, color="tab:green", label="after")
        for yy, bb, aa in zip(y, b, a, strict=True):
            ax_m.annotate(
                f"{bb:.4g} → {aa:.4g}",
                (max(1.0, aa / (abs(bb) or 1.0)), yy),
                xytext=(4, -3),
                textcoords="offset points",
                fontsize=7,
            )
        ax_m.set_yticks(y)
        ax_m.set_yticklabels(keys, fontsize=7)
        ax_m.set_xlabel("metric relative to its value before updating [-]")
        ax_m.set_xlim(0, 1.55 * max(1.0, float(np.nanmax(a / scale))))
        ax_m.legend(fontsize=7, loc="lower right")
        ax_m.grid(True, axis="x", alpha=0.3)
        ax_m.set_title("mismatch before / after updating (unit in the name)", fontsize=9)
    else:
        ax_m.text(0.5, 0.5, "no metrics", ha="center", va="center", transform=ax_m.transAxes)
        ax_m.set_axis_off()
    return fig
