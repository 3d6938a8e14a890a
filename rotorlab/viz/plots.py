"""Matplotlib plots of solver results: Campbell diagram, damping ratios, mode
shapes, forced responses. matplotlib is imported inside the functions and only
its object-oriented API (Agg canvas) is used, so no GUI backend is touched.

Amplitudes are labelled with their convention (µm pk-pk or m 0-pk) and phases
as phase lag (docs/conventions.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from rotorlab.model.system import PeriodicSystem
    from rotorlab.solve.results import CampbellResult, ResponseResult, StabilityResult
    from rotorlab.solve.speed_results import SpeedEigen

_WHIRL_STYLE = {"forward": "-", "backward": "--", "planar": ":", "sideband": ":", "": "-"}


def _figure(nrows: int = 1, ncols: int = 1, *, size: tuple[float, float] = (7.0, 4.5)):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def save_figure(fig: Figure, path: str | Path, *, dpi: int = 120) -> Path:
    """Write ``fig`` as PNG atomically (temporary file, then rename)."""
    from rotorlab.fileutil import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return path


def _branch_segments(speed: np.ndarray, values: np.ndarray, whirl: np.ndarray):
    """Split one branch into runs of equal whirl label."""
    start = 0
    for i in range(1, len(speed) + 1):
        if i == len(speed) or whirl[i] != whirl[start]:
            yield speed[max(start - 1, 0) : i], values[max(start - 1, 0) : i], str(whirl[start])
            start = i


def unstable_ranges_rpm(
    source: CampbellResult | StabilityResult | Sequence[tuple[float, float]],
    *,
    growth_tol: float | None = None,
) -> list[tuple[float, float]]:
    """Unstable speed ranges ``[(lo, hi), ...]`` [rpm] to shade on a plot.

    Parameters
    ----------
    source
        A :class:`~rotorlab.solve.results.StabilityResult` (its root-refined
        ``unstable_ranges_rad_s`` are used as they are), a
        :class:`~rotorlab.solve.results.CampbellResult`, or ranges already in rpm.
        For a Campbell result a grid speed is unstable where the largest growth
        rate ``max Re(Lambda)`` over all branches exceeds the tolerance; each
        contiguous run of unstable grid speeds becomes one range reaching half a
        grid step beyond its first and last unstable speeds (clipped to the grid),
        so an edge is within half a grid step of the true one.
    growth_tol
        Growth rate [1/s] above which a speed counts as unstable (Campbell results
        only). Default: ``result.info["growth_tol"]`` if set, else the rule of
        :func:`rotorlab.solve.stability_ranges.stability`, ``1e-9 * max |Lambda|`` over the grid.

    Returns
    -------
    list of (float, float)
    """
    if hasattr(source, "unstable_ranges_rad_s"):
        k = 30.0 / np.pi
        return [(float(lo) * k, float(hi) * k) for lo, hi in source.unstable_ranges_rad_s]
    if not hasattr(source, "growth_rates"):
        return [(float(lo), float(hi)) for lo, hi in source]
    rpm = np.asarray(source.speeds_rpm, dtype=float)
    lam = np.asarray(source.eigenvalues)
    if rpm.size == 0 or not np.any(np.isfinite(lam)):
        return []
    if growth_tol is None:
        growth_tol = source.info.get("growth_tol")
    if growth_tol is None:
        growth_tol = 1e-9 * max(float(np.nanmax(np.abs(lam))), 1.0)
    with np.errstate(invalid="ignore"):
        growth = np.nanmax(np.where(np.isfinite(lam), lam.real, -np.inf), axis=1)
    unstable = growth > float(growth_tol)
    edges = np.diff(np.concatenate(([0], unstable.astype(np.int8), [0])))
    mids = np.concatenate(([rpm[0]], 0.5 * (rpm[1:] + rpm[:-1]), [rpm[-1]]))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1)  # one past the last unstable index
    return [(float(mids[a]), float(mids[b])) for a, b in zip(starts, stops, strict=True)]


def _shade_unstable(ax: Any, ranges: Sequence[tuple[float, float]]) -> None:
    for i, (lo, hi) in enumerate(ranges):
        ax.axvspan(lo, hi, color="red", alpha=0.12, lw=0, label="unstable" if i == 0 else None)


def plot_campbell(
    result: CampbellResult,
    *,
    ax: Any = None,
    orders: Sequence[float] = (1.0, 2.0),
    frequency_unit: str = "rad/s",
    unstable: Any = None,
) -> Figure:
    """Campbell diagram: fixed-frame frequency of every positive branch vs speed [rpm].

    Solid: forward whirl, dashed: backward, dotted: planar. Grey lines are the
    excitation orders ``n * Omega``. Unstable speed ranges are shaded red.

    Parameters
    ----------
    unstable
        What to shade, anything :func:`unstable_ranges_rpm` accepts (e.g. a
        StabilityResult with refined edges, or the full Campbell result when
        ``result`` is a :meth:`~rotorlab.solve.results.CampbellResult.below`
        view). Default: ``result`` itself.
    """
    if ax is None:
        fig, axes = _figure()
        ax = axes[0, 0]
    fig = ax.figure
    scale = 1.0 if frequency_unit == "rad/s" else 1.0 / (2.0 * np.pi)
    rpm = result.speeds_rpm
    shown = result.shown()  # points that are one frequency line (CampbellResult.defined)
    for b in np.flatnonzero(result.mode_numbers > 0):
        f = shown[:, b].imag * scale
        if not np.any(np.isfinite(f)):
            continue
        last = int(np.flatnonzero(np.isfinite(f))[-1])
        color = None
        for s, v, w in _branch_segments(rpm, f, result.whirl[:, b]):
            (line,) = ax.plot(s, v, _WHIRL_STYLE.get(w, "-"), color=color, lw=1.4)
            color = line.get_color()
        ax.annotate(
            f"{result.mode_numbers[b]}",
            (rpm[last], f[last]),
            fontsize=7,
            xytext=(2, 0),
            textcoords="offset points",
        )
    omega = result.speeds_rad_s * scale
    for n, ls in zip(orders, ("-", "-.", ":", (0, (5, 1))) * len(orders), strict=False):
        ax.plot(rpm, n * omega, ls, color="0.5", lw=0.8, label=f"{n:g}X excitation")
        ax.annotate(f"{n:g}X", (rpm[-1], n * omega[-1]), fontsize=7, color="0.4")
    _shade_unstable(ax, unstable_ranges_rpm(result if unstable is None else unstable))
    ax.set_xlabel("shaft speed [rpm]")
    ax.set_ylabel(f"natural frequency, fixed frame [{'Hz' if scale != 1.0 else 'rad/s'}]")
    ax.set_title(
        f"Campbell diagram: {result.model} ({result.method}, {result.frame} frame)\n"
        "solid: forward, dashed: backward whirl, dotted: 2Ω sideband (docs/plots.md)",
        fontsize=9,
    )
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    return fig


def plot_damping(result: CampbellResult, *, ax: Any = None, unstable: Any = None) -> Figure:
    """Damping ratio ``-Re(Lambda)/|Lambda|`` of every positive branch vs speed [rpm].

    Unstable speed ranges are shaded red; ``unstable`` as for :func:`plot_campbell`.
    """
    if ax is None:
        fig, axes = _figure()
        ax = axes[0, 0]
    fig = ax.figure
    with np.errstate(invalid="ignore", divide="ignore"):
        lam = result.shown()
        zeta = -lam.real / np.abs(lam)
    for b in np.flatnonzero(result.mode_numbers > 0):
        ax.plot(result.speeds_rpm, zeta[:, b], lw=1.2, label=f"mode {result.mode_numbers[b]}")
    ax.axhline(0.0, color="k", lw=0.8)
    _shade_unstable(ax, unstable_ranges_rpm(result if unstable is None else unstable))
    ax.set_xlabel("shaft speed [rpm]")
    ax.set_ylabel("damping ratio [-] (< 0: unstable)")
    ax.grid(True, alpha=0.3)
    if np.count_nonzero(result.mode_numbers > 0) <= 12:
        ax.legend(fontsize=7, ncols=2)
    elif ax.patches:  # too many modes to list: the legend names only the shading
        ax.legend(handles=ax.patches[:1], fontsize=7)
    return fig


def save_campbell(result: CampbellResult, path: str | Path, *, unstable: Any = None) -> Path:
    """Campbell diagram over damping ratios, one PNG (written atomically).

    ``unstable``: what to shade, as for :func:`plot_campbell` (default ``result``).
    """
    fig, axes = _figure(2, 1, size=(7.0, 8.0))
    plot_campbell(result, ax=axes[0, 0], unstable=unstable)
    plot_damping(result, ax=axes[1, 0], unstable=unstable)
    return save_figure(fig, path)


def plot_mode_shape(
    system: PeriodicSystem, eig: SpeedEigen, index: int, *, ax: Any = None
) -> Figure:
    """Lateral mode shape (both lateral directions of the system frame) along the shaft.

    Plots the real and imaginary parts of the two lateral translations at every
    node (``system.lateral_dofs`` at ``system.node_x``), normalised to a largest
    component of 1.
    """
    if eig.modes is None:
        raise ValueError("this eigen result carries no mode shapes")
    if ax is None:
        fig, axes = _figure()
        ax = axes[0, 0]
    fig = ax.figure
    lat = np.asarray(system.lateral_dofs, dtype=int).reshape(-1, 2)
    x = np.asarray(system.node_x, dtype=float)
    if x.size != lat.shape[0]:
        x = np.arange(lat.shape[0], dtype=float)
    phi = eig.modes[:, index]
    phi = phi / np.max(np.abs(phi[lat.ravel()]))
    names = ("y", "z") if system.frame == "fixed" else ("eta", "zeta")
    for k, nm in enumerate(names):
        ax.plot(x, phi[lat[:, k]].real, "-o", ms=3, label=f"Re {nm}")
        ax.plot(x, phi[lat[:, k]].imag, "--", label=f"Im {nm}")
    lam = eig.eigenvalues[index]
    ax.set_title(
        f"mode {index}: {abs(lam.imag):.3f} rad/s, growth {lam.real:.3g} 1/s at {eig.omega * 30 / np.pi:.1f} rpm",
        fontsize=9,
    )
    ax.set_xlabel("axial position x [m]")
    ax.set_ylabel(f"normalised displacement [-] ({system.frame} frame)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    return fig


#: Dynamic range of a response amplitude panel below its typical level (60 dB).
RESPONSE_FLOOR = 1e-3
#: Dynamic range above the typical level before peaks are drawn off scale (80 dB).
RESPONSE_CEILING = 1e4


def default_response_orders(result: ResponseResult) -> tuple[int, ...]:
    """Orders :func:`plot_response` draws by default: 1X and 2X (those computed), and 0X
    when the load includes gravity (the static sag, in its own panel)."""
    have = set().union(*(set(o) for o in result.probe_orders.values()))
    out = [m for m in (1, 2) if m in have]
    if result.load in ("gravity", "both") and 0 in have:
        out.insert(0, 0)
    return tuple(out)


def _phase_line(rpm: np.ndarray, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Phase [deg in 0-360) with NaN inserted where it wraps, so no vertical strokes."""
    wrap = np.flatnonzero(np.abs(np.diff(phase)) > 180.0) + 1
    return np.insert(rpm, wrap, np.nan), np.insert(phase, wrap, np.nan)


