"""Speed-axis content of the Rerun view: measured vs predicted 1X/2X amplitude and phase,
unstable ranges, resonance speeds and the Campbell diagram.

Rerun's time-series views always plot against the *active* timeline, so a speed axis
would disappear whenever the user scrubs the ``time`` timeline of the raw traces. The
comparison plots are therefore drawn as static 2D plots (frame, grid, tick labels,
lines, points, bands) in plot coordinates: x = speed [rpm] mapped to ``0..WIDTH``,
y = the quantity mapped to ``0..-HEIGHT`` (Rerun's 2D y axis points down). They stay
visible on every timeline; a cursor line on the ``time`` timeline marks the speed of the
current dwell or ramp window. Every point and line carries its exact values as
``AnyValues`` (``speed_rpm``, ``amplitude_m``, ``phase_deg``, ``frequency_hz``,
``flags``), shown by the viewer when an item is selected and read back by the tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotorlab.viz.rerun_signals import NsTimeColumn, strips_column

WIDTH, HEIGHT = 1000.0, 420.0
#: Flag classes of measured points, most severe first; colours on the dark viewer background.
FLAG_CLASSES = ("unstable", "clipped", "transient", "ramp", "dwell")
CLASS_COLORS = {
    "unstable": (230, 50, 50),
    "clipped": (230, 60, 230),
    "transient": (240, 200, 40),
}
ORDER_COLORS = {1: (70, 150, 240), 2: (60, 200, 90)}
PRED_COLORS = {1: (150, 200, 255), 2: (160, 240, 170)}
MEAS_BAND = (230, 50, 50, 110)
PRED_BAND = (255, 150, 30, 110)
MEAS_RES = (240, 240, 240)
PRED_RES = (255, 150, 30)
GRID = (70, 70, 70)
HATCH_STEP = 5.0  # view units between hatch lines
LABEL_GAP = 70.0  # view units a speed label needs (width)
LABEL_ROW = 38.0  # and its height
AXIS = (170, 170, 170)
CURSOR = (255, 220, 0)


@dataclass
class SpeedContent:
    """What the speed-axis plots show (both sides optional)."""

    measured: Any = None  # OrderTrack
    predicted: Any = None  # OrderTrack
    measured_ranges: list[tuple[float, float]] = field(default_factory=list)
    predicted_ranges: list[tuple[float, float]] = field(default_factory=list)
    measured_resonances: list[tuple[float, str, int]] = field(default_factory=list)
    predicted_resonances: list[tuple[float, str, int]] = field(default_factory=list)
    campbell: Any = None  # rotorlab.solve CampbellResult
    probes: list[str] = field(default_factory=list)
    speed_range_rpm: tuple[float, float] = (0.0, 1.0)
    cursor: list[tuple[float, float]] = field(default_factory=list)  # (time_s, rpm)


def flag_class(flags: str, segment: str) -> str:
    """The class a measured point is drawn in (see :data:`FLAG_CLASSES`)."""
    words = set(str(flags).split(","))
    for c in ("unstable", "clipped", "transient"):
        if c in words:
            return c
    return "ramp" if segment == "ramp" else "dwell"


def nice_ticks(lo: float, hi: float, n: int = 6) -> np.ndarray:
    """Round tick values (1, 2, 5 x 10^k steps) inside ``[lo, hi]``."""
    span = hi - lo
    if not np.isfinite(span) or span <= 0:
        return np.array([lo])
    raw = span / n
    mag = 10.0 ** np.floor(np.log10(raw))
    step = mag * min((1.0, 2.0, 5.0, 10.0), key=lambda s: abs(s * mag - raw))
    ticks = np.arange(np.ceil(lo / step) * step, hi + 0.5 * step, step)
    return ticks[ticks <= hi + 1e-9 * span]


@dataclass
class Frame:
    """One 2D plot: maps data (x [rpm], y) to view coordinates."""

    path: str
    x_range: tuple[float, float]
    y_range: tuple[float, float]  # in plotted units (log10 of y when log_y)
    log_y: bool = False

    def xy(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.asarray(x, float), np.asarray(y, float)
        if self.log_y:
            with np.errstate(divide="ignore", invalid="ignore"):
                y = np.log10(y)
        (x0, x1), (y0, y1) = self.x_range, self.y_range
        return np.c_[(x - x0) / (x1 - x0) * WIDTH, -(y - y0) / (y1 - y0) * HEIGHT]

    def bounds(self) -> tuple[list[float], list[float]]:
        """View bounds (x_range, y_range) with room for tick labels."""
        return [-95.0, WIDTH + 25.0], [-HEIGHT - 50.0, 160.0]


def _label_points(rr, stream, path, pos, labels, color=AXIS) -> None:
    stream.log(
        path,
        rr.Points2D(pos, labels=labels, radii=0.5, colors=color, show_labels=True),
        static=True,
    )


def draw_axes(rr: Any, stream: Any, fr: Frame, *, title: str, y_label: str) -> None:
    """Box, grid, tick labels and titles of ``fr`` (static)."""
    box = np.array([[0, 0], [WIDTH, 0], [WIDTH, -HEIGHT], [0, -HEIGHT], [0, 0]], float)
    stream.log(
        f"{fr.path}/axes/box",
        rr.LineStrips2D([box], colors=AXIS, radii=1.0, draw_order=5.0),
        static=True,
    )
    xt = nice_ticks(*fr.x_range, n=8)
    (y0, y1) = fr.y_range
    yt = np.arange(np.ceil(y0), np.floor(y1) + 1.0) if fr.log_y else nice_ticks(y0, y1, n=5)
    if fr.log_y and yt.size > 7:
        yt = yt[:: int(np.ceil(yt.size / 7))]
    xs = fr.xy(xt, np.full(xt.size, 10.0**y0 if fr.log_y else y0))[:, 0]
    ys = -(yt - y0) / (y1 - y0) * HEIGHT
    grid = [np.array([[x, 0.0], [x, -HEIGHT]]) for x in xs]
    grid += [np.array([[0.0, y], [WIDTH, y]]) for y in ys]
    stream.log(
        f"{fr.path}/axes/grid",
        rr.LineStrips2D(grid, colors=GRID, radii=0.6, draw_order=1.0),
        static=True,
    )
    _label_points(
        rr,
        stream,
        f"{fr.path}/axes/xticks",
        np.c_[xs, np.full(xs.size, 18.0)],
        [f"{v:g}" for v in xt],
    )
    ylab = [f"{10.0**v:g}" for v in yt] if fr.log_y else [f"{v:g}" for v in yt]
    _label_points(rr, stream, f"{fr.path}/axes/yticks", np.c_[np.full(ys.size, -45.0), ys], ylab)
    _label_points(
        rr,
        stream,
        f"{fr.path}/axes/titles",
        np.array([[WIDTH / 2, 56.0], [WIDTH / 2, -HEIGHT - 28.0]]),
        ["speed [rpm]", f"{title} — {y_label}"],
        color=(220, 220, 220),
    )


def _band(rr, stream, path, fr, ranges, color, upper: bool) -> None:
    """Unstable ranges as hatched bands (vertical hatch lines, outline box) over the frame.

    Measured bands hatch the upper half, model bands the lower half, so overlaps stay legible.
    """
    if not ranges:
        return
    y_a, y_b = (-HEIGHT, -0.5 * HEIGHT) if upper else (-0.5 * HEIGHT, 0.0)
    hatch, mins, sizes = [], [], []
    for lo, hi in ranges:
        x = np.clip(fr.xy(np.array([lo, hi]), np.ones(2))[:, 0], 0.0, WIDTH)  # drawing only
        for v in np.arange(x[0], x[1] + 1e-9, HATCH_STEP):
            hatch.append(np.array([[v, y_a], [v, y_b]]))
        mins.append((x[0], y_a))
        sizes.append((max(x[1] - x[0], 1.0), y_b - y_a))
    stream.log(
        f"{path}/hatch",
        rr.LineStrips2D(hatch, colors=color, radii=0.8, draw_order=0.5),
        static=True,
    )
    stream.log(
        path,
        rr.Boxes2D(
            mins=mins,
            sizes=sizes,
            colors=color[:3],
            radii=1.0,
            draw_order=0.6,
        ),
        rr.AnyValues(
            lo_rpm=np.array([r[0] for r in ranges], float),
            hi_rpm=np.array([r[1] for r in ranges], float),
        ),
        static=True,
    )


def _vlines(rr, stream, path, fr, res, color) -> None:
    """Resonance speeds as vertical lines (labels: :func:`_resonance_labels`)."""
    if not res:
        return
    sp = np.array([r[0] for r in res], float)
    x = fr.xy(sp, np.ones(sp.size))[:, 0]
    strips = [np.array([[v, 0.0], [v, -HEIGHT]]) for v in x]
    stream.log(
        path,
        rr.LineStrips2D(strips, colors=color, radii=0.8, draw_order=6.0),
        rr.AnyValues(speed_rpm=sp, order=np.array([r[2] for r in res], float)),
        static=True,
    )


def _resonance_labels(rr, stream, fr, meas, pred) -> None:
    """Speeds of both sides' resonances written inside the top of the frame, in up to
    3 rows where labels would overlap (one label needs LABEL_GAP x LABEL_ROW view units)."""
    items = [(r[0], MEAS_RES) for r in meas] + [(r[0], PRED_RES) for r in pred]
    if not items:
        return
    x = fr.xy(np.array([i[0] for i in items], float), np.ones(len(items)))[:, 0]
    rows_end = [-np.inf] * 3
    ys = np.empty(x.size)
    for k in np.argsort(x, kind="stable"):
        free = [i for i, e in enumerate(rows_end) if x[k] - e > LABEL_GAP]
        row = free[0] if free else int(np.argmin(rows_end))
        rows_end[row] = x[k]
        ys[k] = -HEIGHT + 16.0 + LABEL_ROW * row
    stream.log(
        f"{fr.path}/resonance/labels",
        rr.Points2D(
            np.c_[x, ys],
            labels=[f"{i[0]:.0f}" for i in items],
            colors=[i[1] for i in items],
            radii=0.5,
            show_labels=True,
        ),
        static=True,
    )


def draw_legend(rr: Any, stream: Any, fr: Frame, entries: list[tuple[str, tuple]]) -> None:
    """A row of coloured labels under the x-axis title (static)."""
    if not entries:
        return
    per_row = int(np.ceil(len(entries) / 2))
    k = np.arange(len(entries))
    x = (k % per_row + 0.5) * WIDTH / per_row
    y = 98.0 + 42.0 * (k // per_row)
    stream.log(
        f"{fr.path}/axes/legend",
        rr.Points2D(
            np.c_[x, y],
            labels=[e[0] for e in entries],
            colors=[e[1][:3] for e in entries],
            radii=0.5,
            show_labels=True,
        ),
        static=True,
    )


def _legend_entries(content: SpeedContent) -> list[tuple[str, tuple]]:
    e = []
    if content.measured is not None:
        e += [("1X meas", ORDER_COLORS[1]), ("2X meas", ORDER_COLORS[2])]
        seg = content.measured.extra.get("segment", None)
        if seg is not None and np.any(seg == "ramp"):
            e.append(("small: ramp", ORDER_COLORS[1]))
        for c in ("unstable", "clipped", "transient"):
            if np.any([c in str(f).split(",") for f in content.measured.flags]):
                e.append((c, CLASS_COLORS[c]))
    if content.predicted is not None:
        e += [("1X model", PRED_COLORS[1]), ("2X model", PRED_COLORS[2])]
    if content.measured_ranges:
        e.append(("unstable meas", MEAS_BAND))
    if content.predicted_ranges:
        e.append(("unstable model", PRED_BAND))
    if content.measured_resonances:
        e.append(("| res. meas", MEAS_RES))
    if content.predicted_resonances:
        e.append(("| res. model", PRED_RES))
    if content.cursor:
        e.append(("| speed now", CURSOR))
    return e


def _unwrap_strips(xy: np.ndarray, phase: np.ndarray | None) -> list[np.ndarray]:
    """Split a curve at NaNs (and at phase wraps of more than 180 deg)."""
    ok = np.isfinite(xy).all(axis=1)
    brk = ~ok
    if phase is not None:
        jump = np.r_[False, np.abs(np.diff(phase)) > 180.0]
        brk = brk | jump
    out, cur = [], []
    for k in range(xy.shape[0]):
        if brk[k] and cur:
            if len(cur) > 1:
                out.append(np.array(cur))
            cur = []
        if ok[k]:
            cur.append(xy[k])
    if len(cur) > 1:
        out.append(np.array(cur))
    return out


def amplitude_range(content: SpeedContent) -> tuple[float, float]:
    """log10 y range [log10 um] from the measured amplitudes (else predicted), whole decades."""
    for tr in (content.measured, content.predicted):
        if tr is None:
            continue
        m = np.isin(tr.order, (1, 2)) & np.isfinite(tr.amplitude_m) & (tr.amplitude_m > 0)
        if not np.any(m):
            continue
        v = tr.amplitude_m[m] * 1e6
        lo = np.floor(np.log10(np.percentile(v, 1)))
        if tr is content.measured:  # measured data decide the frame; predictions may run off
            hi = np.ceil(np.log10(v.max() * 1.5))
        else:  # model only: an undamped model's peaks are unbounded, frame the bulk
            hi = np.ceil(np.log10(np.percentile(v, 95) * 10.0))
        return float(lo), float(max(hi, lo + 1.0))
    return -1.0, 3.0


def log_speed_plots(rr: Any, content: SpeedContent, *, stream: Any) -> dict[str, int]:
    """All comparison plots under ``/compare``; returns the number of points per entity."""
    counts: dict[str, int] = {}
    xr = content.speed_range_rpm
    amp_range = amplitude_range(content)
    cls = None if content.measured is None else _flag_classes(content.measured)
    for p in content.probes:
        frames = {
            "amplitude": Frame(f"compare/{p}/amplitude", xr, amp_range, log_y=True),
            "phase": Frame(f"compare/{p}/phase", xr, (0.0, 360.0)),
        }
        for kind, fr in frames.items():
            draw_axes(
                rr,
                stream,
                fr,
                title=f"{p} 1X/2X {kind}",
                y_label="amplitude [um 0-pk], log scale"
                if kind == "amplitude"
                else "phase lag [deg] (keyphasor mark to positive peak)",
            )
            _band(
                rr,
                stream,
                f"{fr.path}/unstable/measured",
                fr,
                content.measured_ranges,
                MEAS_BAND,
                upper=True,
            )
            _band(
                rr,
                stream,
                f"{fr.path}/unstable/predicted",
                fr,
                content.predicted_ranges,
                PRED_BAND,
                upper=False,
            )
            meas = [r for r in content.measured_resonances if r[1] in (p, "")]
            pred = [r for r in content.predicted_resonances if r[1] in (p, "")]
            _vlines(rr, stream, f"{fr.path}/resonance/measured", fr, meas, MEAS_RES)
            _vlines(rr, stream, f"{fr.path}/resonance/predicted", fr, pred, PRED_RES)
            _resonance_labels(rr, stream, fr, meas, pred)
            for n in (1, 2):
                counts.update(_predicted_curve(rr, stream, fr, kind, content.predicted, p, n))
                counts.update(_measured_points(rr, stream, fr, kind, content.measured, p, n, cls))
            _cursor(rr, stream, fr, content.cursor)
            draw_legend(rr, stream, fr, _legend_entries(content))
    if content.campbell is not None or content.measured_resonances or content.predicted_resonances:
        counts.update(_campbell(rr, stream, content))
    return counts


def _predicted_curve(rr, stream, fr, kind, track, probe, n) -> dict[str, int]:
    if track is None:
        return {}
    sel = (track.probe == probe) & (track.order == n)
    if not np.any(sel):
        return {}
    o = np.argsort(track.speed_rpm[sel], kind="stable")
    rpm, amp, ph = (track.speed_rpm[sel][o], track.amplitude_m[sel][o], track.phase_deg[sel][o])
    y = amp * 1e6 if kind == "amplitude" else ph
    strips = _unwrap_strips(fr.xy(rpm, y), ph if kind == "phase" else None)
    path = f"{fr.path}/predicted/{n}X"
    stream.log(
        path,
        rr.LineStrips2D(strips, colors=PRED_COLORS[n], radii=1.2, draw_order=3.0),
        rr.AnyValues(speed_rpm=rpm, amplitude_m=amp, phase_deg=ph),
        static=True,
    )
    return {path: int(rpm.size)}


def _flag_classes(track) -> np.ndarray:
    seg = track.extra.get("segment", np.full(len(track), "dwell", dtype=object))
    return np.array([flag_class(f, s) for f, s in zip(track.flags, seg, strict=True)], dtype=object)


def _measured_points(rr, stream, fr, kind, track, probe, n, cls) -> dict[str, int]:
    if track is None:
        return {}
    sel = (track.probe == probe) & (track.order == n)
    out = {}
    for c in FLAG_CLASSES:
        m = sel & (cls == c) & np.isfinite(track.amplitude_m)
        if kind == "phase":
            m &= np.isfinite(track.phase_deg)
        if not np.any(m):
            continue
        rpm, amp, ph = track.speed_rpm[m], track.amplitude_m[m], track.phase_deg[m]
        y = amp * 1e6 if kind == "amplitude" else ph
        color = CLASS_COLORS.get(c, ORDER_COLORS[n])
        radius = 2.0 if c == "ramp" else 4.5
        path = f"{fr.path}/measured/{n}X/{c}"
        stream.log(
            path,
            rr.Points2D(
                fr.xy(rpm, y),
                colors=color,
                radii=rr.Radius.ui_points(radius),
                draw_order=4.0 if c == "ramp" else 7.0,
            ),
            rr.AnyValues(
                speed_rpm=rpm,
                amplitude_m=amp,
                phase_deg=ph,
                flags=[str(f) for f in track.flags[m]],
            ),
            static=True,
        )
        out[path] = int(m.sum())
    return out


def _cursor(rr, stream, fr, cursor) -> None:
    """Vertical line at the speed of the current window, on the ``time`` timeline."""
    if not cursor:
        return
    t = np.array([c[0] for c in cursor], float)
    x = fr.xy(np.array([c[1] for c in cursor], float), np.ones(t.size))[:, 0]
    strips = [np.array([[v, 0.0], [v, -HEIGHT]]) for v in x]
    stream.send_columns(
        f"{fr.path}/cursor",
        indexes=[NsTimeColumn.from_seconds(t)],
        columns=[strips_column(rr, strips)],
    )
    stream.log(
        f"{fr.path}/cursor",
        rr.LineStrips2D.from_fields(colors=CURSOR, radii=rr.Radius.ui_points(1.5), draw_order=8.0),
        static=True,
    )


def _campbell(rr, stream, content: SpeedContent) -> dict[str, int]:
    xr = content.speed_range_rpm
    f_top = 2.6 * xr[1] / 60.0
    fr = Frame("compare/campbell", xr, (0.0, f_top))
    draw_axes(rr, stream, fr, title="Campbell diagram", y_label="frequency [Hz]")
    _band(
        rr,
        stream,
        "compare/campbell/unstable/measured",
        fr,
        content.measured_ranges,
        MEAS_BAND,
        upper=True,
    )
    _band(
        rr,
        stream,
        "compare/campbell/unstable/predicted",
        fr,
        content.predicted_ranges,
        PRED_BAND,
        upper=False,
    )
    rpm = np.linspace(xr[0], xr[1], 50)
    for n in (1, 2):
        stream.log(
            f"compare/campbell/excitation/{n}X",
            rr.LineStrips2D(
                [fr.xy(rpm, n * rpm / 60.0)],
                colors=ORDER_COLORS[n],
                radii=1.0,
                labels=f"{n}X",
                draw_order=2.0,
            ),
            static=True,
        )
    counts = {}
    cb = content.campbell
    if cb is not None:
        f = np.abs(cb.eigenvalues.imag) / (2 * np.pi)
        sp = cb.speeds_rpm
        strips = []
        for b in range(f.shape[1]):
            strips += _unwrap_strips(fr.xy(sp, f[:, b]), None)
        stream.log(
            "compare/campbell/model",
            rr.LineStrips2D(strips, colors=(200, 200, 200), radii=1.0, draw_order=3.0),
            rr.AnyValues(speeds_rpm=sp),
            static=True,
        )
        counts["compare/campbell/model"] = int(f.shape[1])
    for tag, res, color in (
        ("measured", content.measured_resonances, MEAS_RES),
        ("predicted", content.predicted_resonances, PRED_RES),
    ):
        if not res:
            continue
        s = np.array([r[0] for r in res], float)
        n = np.array([r[2] for r in res], float)
        path = f"compare/campbell/resonance/{tag}"
        stream.log(
            path,
            rr.Points2D(
                fr.xy(s, n * s / 60.0),
                colors=color,
                radii=rr.Radius.ui_points(6.0 if tag == "measured" else 4.0),
                labels=[
                    f"{r[0]:.0f} rpm {r[1]} ({'meas' if tag == 'measured' else 'model'})"
                    for r in res
                ],
                show_labels=False,
                draw_order=7.0,
            ),
            rr.AnyValues(speed_rpm=s, order=n, frequency_hz=n * s / 60.0),
            static=True,
        )
        counts[path] = int(s.size)
    return counts


def frame_bounds() -> tuple[list[float], list[float]]:
    """Visual bounds of every comparison plot (for the blueprint)."""
    return Frame("", (0.0, 1.0), (0.0, 1.0)).bounds()
