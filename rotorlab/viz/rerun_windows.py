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


def _vector(row: tuple[float, float, str] | None) -> complex | None:
    if row is None or not np.isfinite(row[0]) or not np.isfinite(row[1]):
        return None
    return row[0] * np.exp(-1j * np.radians(row[1]))


def log_windows(
    rr: Any,
    *,
    rec: Any,
    measured: Any,
    track: Any,
    pair: tuple[str, str] | None,
    pulses: np.ndarray | None,
    stream: Any,
) -> dict[str, int]:
    """Log every window; returns counts (``dwell``, ``ramp`` windows, ``orbits``)."""
    from rotorlab.signal.orbit import to_yz

    wins = windows(track)
    spectra: dict[float, dict[str, Any]] = {}
    for name, rpm, sp in getattr(measured, "spectra", []) or []:
        spectra.setdefault(float(rpm), {})[name] = sp
    probes = sorted({p for w in wins for p, _ in w["rows"]})
    dirs = None if pair is None else [rec.probes[q].direction_deg for q in pair]
    counts = {"dwell": 0, "ramp": 0, "orbits": 0}
    for w in wins:
        counts[w["kind"]] += 1
        stream.set_time("time", duration=w["t"])
        if pair is not None:
            for n in (1, 2):
                pa, pb = _vector(w["rows"].get((pair[0], n))), _vector(w["rows"].get((pair[1], n)))
                if pa is None or pb is None:
                    stream.log(f"window/orbit/{n}X", rr.Clear(recursive=False))
                    continue
                y, z = to_yz(
                    np.array([pa]), np.array([pb]), direction1_deg=dirs[0], direction2_deg=dirs[1]
                )
                th = np.linspace(0.0, 2 * np.pi, 181)
                e = np.exp(1j * n * th)
                path = np.c_[(y[0] * e).real, -(z[0] * e).real] * UM_PER_M
                stream.log(
                    f"window/orbit/{n}X",
                    rr.LineStrips2D(
                        [path],
                        colors=ORDER_COLORS[n],
                        radii=rr.Radius.ui_points(2.0 if n == 1 else 1.5),
                        draw_order=10.0 + n,
                    ),
                )
                counts["orbits"] += 1
            _raw_orbit(rr, rec, pair, dirs, pulses, w, stream, to_yz)
        _spectrum(rr, spectra, w, stream)
        _vectors(rr, probes, w, stream)
        _info(rr, w, stream)
    return counts


def _raw_orbit(rr, rec, pair, dirs, pulses, w, stream, to_yz) -> None:
    """Raw y-z path of whole revolutions: the last ones of a dwell, the ones around a ramp
    window's centre (about their mean: the 0X offset is the static position)."""
    if pulses is None:
        return
    if w["kind"] == "dwell":
        pw = pulses[(pulses >= w["span"][0]) & (pulses <= w["span"][1])][-RAW_ORBIT_REVS - 1 :]
    else:
        k = int(np.searchsorted(pulses, w["t"]))
        lo = max(0, k - RAW_ORBIT_REVS // 2)
        pw = pulses[lo : lo + RAW_ORBIT_REVS + 1]
    if pw.size < RAW_ORBIT_REVS + 1:
        stream.log("window/orbit/raw", rr.Clear(recursive=False))
        return
    a, b = float(pw[0]), float(pw[-1])
    s1, s2 = rec.read(pair[0], t_start=a, t_stop=b), rec.read(pair[1], t_start=a, t_stop=b)
    if s1.samples.size != s2.samples.size or not s1.samples.size:
        stream.log("window/orbit/raw", rr.Clear(recursive=False))
        return
    y, z = to_yz(s1.samples, s2.samples, direction1_deg=dirs[0], direction2_deg=dirs[1])
    y, z = y - y.mean(), z - z.mean()
    stream.log(
        "window/orbit/raw",
        rr.LineStrips2D(
            [np.c_[y, -z] * UM_PER_M],
            colors=(150, 150, 150),
            radii=rr.Radius.ui_points(0.8),
            draw_order=5.0,
        ),
    )


def _spectrum(rr, spectra, w, stream) -> None:
    """Full spectrum of the probe pair (else one probe's) of a dwell; cleared on ramps,
    which have no spectrum."""
    sp = _nearest(spectra, w["rpm"]) if w["kind"] == "dwell" else {}
    if not sp:
        stream.log("window/spectrum", rr.Clear(recursive=False))
        return
    full = [v for name, v in sp.items() if "+" in name]
    fmax = SPECTRUM_MAX_ORDER * w["rpm"] / 60.0
    if full:
        f = np.concatenate([-full[0].freq_hz[:0:-1], full[0].freq_hz])
        a = np.concatenate([full[0].backward_m[:0:-1], full[0].forward_m])
    else:
        f, a = sp[sorted(sp)[0]]
    lim = np.abs(f) <= fmax
    stream.log(
        "window/spectrum", rr.BarChart(a[lim] * UM_PER_M, abscissa=f[lim], color=SPECTRUM_COLOR)
    )


def _vectors(rr, probes, w, stream) -> None:
    vec, cols, labels, amps = [], [], [], []
    for p in probes:
        for n in (1, 2):
            x = _vector(w["rows"].get((p, n)))
            if x is None:
                continue
            x = x * UM_PER_M
            vec.append((x.real, -x.imag))
            cols.append(ORDER_COLORS[n])
            labels.append(f"{p} {n}X {abs(x):.3g} um / {w['rows'][(p, n)][1]:.0f} deg")
            amps.append(abs(x))
    if not vec:
        stream.log("window/vectors", rr.Clear(recursive=False))
        return
    # labels only on vectors long enough to be told apart (all values: /window/info)
    big = np.array(amps) >= 0.1 * max(amps)
    labels = [lab if b else "" for lab, b in zip(labels, big, strict=True)]
    stream.log(
        "window/vectors",
        rr.Arrows2D(
            vectors=np.array(vec), colors=cols, labels=labels, radii=rr.Radius.ui_points(2.0)
        ),
    )


def _info(rr, w, stream) -> None:
    a, b = w["span"]
    span = f"t = {a:.2f} .. {b:.2f} s" if w["kind"] == "dwell" else f"centre t = {a:.2f} s"
    lines = [f"### {w['kind']} window {w['rpm']:.1f} rpm, {span}", ""]
    lines += [
        "| probe | order | amplitude [um 0-pk] | phase lag [deg] | flags |",
        "|---|---|---|---|---|",
    ]
    for (p, n), (amp, ph, fl) in sorted(w["rows"].items()):
        lines.append(f"| {p} | {n}X | {amp * UM_PER_M:.4g} | {ph:.1f} | {fl} |")
    stream.log("window/info", rr.TextDocument("\n".join(lines), media_type="text/markdown"))


def _nearest(table: dict[float, Any], rpm: float, tol_rpm: float = 0.5) -> Any:
    """The entry of ``table`` whose speed key is within ``tol_rpm`` of ``rpm`` (else ``{}``)."""
    if not table:
        return {}
    keys = np.array(list(table))
    k = int(np.argmin(np.abs(keys - rpm)))
    return table[float(keys[k])] if abs(keys[k] - rpm) <= tol_rpm else {}
