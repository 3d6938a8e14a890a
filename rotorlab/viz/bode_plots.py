"""Bode and polar overlays of measured and predicted order tracks (one probe, one order).

Bode plots: amplitude in µm peak-to-peak (``2 |X| * 1e6``, labelled so) over phase lag in
degrees (keyphasor mark to positive peak, increasing downward); measured points as
markers whose shape says their flag, predicted values as lines, unstable speed ranges of
both sides shaded in different colours. Polar plots: angle = phase lag, 0° at the top,
lag increasing clockwise; radius in µm pk-pk.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from rotorlab.viz.correlation_style import (
    FLAG_MARKERS,
    MEASURED_COLOR,
    PHASE_LABEL,
    PREDICTED_COLOR,
    UM_PKPK,
    flag_key,
    new_figure,
    order_curve,
    shade_ranges,
)

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from rotorlab.ordertrack import OrderTrack


def phase_window(*phases: np.ndarray, step: float = 45.0, guard: float = 20.0) -> float:
    """Start ``w`` of the 360-degree window ``[w, w + 360)`` the phase panel shows.

    Bently-style plots wrap the phase lag into one turn. The window is chosen so that
    the fewest points (of all curves together) lie within ``guard`` degrees of its
    edges, where a point would flip between top and bottom; ties go to the window
    nearest ``[0, 360)``. Candidates: ``-180 <= w <= 0`` in ``step`` steps.
    """
    v = np.concatenate([np.asarray(p, dtype=float).ravel() for p in phases] or [np.empty(0)])
    v = v[np.isfinite(v)]
    best_w, best_n = 0.0, None
    for w in sorted(np.arange(-180.0, 0.0 + 1e-9, step), key=lambda x: (abs(x), x)):
        d = np.mod(v - w, 360.0)
        n = int(np.count_nonzero((d < guard) | (d > 360.0 - guard)))
        if best_n is None or n < best_n:
            best_w, best_n = float(w), n
    return best_w


def wrap_phase(phase: np.ndarray, w: float) -> np.ndarray:
    """Phase lag wrapped into ``[w, w + 360)`` (NaN kept)."""
    return np.mod(np.asarray(phase, dtype=float) - w, 360.0) + w


def _break_wraps(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Insert NaN where a wrapped curve jumps by more than half a turn (no vertical
    lines across the panel at a wrap)."""
    if y.size < 2:
        return x, y
    jump = np.flatnonzero(np.abs(np.diff(y)) > 180.0) + 1
    return np.insert(x.astype(float), jump, np.nan), np.insert(y, jump, np.nan)


def _amplitude_limits(
    measured: Sequence[np.ndarray], predicted: Sequence[np.ndarray]
) -> tuple[float, float, float] | None:
    """Log-axis limits ``(bottom, top, predicted_max)``.

    Every measured point is inside; the prediction may leave the top when it peaks
    more than 30 times above the largest measured value (lightly damped models), and
    the axis spans at most five decades (no 1e-12 floors from exact zeros).
    """

    def finite(vals):
        v = np.concatenate([np.asarray(x, dtype=float).ravel() for x in vals] or [np.empty(0)])
        return v[np.isfinite(v) & (v > 0)]

    m, p = finite(measured), finite(predicted)
    if m.size == 0 and p.size == 0:
        return None
    pmax = float(p.max()) if p.size else np.nan
    if m.size:
        top = 1.6 * float(m.max())
        if p.size:
            top = max(top, min(1.6 * pmax, 30.0 * float(m.max())))
    else:  # prediction only (test log): undamped spikes must not flatten the curve
        top = min(1.6 * pmax, 30.0 * float(np.percentile(p, 90)))
    both = np.concatenate((m, p))
    bottom = max(float(both.min()) / 1.6, top / 1e5)
    if m.size:
        bottom = min(bottom, float(m.min()) / 1.6)
    return bottom, top, pmax


