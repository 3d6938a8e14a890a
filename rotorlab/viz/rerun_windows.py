"""Per tracked window (dwell, or ramp window = speed bin of a ramp) on the ``time`` timeline:
raw and 1X/2X-filtered orbit, order vectors, spectrum and a table, under ``/window``.

Each window is logged at the time its rows start (dwells) or at the ramp window's centre,
so that scrubbing the time cursor shows the window the cursor is in (latest-at). The
filtered orbits come from the window's order rows: with probe complex amplitudes
``P_n = A_n exp(-j phi_n)`` of a probe pair, ``(Y_n, Z_n)`` solve the same 2x2 direction
system as the samples (:func:`rotorlab.signal.orbit.to_yz` is linear), and the orbit is
``y = Re(Y_n e^{j n theta})``, ``z = Re(Z_n e^{j n theta})``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotorlab.viz.rerun_signals import ORDER_COLORS, UM_PER_M

#: Whole revolutions of raw samples drawn as the raw orbit of a window.
RAW_ORBIT_REVS = 4
#: Spectra are drawn up to this many times the 1X frequency.
SPECTRUM_MAX_ORDER = 10.0
SPECTRUM_COLOR = (180, 120, 220)
#: Length of the time blocks whose samples give the ramp windows' full spectra [s] (the
#: speed changes within a block: lines are smeared by the ramp rate times this span).
RAMP_SPECTRUM_S = 2.0
#: Finest frequency resolution of the ramp-window spectra [Hz] (the tracker's dwell spectra:
#: 0.5 Hz); the segment is the largest power of two of samples within it and the span.
RAMP_SPECTRUM_RES_HZ = 0.5


def windows(track: Any) -> list[dict[str, Any]]:
    """One entry per tracked window: kind, log time, span, speed and the order rows
    ``(probe, order) -> (amplitude_m, phase_deg, flags)``; sorted by time."""
    r = track
    seg = r.extra.get("segment", np.full(len(r), "dwell", dtype=object))
    out: dict[tuple, dict[str, Any]] = {}
    for i in np.flatnonzero((seg == "dwell") | (seg == "ramp")):
        a, b = float(r.extra["t_start_s"][i]), float(r.extra["t_stop_s"][i])
        key = (str(seg[i]), a, b)
        w = out.setdefault(
            key, {"kind": key[0], "t": a, "span": (a, b), "rpm": float(r.speed_rpm[i]), "rows": {}}
        )
        w["rows"][(str(r.probe[i]), int(r.order[i]))] = (
            float(r.amplitude_m[i]),
            float(r.phase_deg[i]),
            str(r.flags[i]),
        )
    return sorted(out.values(), key=lambda w: w["t"])


def raw_orbit_spans(wins: list[dict[str, Any]], pulses: np.ndarray | None) -> list:
    """Per window the time span [s] of its raw orbit: 4 whole revolutions, the last ones of
    a dwell or the ones around a ramp window's centre (``None`` where there are fewer)."""
    out: list[tuple[float, float] | None] = []
    for w in wins:
        if pulses is None:
            out.append(None)
            continue
        if w["kind"] == "dwell":
            pw = pulses[(pulses >= w["span"][0]) & (pulses <= w["span"][1])]
            pw = pw[-RAW_ORBIT_REVS - 1 :]
        else:
            k = int(np.searchsorted(pulses, w["t"]))
            lo = max(0, k - RAW_ORBIT_REVS // 2)
            pw = pulses[lo : lo + RAW_ORBIT_REVS + 1]
        out.append((float(pw[0]), float(pw[-1])) if pw.size == RAW_ORBIT_REVS + 1 else None)
    return out


def ramp_spectrum_spans(wins: list[dict[str, Any]]) -> tuple[list, list]:
    """Spans [s] whose samples give the ramp windows' full spectra, and per window the index
    of its span (``None`` for dwells, which use the tracker's spectra).

    The spans are the consecutive RAMP_SPECTRUM_S blocks of the time axis; a ramp window
    takes the block containing its centre (ramp windows are closer than the span, so one
    spectrum serves several windows and none is computed twice).
    """
    spans: list[tuple[float, float]] = []
    index: dict[int, int] = {}
    of_window: list[int | None] = []
    for w in wins:
        if w["kind"] != "ramp":
            of_window.append(None)
            continue
        b = int(np.floor(w["t"] / RAMP_SPECTRUM_S))
        if b not in index:
            index[b] = len(spans)
            spans.append((b * RAMP_SPECTRUM_S, (b + 1) * RAMP_SPECTRUM_S))
        of_window.append(index[b])
    return spans, of_window


def _vector(row: tuple[float, float, str] | None) -> complex | None:
    if row is None or not np.isfinite(row[0]) or not np.isfinite(row[1]):
        return None
    return row[0] * np.exp(-1j * np.radians(row[1]))


def log_windows(
    rr: Any,
    *,
    rec: Any,
    measured: Any,
    wins: list[dict[str, Any]],
    pair: tuple[str, str] | None,
    raw: dict[int, dict[str, list[np.ndarray]]] | None,
    stream: Any,
) -> dict[str, int]:
    """Log every window of :func:`windows` in bulk (one ``send_columns`` per entity; a
    window without an item gets an empty batch, which draws nothing). ``raw`` holds the
    raw-orbit samples per window index and probe (see :func:`raw_orbit_spans`).

    Returns counts (``dwell``, ``ramp`` windows, ``orbits``).
    """
    from rotorlab.viz.rerun_signals import NsTimeColumn

    if not wins:
        return {"dwell": 0, "ramp": 0, "orbits": 0}
    times = NsTimeColumn.from_seconds(np.array([w["t"] for w in wins]))
    counts = {
        "dwell": sum(w["kind"] == "dwell" for w in wins),
        "ramp": sum(w["kind"] == "ramp" for w in wins),
        "orbits": 0,
    }
    if pair is not None:
        dirs = [rec.probes[q].direction_deg for q in pair]
        for n in (1, 2):
            paths = _filtered_orbits(wins, pair, dirs, n)
            counts["orbits"] += sum(p is not None for p in paths)
            _send_strips(rr, stream, f"window/orbit/{n}X", times, paths)
            stream.log(
                f"window/orbit/{n}X",
                rr.LineStrips2D.from_fields(
                    colors=ORDER_COLORS[n],
                    radii=rr.Radius.ui_points(2.0 if n == 1 else 1.5),
                    draw_order=10.0 + n,
                ),
                static=True,
            )
        paths = [_raw_orbit((raw or {}).get(k, {}), pair, dirs) for k in range(len(wins))]
        _send_strips(rr, stream, "window/orbit/raw", times, paths)
        stream.log(
            "window/orbit/raw",
            rr.LineStrips2D.from_fields(
                colors=(150, 150, 150), radii=rr.Radius.ui_points(0.8), draw_order=5.0
            ),
            static=True,
        )
    _, span_of = ramp_spectrum_spans(wins)
    spec_raw = {j: (raw or {}).get(len(wins) + j, {}) for j in span_of if j is not None}
    fs = None if pair is None else rec.probes[pair[0]].sample_rate_hz
    rot = -1 if (rec.metadata.rotation_sense or "positive_x") == "negative_x" else 1
    _spectra(
        rr,
        measured,
        wins,
        stream,
        pair=pair,
        dirs=None if pair is None else dirs,
        span_of=span_of,
        span_samples=spec_raw,
        fs=fs,
        rotation_sign=rot,
    )
    _vectors(rr, wins, times, stream)
    stream.send_columns(
        "window/info",
        indexes=[times],
        columns=rr.TextDocument.columns(
            text=[_info(w) for w in wins], media_type=["text/markdown"] * len(wins)
        ),
    )
    return counts


def _send_strips(rr, stream, path, times, paths) -> None:
    from rotorlab.viz.rerun_signals import strips_column

    stream.send_columns(path, indexes=[times], columns=[strips_column(rr, paths)])


def _filtered_orbits(wins, pair, dirs, n) -> list[np.ndarray | None]:
    """Per window the order-``n`` orbit ellipse (y, -z) [um] from its probe vectors, 181
    points over one cycle (``None`` without both vectors); all windows in one pass."""
    from rotorlab.signal.orbit import to_yz

    va = [_vector(w["rows"].get((pair[0], n))) for w in wins]
    vb = [_vector(w["rows"].get((pair[1], n))) for w in wins]
    ok = [a is not None and b is not None for a, b in zip(va, vb, strict=True)]
    out: list[np.ndarray | None] = [None] * len(wins)
    if not any(ok):
        return out
    pa_ = np.array([a for a, k in zip(va, ok, strict=True) if k])
    pb_ = np.array([b for b, k in zip(vb, ok, strict=True) if k])
    y, z = to_yz(pa_, pb_, direction1_deg=dirs[0], direction2_deg=dirs[1])
    e = np.exp(1j * n * np.linspace(0.0, 2 * np.pi, 181))
    pts = np.stack([(y[:, None] * e).real, -(z[:, None] * e).real], axis=-1) * UM_PER_M
    for i, k in enumerate(np.flatnonzero(ok)):
        out[k] = pts[i]
    return out


def _raw_orbit(pieces, pair, dirs) -> np.ndarray | None:
    """Raw y-z path of the window's revolutions about its mean (the 0X offset is the static
    position), drawn as (y, -z) [um]."""
    from rotorlab.signal.orbit import to_yz

    s1 = np.concatenate(pieces.get(pair[0], [np.empty(0)]))
    s2 = np.concatenate(pieces.get(pair[1], [np.empty(0)]))
    if s1.size != s2.size or not s1.size:
        return None
    y, z = to_yz(s1, s2, direction1_deg=dirs[0], direction2_deg=dirs[1])
    return np.c_[y - y.mean(), -(z - z.mean())] * UM_PER_M


def _spectra(
    rr, measured, wins, stream, *, pair, dirs, span_of, span_samples, fs, rotation_sign
) -> None:
    """Full spectrum of the probe pair (else one probe's) per window: dwells from the
    tracker's spectra, ramp windows from the samples of their span (``span_of[k]`` indexes
    ``span_samples``; computed once per span, drawn up to SPECTRUM_MAX_ORDER times the
    highest 1X of the span's windows, so that the windows of a span share one chart);
    cleared where there is none. One ``send_columns`` for all windows."""
    from rotorlab.viz.rerun_signals import NsTimeColumn, tensor_column

    table: dict[float, dict[str, Any]] = {}
    for name, rpm, sp in getattr(measured, "spectra", []) or []:
        table.setdefault(float(rpm), {})[name] = sp
    span_rpm: dict[int, float] = {}
    for k, w in enumerate(wins):
        if span_of[k] is not None:
            span_rpm[span_of[k]] = max(span_rpm.get(span_of[k], 0.0), w["rpm"])
    ramp: dict[int, dict[str, Any]] = {}
    if pair is not None and fs:
        first_rpm: dict[int, float] = {}
        for k, w in enumerate(wins):
            if span_of[k] is not None:
                first_rpm.setdefault(span_of[k], w["rpm"])
        pieces = {j: span_samples.get(j, {}) for j in first_rpm}
        ramp = ramp_spectra(pieces, pair, dirs, fs, rotation_sign, first_rpm)
    t_on, t_off = [], []
    charts: dict[tuple, tuple[np.ndarray, np.ndarray] | None] = {}  # (kind, index) -> bars
    rows: list[tuple[np.ndarray, np.ndarray]] = []
    for k, w in enumerate(wins):
        j = span_of[k]
        key = ("span", j) if j is not None else ("window", k)
        if key not in charts:
            if j is not None and pair is not None and fs:
                sp = ramp.get(j, {})
                rpm = span_rpm[j]
            else:
                sp = _nearest(table, w["rpm"]) if w["kind"] == "dwell" else {}
                rpm = w["rpm"]
            charts[key] = _chart(sp, rpm) if sp else None
        if charts[key] is None:
            t_off.append(w["t"])
            continue
        t_on.append(w["t"])
        rows.append(charts[key])
    if rows:
        stream.send_columns(
            "window/spectrum",
            indexes=[NsTimeColumn.from_seconds(np.array(t_on))],
            columns=[
                tensor_column(rr, rr.BarChart.descriptor_values(), [r[0] for r in rows]),
                tensor_column(rr, rr.BarChart.descriptor_abscissa(), [r[1] for r in rows]),
                rr.ComponentColumn(
                    rr.BarChart.descriptor_color(),
                    rr.components.ColorBatch([SPECTRUM_COLOR] * len(rows)),
                ),
            ],
        )
    if t_off:
        stream.send_columns(
            "window/spectrum",
            indexes=[NsTimeColumn.from_seconds(np.array(t_off))],
            columns=rr.Clear.columns(is_recursive=[False] * len(t_off)),
        )


def _chart(sp: dict[str, Any], rpm: float) -> tuple[np.ndarray, np.ndarray]:
    """Bars (values [um], abscissa [Hz]) of the chart of spectrum ``sp`` up to
    SPECTRUM_MAX_ORDER x the 1X frequency at ``rpm`` (full spectrum: negative = backward)."""
    full = [v for name, v in sp.items() if "+" in name]
    if full:
        f = np.concatenate([-full[0].freq_hz[:0:-1], full[0].freq_hz])
        a = np.concatenate([full[0].backward_m[:0:-1], full[0].forward_m])
    else:
        f, a = sp[sorted(sp)[0]]
    lim = np.abs(f) <= SPECTRUM_MAX_ORDER * rpm / 60.0
    return a[lim] * UM_PER_M, f[lim]


#: Ramp spans whose spectra are computed in one Welch call (bounds the memory: 32 spans of
#: 2 s at 20 kHz are 20 MB of complex samples).
RAMP_SPECTRUM_BATCH = 32


def ramp_spectra(
    span_samples: dict[int, dict[str, list[np.ndarray]]],
    pair: tuple[str, str],
    dirs: list[float],
    fs: float,
    rotation_sign: int,
    span_rpm: dict[int, float],
) -> dict[int, dict[str, Any]]:
    """Full spectrum of the probe pair for each span ``j`` of ``span_samples`` (pieces of
    the samples [m] of each probe, in time order), as ``{j: {"<p1>+<p2>": FullSpectrum}}``;
    spans with fewer than 4 revolutions at ``span_rpm[j]`` (or unequal probe lengths) are
    left out.

    The same spectrum as :func:`rotorlab.signal.orbit.full_spectrum` (flat-top Welch of
    ``y + j z``, forward = positive frequencies for ``rotation_sign`` > 0) with a
    power-of-two segment (an FFT of 40 000 points took 30x longer than of 32 768), but
    spans of equal length go through one ``scipy.signal.welch`` call (``axis=-1``):
    per call scipy builds the window and its scale (measured 3.5 ms of the 7 ms per span).
    """
    from scipy.signal import welch

    from rotorlab.signal.orbit import FullSpectrum, to_yz

    groups: dict[int, list[tuple[int, np.ndarray, np.ndarray]]] = {}
    for j, pieces in span_samples.items():
        s1 = np.concatenate(pieces.get(pair[0], [np.empty(0)]))
        s2 = np.concatenate(pieces.get(pair[1], [np.empty(0)]))
        if s1.size != s2.size or s1.size < fs / span_rpm[j] * 60.0 * 4:  # 4 revolutions
            continue
        groups.setdefault(s1.size, []).append((j, s1, s2))
    out: dict[int, dict[str, Any]] = {}
    name = "+".join(pair)
    for size, items in groups.items():
        n = 2 ** int(np.floor(np.log2(min(size, fs / RAMP_SPECTRUM_RES_HZ))))
        for b in range(0, len(items), RAMP_SPECTRUM_BATCH):
            part = items[b : b + RAMP_SPECTRUM_BATCH]
            y, z = to_yz(
                np.stack([it[1] for it in part]),
                np.stack([it[2] for it in part]),
                direction1_deg=dirs[0],
                direction2_deg=dirs[1],
            )
            f, p = welch(
                y + 1j * z,
                fs=fs,
                window="flattop",
                nperseg=n,
                return_onesided=False,
                scaling="spectrum",
                detrend="constant",
                axis=-1,
            )
            f, p = np.fft.fftshift(f), np.fft.fftshift(p, axes=-1)
            pos = f >= 0
            fp, neg_f = f[pos], -f[~pos][::-1]
            for (j, _, _), row in zip(part, p, strict=True):
                # the negative side, mirrored onto the positive frequencies
                neg = np.interp(fp, neg_f, row[~pos][::-1], left=0.0, right=0.0)
                fwd, bwd = (row[pos], neg) if rotation_sign >= 0 else (neg, row[pos])
                out[j] = {name: FullSpectrum(fp, np.sqrt(fwd), np.sqrt(bwd), span_rpm[j])}
    return out


def _vectors(rr, wins, times, stream) -> None:
    probes = sorted({p for w in wins for p, _ in w["rows"]})
    vec, cols, labels, lengths = [], [], [], []
    for w in wins:
        amps, labs, m = [], [], 0
        for p in probes:
            for n in (1, 2):
                x = _vector(w["rows"].get((p, n)))
                if x is None:
                    continue
                x = x * UM_PER_M
                vec.append((x.real, -x.imag))
                cols.append(ORDER_COLORS[n])
                labs.append(f"{p} {n}X {abs(x):.3g} um / {w['rows'][(p, n)][1]:.0f} deg")
                amps.append(abs(x))
                m += 1
        # labels only on vectors long enough to be told apart (all values: /window/info)
        labels += [lab if a >= 0.1 * max(amps) else "" for lab, a in zip(labs, amps, strict=True)]
        lengths.append(m)
    stream.send_columns(
        "window/vectors",
        indexes=[times],
        columns=rr.Arrows2D.columns(
            vectors=np.array(vec).reshape(-1, 2), colors=cols, labels=labels
        ).partition(lengths),
    )
    stream.log(
        "window/vectors", rr.Arrows2D.from_fields(radii=rr.Radius.ui_points(2.0)), static=True
    )


def _info(w) -> str:
    a, b = w["span"]
    span = f"t = {a:.2f} .. {b:.2f} s" if w["kind"] == "dwell" else f"centre t = {a:.2f} s"
    lines = [f"### {w['kind']} window {w['rpm']:.1f} rpm, {span}", ""]
    lines += [
        "| probe | order | amplitude [um 0-pk] | phase lag [deg] | flags |",
        "|---|---|---|---|---|",
    ]
    for (p, n), (amp, ph, fl) in sorted(w["rows"].items()):
        lines.append(f"| {p} | {n}X | {amp * UM_PER_M:.4g} | {ph:.1f} | {fl} |")
    return "\n".join(lines)


def _nearest(table: dict[float, Any], rpm: float, tol_rpm: float = 0.5) -> Any:
    """The entry of ``table`` whose speed key is within ``tol_rpm`` of ``rpm`` (else ``{}``)."""
    if not table:
        return {}
    keys = np.array(list(table))
    k = int(np.argmin(np.abs(keys - rpm)))
    return table[float(keys[k])] if abs(keys[k] - rpm) <= tol_rpm else {}