def plot_response(
    result: ResponseResult,
    *,
    probes: Sequence[str] | None = None,
    orders: Sequence[int] | None = None,
    amplitude: str = "um_pkpk",
    axes: Any = None,
) -> Figure:
    """Bode plot of probe orders vs speed: per probe, amplitude over phase lag.

    One column per probe: amplitude (log scale) above phase lag; with order 0 (the
    static offset under gravity) a third panel below, signed, linear scale. The
    amplitude axis spans :data:`RESPONSE_FLOOR` to :data:`RESPONSE_CEILING` times the
    panel's typical level (median over speed of the largest plotted order), so
    rounding-level orders do not stretch it; peaks above it (undamped resonances) are
    drawn off scale and said so in the panel. Phase is drawn only where the amplitude
    is above the floor (elsewhere it is noise). Unstable speeds are shaded red.

    Parameters
    ----------
    probes
        Probes to draw (default: all).
    orders
        Orders to draw (default :func:`default_response_orders`: 1X, 2X, and 0X with
        gravity).
    amplitude
        ``"um_pkpk"`` (µm peak-to-peak, 2|X| * 1e6) or ``"m_0pk"`` (metres 0-to-peak).
        Order 0 (static offset) is drawn signed, in µm or m.
    axes
        Optional ``(amplitude_ax, phase_ax)`` to draw every selected probe into.

    Raises
    ------
    ValueError
        Unknown ``amplitude`` unit, probe or order.
    """
    if amplitude not in ("um_pkpk", "m_0pk"):
        raise ValueError("amplitude must be 'um_pkpk' or 'm_0pk'")
    from rotorlab.ordertrack import phase_lag_deg

    names = list(result.probe_orders) if probes is None else list(probes)
    for p in names:
        if p not in result.probe_orders:
            raise ValueError(f"no probe {p!r}; the result has {sorted(result.probe_orders)}")
    have = sorted(set().union(*(set(result.probe_orders[p]) for p in names)) if names else [])
    ords = default_response_orders(result) if orders is None else tuple(int(m) for m in orders)
    missing = [m for m in ords if m not in have]
    if missing:
        raise ValueError(f"orders {missing} not computed; the result has orders {have}")
    dyn = [m for m in ords if m > 0]
    static = 0 in ords and axes is None
    factor, label = (
        (2e6, "amplitude [µm pk-pk]") if amplitude == "um_pkpk" else (1.0, "amplitude [m 0-pk]")
    )
    unit0 = "µm" if amplitude == "um_pkpk" else "m"
    rpm = result.speeds_rpm
    if axes is None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        rows = 2 + int(static)
        fig = Figure(
            figsize=(4.2 * max(len(names), 1) + 0.6, 2.6 * rows + 0.9), layout="constrained"
        )
        FigureCanvasAgg(fig)
        gs = fig.add_gridspec(rows, max(len(names), 1), height_ratios=[1.6, 1.0, 1.0][:rows])
        panels = []
        for c in range(len(names)):  # creation order: amplitude, phase, offset per probe
            a = fig.add_subplot(gs[0, c])
            ph = fig.add_subplot(gs[1, c], sharex=a)
            first = panels[0][2] if panels else None
            off = fig.add_subplot(gs[2, c], sharex=a, sharey=first) if static else None
            panels.append((a, ph, off))
    else:
        fig = axes[0].figure
        panels = [(axes[0], axes[1], None)] * len(names)
    colors = {m: f"C{k}" for k, m in enumerate(dyn)}
    for p, (a_ax, p_ax, o_ax) in zip(names, panels, strict=True):
        amps = {m: np.abs(result.probe_orders[p][m]) * factor for m in dyn}
        stack = np.vstack(list(amps.values())) if amps else np.zeros((1, rpm.size))
        with np.errstate(invalid="ignore"):
            level = float(np.nanmedian(np.nanmax(stack, axis=0))) if stack.size else 0.0
        floor = level * RESPONSE_FLOOR if level > 0 else None
        for m in dyn:
            amp = amps[m]
            a_ax.plot(rpm, amp, color=colors[m], lw=1.3, label=f"{p} {m}X")
            ph = np.asarray(phase_lag_deg(result.probe_orders[p][m]), dtype=float)
            if floor is not None:
                ph = np.where(amp >= floor, ph, np.nan)
            p_ax.plot(*_phase_line(rpm, ph), color=colors[m], lw=1.1, label=f"{p} {m}X")
        if dyn:
            a_ax.set_yscale("log")
            if floor is not None:
                top_data = float(np.nanmax(stack))
                top = min(top_data * 2.0, level * RESPONSE_CEILING)
                a_ax.set_ylim(floor, max(top, floor * 10.0))
                if top_data > level * RESPONSE_CEILING:
                    a_ax.text(
                        0.99,
                        0.98,
                        f"peaks up to {top_data:.3g} off scale (undamped)",
                        transform=a_ax.transAxes,
                        ha="right",
                        va="top",
                        fontsize=6.5,
                        color="0.3",
                    )
        if o_ax is not None:
            x0 = result.probe_orders[p][0].real * (1e6 if amplitude == "um_pkpk" else 1.0)
            o_ax.plot(rpm, x0, color="0.25", lw=1.3, label=f"{p} 0X static offset")
            o_ax.set_ylabel(f"0X static offset [{unit0}]")
            o_ax.axhline(0.0, color="k", lw=0.6)
        a_ax.set_ylabel(label)
        p_ax.set_ylabel("phase lag [deg]\n(keyphasor to positive peak)")
        p_ax.set_ylim(0, 360)
        p_ax.set_yticks([0, 90, 180, 270, 360])
        if axes is None:
            a_ax.set_title(p, fontsize=9)
        for ax in (a_ax, p_ax, o_ax):
            if ax is None:
                continue
            ax.grid(True, alpha=0.3)
            if np.any(result.unstable):
                ax.fill_between(
                    rpm,
                    0,
                    1,
                    where=result.unstable,
                    color="red",
                    alpha=0.12,
                    lw=0,
                    transform=ax.get_xaxis_transform(),
                    label="unstable",
                )
        (o_ax or p_ax).set_xlabel("shaft speed [rpm]")
        a_ax.legend(fontsize=7, loc="upper left", framealpha=0.85)
    if static and names:  # one offset scale for every probe (a probe across gravity reads 0)
        scale0 = 1e6 if amplitude == "um_pkpk" else 1.0
        _set_linear_limits(
            panels[0][2], np.concatenate([result.probe_orders[p][0].real * scale0 for p in names])
        )
    fig.suptitle(
        f"{result.load} response: {result.model} ({result.method}); "
        f"amplitude {'µm pk-pk' if amplitude == 'um_pkpk' else 'm 0-pk'}",
        fontsize=9,
    )
    return fig


def _set_linear_limits(ax: Any, y: np.ndarray) -> None:
    """Limits of a linear panel from the 1st-99th percentile (a few unbounded points at
    undamped resonances must not flatten the rest), with 10 % margin."""
    fin = y[np.isfinite(y)]
    if not fin.size:
        return
    lo, hi = np.percentile(fin, [1.0, 99.0])
    lo, hi = min(lo, 0.0), max(hi, 0.0)
    pad = 0.1 * (hi - lo) if hi > lo else max(abs(hi), 1e-12)
    ax.set_ylim(lo - pad, hi + pad)


def save_response(result: ResponseResult, path: str | Path, **kwargs: Any) -> Path:
    """:func:`plot_response` written to a PNG atomically."""
    return save_figure(plot_response(result, **kwargs), path)