def plot_bode(
    measured: OrderTrack | None,
    predicted: OrderTrack | None,
    *,
    probe: str,
    order: int,
    measured_ranges: Any = (),
    predicted_ranges: Any = (),
    measured_resonances: Any = (),
    predicted_resonances: Any = (),
    measured_label: str = "measured",
    probe_direction_deg: float = float("nan"),
    axes: Any = None,
) -> Figure:
    """Bode overlay of one probe and order: amplitude [µm pk-pk] over phase lag [deg].

    Resonances are drawn on the panel of their probe; a test-log resonance named by a
    direction label instead is drawn where its direction matches ``probe_direction_deg``
    (or on every panel when its direction is unknown), its observed band shaded.

    Measured dwell points are markers (shape = flag, see :data:`FLAG_MARKERS`), measured
    ramp points a thin line, predicted values a line (points the prediction flags
    unstable are drawn dotted: a forced response there is not a steady state).
    Unstable speed ranges of both sides are shaded, resonances marked by vertical ticks.
    """
    if axes is None:
        fig, ax2 = new_figure(2, 1, size=(8.0, 6.2), sharex=True, height_ratios=(3, 2))
        axes = (ax2[0, 0], ax2[1, 0])
    ax_a, ax_p = axes
    fig = ax_a.figure
    amps: list[np.ndarray] = []
    amps_p: list[np.ndarray] = []
    phases_m: np.ndarray | None = None
    pc = order_curve(predicted, probe, order)
    if pc is not None:
        rpm, a, ph, fl = pc
        unst = np.array(["unstable" in f for f in fl])
        a_um = a * UM_PKPK
        stable_a = np.where(unst, np.nan, a_um)
        ax_a.plot(rpm, stable_a, "-", color=PREDICTED_COLOR, lw=1.6, label="predicted", zorder=3)
        if np.any(unst):
            near = unst | np.roll(unst, 1) | np.roll(unst, -1)
            ax_a.plot(
                rpm,
                np.where(near, a_um, np.nan),
                ":",
                color=PREDICTED_COLOR,
                lw=1.0,
                alpha=0.6,
                label="predicted (unstable: not steady)",
            )
        amps_p.append(stable_a)
    mc_ramp = order_curve(measured, probe, order, segment="ramp")
    if mc_ramp is not None:
        rpm, a, ph, fl = mc_ramp
        ax_a.plot(
            rpm,
            a * UM_PKPK,
            "-",
            color=MEASURED_COLOR,
            lw=0.7,
            alpha=0.6,
            label=f"{measured_label} (ramp)",
        )
        amps.append(a * UM_PKPK)
    mc = order_curve(measured, probe, order, segment="dwell")
    ph_pred = None
    if pc is not None:
        ph_pred = np.where([("unstable" in f) for f in pc[3]], np.nan, pc[2])
    ph_ramp = None
    if mc_ramp is not None:
        ok = np.array(["no_data" not in f and "tacholess" not in f for f in mc_ramp[3]])
        ph_ramp = np.where(ok, mc_ramp[2], np.nan)
    if mc is not None:
        rpm, a, ph, fl = mc
        keys = np.array([flag_key(f) for f in fl])
        nodata = np.array(["no_data" in f for f in fl])
        phases_m = np.where(nodata | (keys == "tacholess"), np.nan, ph)
    w = phase_window(*(p for p in (phases_m, ph_pred, ph_ramp) if p is not None))
    if mc is not None:
        phases_m = wrap_phase(phases_m, w)
        amps.append(np.where(nodata, np.nan, a * UM_PKPK))
        for key, (marker, name) in FLAG_MARKERS.items():
            sel = (keys == key) & ~nodata
            if not np.any(sel):
                continue
            kw = dict(color=MEASURED_COLOR, ms=6, ls="none", zorder=4)
            if marker not in ("x",):
                kw["mfc"] = MEASURED_COLOR if key == "" else "white"
            lab = f"{measured_label} ({name})" if key else measured_label
            ax_a.plot(rpm[sel], a[sel] * UM_PKPK, marker, label=lab, **kw)
            ax_p.plot(rpm[sel], phases_m[sel], marker, **kw)
    if ph_ramp is not None:
        ax_p.plot(
            *_break_wraps(mc_ramp[0], wrap_phase(ph_ramp, w)),
            "-",
            color=MEASURED_COLOR,
            lw=0.7,
            alpha=0.6,
        )
    if ph_pred is not None:
        ax_p.plot(*_break_wraps(pc[0], wrap_phase(ph_pred, w)), "-", color=PREDICTED_COLOR, lw=1.6)
    lim = _amplitude_limits(amps, amps_p)
    off_scale = ""
    ax_a.set_yscale("log")
    if lim is not None:
        ax_a.set_ylim(lim[0], lim[1])
        if np.isfinite(lim[2]) and lim[2] > lim[1]:
            off_scale = f"predicted peaks up to {lim[2]:.3g} µm pk-pk (above the axis)"
    xs = [c[0] for c in (pc, mc, mc_ramp) if c is not None]
    xlo, xhi = (
        (float(min(np.min(x) for x in xs)), float(max(np.max(x) for x in xs)))
        if xs
        else (-np.inf, np.inf)
    )
    outside = []
    for res, color, ls, dy in (
        (measured_resonances, MEASURED_COLOR, "--", -10),
        (predicted_resonances, PREDICTED_COLOR, "-.", -20),
    ):
        for r in res or ():
            if not _resonance_on_panel(r, probe, order, probe_direction_deg):
                continue
            n = float(r.speed_rpm)
            band = getattr(r, "band_rpm", None)
            if getattr(r, "source", "") == "testlog" and band is not None:
                ax_a.axvspan(
                    float(band[0]),
                    float(band[1]),
                    color=MEASURED_COLOR,
                    alpha=0.15,
                    lw=0,
                    label=f"{measured_label} resonance band",
                )
            if not xlo <= n <= xhi:
                who = measured_label if color == MEASURED_COLOR else "predicted"
                outside.append(f"{who} resonance at {n:.0f} rpm outside the plotted speeds")
                continue
            for ax in (ax_a, ax_p):
                ax.axvline(n, color=color, ls=ls, lw=0.9, alpha=0.8)
            ax_a.annotate(
                f"{n:.0f}",
                (n, 1.0),
                xycoords=("data", "axes fraction"),
                xytext=(2, dy),
                textcoords="offset points",
                fontsize=7,
                color=color,
            )
    if outside:
        ax_a.annotate(
            "; ".join(outside),
            (0.99, 0.03),
            xycoords="axes fraction",
            ha="right",
            fontsize=7,
            color="0.3",
        )
    for ax in (ax_a, ax_p):
        shade_ranges(ax, measured_ranges, predicted_ranges, label_side=measured_label)
        ax.grid(True, which="both", alpha=0.3)
    ax_a.set_ylabel(f"{order}X amplitude [µm pk-pk]")
    what = (
        f"{measured_label} (markers) vs predicted (line)"
        if measured is not None and len(measured)
        else f"predicted (line) with the {measured_label}'s observations (shaded)"
    )
    ax_a.set_title(
        f"{probe}, {order}X: {what}; vertical lines: resonance peaks [rpm]"
        + (f"\n{off_scale}" if off_scale else ""),
        fontsize=9,
    )
    ax_p.set_ylabel(PHASE_LABEL, fontsize=8)
    ax_p.set_ylim(w + 360.0, w)  # one turn, lag increasing downward
    ax_p.set_yticks(np.arange(np.ceil(w / 90.0) * 90.0, w + 360.0 + 1e-9, 90.0))
    ax_p.set_xlabel("shaft speed [rpm]")
    handles, names = ax_a.get_legend_handles_labels()
    if handles:
        uniq = dict(zip(names, handles, strict=True))
        fig.legend(
            list(uniq.values()),
            list(uniq.keys()),
            loc="outside lower center",
            ncols=4,
            fontsize=7,
            frameon=False,
        )
    return fig


