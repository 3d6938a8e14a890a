"""Correlation figures: measured vs predicted order tracks, ranges, resonances, updating.

Conventions a rotordynamics test engineer expects (Bently-style):

- Bode plots: amplitude in µm peak-to-peak (``2 |X| * 1e6``, labelled so) over phase
  lag in degrees (keyphasor mark to positive peak, increasing downward), one figure per
  probe and order; measured points as markers whose shape says their flag, predicted
  values as lines, unstable speed ranges of both sides shaded in different colours.
- Polar plots of 1X: angle = phase lag, 0° at the top, lag increasing clockwise;
  radius in µm pk-pk.

Only matplotlib's object-oriented API is used (Agg canvas, no pyplot, no backend
switching); matplotlib is imported inside the functions. Every function takes
plain OrderTracks and feature objects (anything with ``lo_rpm``/``hi_rpm`` for a
range, ``speed_rpm``/``order``/``probe`` for a resonance), so the figures work for
recordings and for test logs alike.
"""

from __future__ import annotations

from collections.abc import Sequence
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
_FLAG_ORDER = ("unstable", "clipped", "sustained", "transient", "tacholess")
#: µm pk-pk per metre 0-pk.
UM_PKPK = 2e6
PHASE_LABEL = "phase lag [deg]\n(keyphasor to + peak, lag down)"


@dataclass
class FigureSpec:
    """One report figure: file name (``*.png``), title, caption and the Figure."""

    name: str
    title: str
    caption: str
    figure: Figure


def _figure(nrows: int = 1, ncols: int = 1, *, size=(8.0, 5.0), **kw):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def _ranges(ranges: Any) -> list[tuple[float, float]]:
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
    for i, (lo, hi) in enumerate(_ranges(predicted)):
        ax.axvspan(
            lo,
            hi,
            color=PREDICTED_COLOR,
            alpha=0.12,
            lw=0,
            label="predicted unstable" if i == 0 else None,
        )
    for i, (lo, hi) in enumerate(_ranges(measured)):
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


def _flag_key(flags: str) -> str:
    words = {w.strip() for w in str(flags).split(",") if w.strip()}
    for f in _FLAG_ORDER:
        if f in words:
            return f
    return ""


def _curve(track: OrderTrack | None, probe: str, order: int, *, segment: str | None = None):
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
        fig, ax2 = _figure(2, 1, size=(8.0, 6.2), sharex=True, height_ratios=(3, 2))
        axes = (ax2[0, 0], ax2[1, 0])
    ax_a, ax_p = axes
    fig = ax_a.figure
    amps: list[np.ndarray] = []
    amps_p: list[np.ndarray] = []
    phases_m: np.ndarray | None = None
    pc = _curve(predicted, probe, order)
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
    mc_ramp = _curve(measured, probe, order, segment="ramp")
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
    mc = _curve(measured, probe, order, segment="dwell")
    ph_pred = None
    if pc is not None:
        ph_pred = np.where([("unstable" in f) for f in pc[3]], np.nan, pc[2])
    ph_ramp = None
    if mc_ramp is not None:
        ok = np.array(["no_data" not in f and "tacholess" not in f for f in mc_ramp[3]])
        ph_ramp = np.where(ok, mc_ramp[2], np.nan)
    if mc is not None:
        rpm, a, ph, fl = mc
        keys = np.array([_flag_key(f) for f in fl])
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
    fig, ax = _figure(1, 1, size=(6.4, 6.4), subplot_kw={"projection": "polar"})
    ax = ax[0, 0]
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    pc = _curve(predicted, probe, order)
    if pc is not None:
        rpm, a, ph, fl = pc
        ok = np.array(["unstable" not in f for f in fl]) & np.isfinite(ph)
        r_pred = np.where(ok, a * UM_PKPK, np.nan)
        ax.plot(np.radians(ph), r_pred, "-", color=PREDICTED_COLOR, lw=1.4, label="predicted")
    mc = _curve(measured, probe, order, segment="dwell")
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
    fig, ax = _figure(1, 1, size=(8.0, 5.6))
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
                x for rg in _ranges(measured_ranges) + _ranges(predicted_ranges) for x in rg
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
    for i, (a, b) in enumerate(_ranges(measured_ranges)):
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
    fig, ax = _figure(1, 1, size=(8.0, 1.2 + 0.55 * max(len(pairs), 1)))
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
    fig, axes = _figure(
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
            if _curve(meas, probe, order) is None and _curve(pred, probe, order) is None:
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