def _label_points(theta: np.ndarray, r: np.ndarray, n_max: int) -> list[int]:
    """Indices of polar points to label with their speed: first, last, then the largest
    radii, skipping any point closer than 12 % of the largest radius to a labelled one
    (labels of the small low-speed vectors would pile up at the centre)."""
    if r.size == 0:
        return []
    xy = np.column_stack((r * np.sin(theta), r * np.cos(theta)))
    min_sep = 0.12 * float(np.max(r))
    order = [0, r.size - 1] + [int(i) for i in np.argsort(-r)]
    chosen: list[int] = []
    for i in order:
        if len(chosen) >= n_max:
            break
        if i in chosen:
            continue
        if all(np.hypot(*(xy[i] - xy[j])) >= min_sep for j in chosen):
            chosen.append(i)
    return sorted(chosen)


def _resonance_on_panel(r: Any, probe: str, order: int, direction_deg: float) -> bool:
    if int(getattr(r, "order", order)) != order:
        return False
    if getattr(r, "probe", probe) == probe:
        return True
    if getattr(r, "source", "") != "testlog":
        return False
    d = float(getattr(r, "direction_deg", float("nan")))
    if not np.isfinite(d):
        return True  # direction unknown: the observation applies to every probe
    if not np.isfinite(direction_deg):
        return False
    return abs((d - direction_deg + 90.0) % 180.0 - 90.0) < 1.0  # same axis (0 == 180)


def plot_polar(
    measured: OrderTrack | None,
    predicted: OrderTrack | None,
    *,
    probe: str,
    order: int = 1,
    measured_label: str = "measured",
    n_speed_labels: int = 6,
) -> Figure:
    """Polar plot of one order's vector at one probe (phase lag clockwise from the top).

    Radius: amplitude in µm pk-pk. Points flagged unstable, no_data or tacholess are
    left out of the measured curve (no steady vector / no phase reference).
    """
    fig, ax = new_figure(1, 1, size=(6.4, 6.4), subplot_kw={"projection": "polar"})
    ax = ax[0, 0]
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    pc = order_curve(predicted, probe, order)
    if pc is not None:
        rpm, a, ph, fl = pc
        ok = np.array(["unstable" not in f for f in fl]) & np.isfinite(ph)
        r_pred = np.where(ok, a * UM_PKPK, np.nan)
        ax.plot(np.radians(ph), r_pred, "-", color=PREDICTED_COLOR, lw=1.4, label="predicted")
    mc = order_curve(measured, probe, order, segment="dwell")
    r_meas = np.empty(0)
    if mc is not None:
        rpm, a, ph, fl = mc
        bad = np.array(
            [any(w in f for w in ("unstable", "no_data", "tacholess")) for f in fl]
        ) | ~np.isfinite(ph)
        th, r = np.radians(ph[~bad]), a[~bad] * UM_PKPK
        r_meas = r
        ax.plot(th, r, "o-", color=MEASURED_COLOR, ms=5, lw=0.8, label=measured_label)
        for k in _label_points(th, r, n_speed_labels):
            ax.annotate(
                f"{rpm[~bad][k]:.0f}",
                (th[k], r[k]),
                fontsize=7,
                xytext=(4, 4),
                textcoords="offset points",
                color=MEASURED_COLOR,
            )
    if r_meas.size and pc is not None and np.nanmax(r_pred, initial=0.0) > 3.0 * r_meas.max():
        ax.set_rmax(1.5 * float(r_meas.max()))
        ax.annotate(
            f"predicted reaches {np.nanmax(r_pred):.3g} µm pk-pk (clipped)",
            (0.5, -0.06),
            xycoords="axes fraction",
            ha="center",
            fontsize=7,
            color=PREDICTED_COLOR,
        )
    ax.set_title(
        f"{probe}, {order}X polar: radius µm pk-pk; angle = phase lag [deg],\n"
        "0° at top, lag increasing clockwise; labels: rpm",
        fontsize=9,
    )
    ax.tick_params(labelsize=7)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(-0.12, 1.08))
    return fig
