"""The Rerun view: read the .rrd back with rerun-sdk's own reader and check its content.

A stepped run-up (dwells at 600/900/1200 rpm joined by linear ramps, 4 kHz, keyphasor)
with known 1X/2X components is built in memory, so the filtered waveforms can be
checked against the true order components and the logged values against the order
track the view was made from.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

rr = pytest.importorskip("rerun")

FS = 4000.0
# (probe, direction) -> (offset, A1, phi1 [deg], A2, phi2 [deg]) in um
TRUE = {
    "disk_y": (5.0, 10.0, 40.0, 3.0, 200.0),
    "disk_z": (-2.0, 7.0, 130.0, 2.0, 310.0),
}
DIRS = {"disk_y": 0.0, "disk_z": 90.0}


def _runup(with_tacho: bool = True):
    from rotorlab.io import Recording

    knots_t = np.array([0.0, 3.0, 4.0, 7.0, 8.0, 11.0])
    knots_rpm = np.array([600.0, 600.0, 900.0, 900.0, 1200.0, 1200.0])
    t = np.arange(int(knots_t[-1] * FS)) / FS
    w = np.interp(t, knots_t, knots_rpm) * 2 * np.pi / 60
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) / FS)])
    pulses = np.interp(2 * np.pi * np.arange(int(theta[-1] / (2 * np.pi)) + 1), theta, t)
    rng = np.random.default_rng(1)
    probes = {}
    for p, (x0, a1, p1, a2, p2) in TRUE.items():
        x = (
            x0
            + a1 * np.cos(theta - np.radians(p1))
            + a2 * np.cos(2 * theta - np.radians(p2))
            + 0.05 * rng.standard_normal(t.size)
        )
        probes[p] = (x, FS, DIRS[p], 0.2)
    rec = Recording.from_arrays(
        probes,
        tacho_times_s=pulses if with_tacho else None,
        speed_rpm=None if with_tacho else (np.interp(t, knots_t, knots_rpm), FS),
        unit="um",
    )
    return rec, t, theta


def _predicted():
    """A model-side track: a 1X resonance-like curve and a flat 2X (values only checked)."""
    rpm = np.arange(500.0, 1301.0, 10.0)
    from rotorlab.ordertrack import OrderTrack

    rows = {"speed_rpm": [], "probe": [], "order": [], "amplitude": []}
    for p in TRUE:
        for n in (1, 2):
            x = (1e-5 / np.abs(1 - (rpm / 1000.0) ** 2 + 0.1j)) * (0.3 if n == 2 else 1.0)
            rows["speed_rpm"].append(rpm)
            rows["probe"].append(np.full(rpm.size, p, dtype=object))
            rows["order"].append(np.full(rpm.size, n))
            rows["amplitude"].append(x * np.exp(-1j * np.radians(30.0 * n)))
    return OrderTrack.from_complex(
        source="model",
        label="test model",
        **{k: np.concatenate(v) for k, v in rows.items()},
    )


def _read(path: Path) -> dict[str, list]:
    """Entity path -> list of record batches, from rerun's own RRD reader."""
    out: dict[str, list] = {}
    for chunk in rr.chunk.RrdReader(path).store().stream():
        out.setdefault(chunk.entity_path, []).append(chunk)
    return out


def _column(chunks, name: str, *, timeline: str | None = "time"):
    """(times [s] or None, flattened values) of component column ``name`` over ``chunks``."""
    ts, vs = [], []
    for ch in chunks:
        rb = ch.to_record_batch()
        if name not in rb.schema.names:
            continue
        col = rb.column(name)
        if timeline is not None:
            t = rb.column(timeline).cast("int64").to_numpy() / 1e9
            lens = np.array([len(v) if v is not None else 0 for v in col.to_pylist()])
            ts.append(np.repeat(t, lens))
        vs.append(np.asarray(col.flatten().to_numpy(zero_copy_only=False)))
    if not vs:
        return None, np.empty(0)
    t = np.concatenate(ts) if ts else None
    v = np.concatenate(vs)
    if t is not None:
        o = np.argsort(t, kind="stable")
        return t[o], v[o]
    return None, v


def _static(chunks, name: str) -> list:
    """Values of static component ``name`` over ``chunks`` (one list per chunk row)."""
    rb = [c.to_record_batch() for c in chunks if c.is_static]
    return [v for b in rb if name in b.schema.names for v in b.column(name).to_pylist()]


def _raw(data, probe: str):
    """(times [s], values [um]) of ``probe``'s raw trace: series ``<probe> raw [um]`` of the
    shared entity ``/signals`` (one row per sample instant, one scalar per probe, in the
    order of the static SeriesLines names), else the entity ``/signals/<probe>``."""
    name = f"{probe} raw [um]"
    names = _static(data.get("/signals", []), "SeriesLines:names")
    if names and name in names[0]:
        k, m = names[0].index(name), len(names[0])
        t, v = _column(data["/signals"], "Scalars:scalars")
        assert v.size == t.size and v.size % m == 0
        return t[k::m], v[k::m]
    assert _static(data[f"/signals/{probe}"], "SeriesLines:names") == [[name]]
    return _column(data[f"/signals/{probe}"], "Scalars:scalars")


def _filtered(data, probe: str, n: int):
    """(times [s], values [um]) of ``probe``'s nX waveform: series ``<probe> <n>X filtered
    [um]`` of the shared entity ``/signals/filtered``, else the entity
    ``/signals/<probe>/<n>X``."""
    name = f"{probe} {n}X filtered [um]"
    names = _static(data.get("/signals/filtered", []), "SeriesLines:names")
    if names and name in names[0]:
        k, m = names[0].index(name), len(names[0])
        t, v = _column(data["/signals/filtered"], "Scalars:scalars")
        assert v.size == t.size and v.size % m == 0
        return t[k::m], v[k::m]
    assert _static(data[f"/signals/{probe}/{n}X"], "SeriesLines:names") == [[name]]
    return _column(data[f"/signals/{probe}/{n}X"], "Scalars:scalars")


@pytest.fixture(scope="module")
def view(tmp_path_factory):
    from rotorlab.signal.track import TrackOptions, track
    from rotorlab.viz import rerun_view

    rec, t, theta = _runup()
    measured = track(rec, orders=(0, 1, 2), options=TrackOptions(spectra=True))
    out = tmp_path_factory.mktemp("rrd") / "view.rrd"
    path = rerun_view(recording=rec, measured=measured, predicted=_predicted(), save=out)
    return {
        "path": path,
        "rec": rec,
        "t": t,
        "theta": theta,
        "measured": measured,
        "data": _read(path),
    }


def test_entities_timelines_and_blueprint(view):
    data = view["data"]
    reader = rr.chunk.RrdReader(view["path"])
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    # the probes share one clock: their raw traces are the two series of /signals
    assert _static(data["/signals"], "SeriesLines:names") == [[f"{p} raw [um]" for p in TRUE]]
    assert not any(f"/signals/{p}" in data for p in TRUE)
    # the waveforms share one time grid: the four series of /signals/filtered
    want = [f"{p} {n}X filtered [um]" for p in TRUE for n in (1, 2)]
    assert _static(data["/signals/filtered"], "SeriesLines:names") == [want]
    assert not any(f"/signals/{p}/{n}X" in data for p in TRUE for n in (1, 2))
    for e in ("/signals", "/signals/filtered"):
        assert any("time" in c.timeline_names for c in data[e]), e
    for p in TRUE:
        for kind in ("amplitude", "phase"):
            assert f"/compare/{p}/{kind}/measured/1X/dwell" in data
            assert f"/compare/{p}/{kind}/predicted/2X" in data
            assert any("time" in c.timeline_names for c in data[f"/compare/{p}/{kind}/cursor"])
    for e in ("/speed/rpm", "/speed/keyphasor", "/window/orbit/1X", "/window/orbit/raw"):
        assert any("time" in c.timeline_names for c in data[e]), e
    for e in ("/window/spectrum", "/window/vectors", "/window/info", "/notes"):
        assert e in data, e


def test_raw_traces_are_every_sample(view):
    """All samples of each probe, in um, at their sample times (ns rounding)."""
    rec = view["rec"]
    for p in TRUE:
        t, v = _raw(view["data"], p)
        x = rec.read(p).samples * 1e6
        assert v.size == rec.probes[p].n_samples
        np.testing.assert_allclose(v, x, rtol=1e-12, atol=0.0)
        np.testing.assert_allclose(t, view["t"], rtol=0.0, atol=1e-9)
    # the series are drawn with min/max aggregation
    pol = _static(view["data"]["/signals"], "SeriesLines:aggregation_policy")
    assert [5] in pol  # rerun.components.AggregationPolicy.MinMax


def test_raw_traces_of_probes_on_different_clocks(tmp_path):
    """Probes with different sample rates cannot share rows: each is its own entity
    ``/signals/<probe>`` with every sample at its own times, and its trace view shows it."""
    from rotorlab.io import Recording
    from rotorlab.viz import rerun_view

    rng = np.random.default_rng(3)
    y, z = rng.standard_normal(4000), rng.standard_normal(3000)
    rec = Recording.from_arrays(
        {"disk_y": (y, 4000.0, 0.0, 0.2), "disk_z": (z, 3000.0, 90.0, 0.2)},
        speed_rpm=(np.full(4000, 600.0), 4000.0),
        unit="um",
    )
    data = _read(rerun_view(recording=rec, save=tmp_path / "v.rrd"))
    assert "/signals" not in data
    for p, x, fs in (("disk_y", y, 4000.0), ("disk_z", z, 3000.0)):
        t, v = _raw(data, p)
        np.testing.assert_allclose(v, x, rtol=1e-12, atol=0.0)
        np.testing.assert_allclose(t, np.arange(x.size) / fs, rtol=0.0, atol=1e-9)


def test_keyphasor_marks(view):
    t, _ = _column(view["data"]["/speed/keyphasor"], "Scalars:scalars")
    np.testing.assert_allclose(t, view["rec"].tacho_times(), atol=1e-9)


def test_filtered_waveforms_match_order_track_and_true_components(view):
    """At each keyphasor mark inside a tracked dwell the 1X/2X value is A cos(phi) of that
    dwell's row (exact), and everywhere it follows the true order component of the synthetic
    signal within an angle error of 0.015 rad, i.e. |error| < 0.015 n A (dwells: 2e-4 A; the
    margin is for the ramps, where the PCHIP angle through the marks rounds the kinks of the
    synthetic speed profile: 0.011 rad measured at the 600 -> 900 rpm ramp start)."""
    tr = view["measured"].to_ordertrack()
    seg = tr.extra["segment"]
    pulses = view["rec"].tacho_times()
    for p, (_, a1, p1, a2, p2) in TRUE.items():
        for n, a, ph in ((1, a1, p1), (2, a2, p2)):
            t, v = _filtered(view["data"], p, n)
            ok = np.isfinite(v)
            rows = np.flatnonzero((tr.probe == p) & (tr.order == n) & (seg == "dwell"))
            assert rows.size == 3
            for i in rows:
                t0, t1 = tr.extra["t_start_s"][i], tr.extra["t_stop_s"][i]
                marks = pulses[(pulses > t0 + 1e-6) & (pulses < t1 - 1e-6)]
                k = np.searchsorted(t[ok], marks)
                np.testing.assert_allclose(t[ok][k], marks, atol=1e-9)
                want = tr.amplitude_m[i] * np.cos(np.radians(tr.phase_deg[i])) * 1e6
                np.testing.assert_allclose(v[ok][k], want, rtol=1e-9)
            true = a * np.cos(n * np.interp(t[ok], view["t"], view["theta"]) - np.radians(ph))
            assert np.max(np.abs(v[ok] - true)) < 0.015 * n * a
            # revolutions covered: the whole tracked span except the tiny gaps between windows
            assert ok.sum() > 0.9 * 64 * (pulses.size - 1)


def test_filtered_waveforms_on_different_grids_are_separate_entities(view, tmp_path):
    """One order missing in one window of one probe gives that series another time grid:
    then every waveform is its own entity ``/signals/<probe>/<n>X``, with the same values
    as the shared entity gives where the window is present (exact: same formula)."""
    from rotorlab.viz.rerun_signals import log_waveforms

    tr = view["measured"].to_ordertrack()
    seg = tr.extra["segment"]
    first = np.flatnonzero((tr.probe == "disk_z") & (tr.order == 2) & (seg == "dwell"))[0]
    part = tr.take(np.arange(len(tr)) != first)
    path = tmp_path / "w.rrd"
    stream = rr.RecordingStream("rotorlab-test", recording_id="w")
    stream.save(path)
    pulses = view["rec"].tacho_times()
    counts = log_waveforms(
        rr, part, pulses, list(TRUE), stream=stream, segments=view["measured"].segments
    )
    stream.flush()
    stream.disconnect()
    data = _read(path)
    assert "/signals/filtered" not in data
    t0, t1 = tr.extra["t_start_s"][first], tr.extra["t_stop_s"][first]
    for p in TRUE:
        for n in (1, 2):
            t, v = _filtered(data, p, n)  # asserts the entity /signals/<p>/<n>X
            tw, vw = _filtered(view["data"], p, n)
            assert counts[f"{p}/{n}X"] == np.isfinite(v).sum()
            if (p, n) != ("disk_z", 2):
                # two points at one time (a window boundary) may come back in either order
                o, ow = np.lexsort((v, t)), np.lexsort((vw, tw))
                np.testing.assert_array_equal(t[o], tw[ow])
                np.testing.assert_array_equal(v[o], vw[ow])
                continue
            inside = (tw > t0 + 1e-6) & (tw < t1 - 1e-6)
            assert inside.sum() > 64 and not np.any((t > t0 + 1e-6) & (t < t1 - 1e-6))
            # elsewhere the same values, compared at the times that occur once in both
            once = np.unique(np.r_[t, tw], return_counts=True)
            single = once[0][once[1] == 2]
            keep = np.isin(t, single) & np.isfinite(v)
            assert keep.sum() > 0.8 * t.size
            k = np.searchsorted(tw, t[keep])
            np.testing.assert_array_equal(tw[k], t[keep])
            np.testing.assert_array_equal(v[keep], vw[k])


def test_speed_axis_values_are_the_tracks(view):
    """Measured points and predicted curves carry the exact order-track values; the drawn
    y position is log10(amplitude in um) mapped into the plot frame."""
    from rotorlab.viz.rerun_speed import HEIGHT, amplitude_range

    tr = view["measured"].to_ordertrack()
    pred = _predicted()
    data = view["data"]
    for p in TRUE:
        for n in (1, 2):
            ent = data[f"/compare/{p}/amplitude/measured/{n}X/dwell"]
            _, amp = _column(ent, "amplitude_m", timeline=None)
            _, rpm = _column(ent, "speed_rpm", timeline=None)
            m = (tr.probe == p) & (tr.order == n) & (tr.extra["segment"] == "dwell")
            m &= np.array([f == "" for f in tr.flags])
            np.testing.assert_allclose(np.sort(amp), np.sort(tr.amplitude_m[m]), rtol=1e-12)
            np.testing.assert_allclose(np.sort(rpm), np.sort(tr.speed_rpm[m]), rtol=1e-12)
            _, pos = _column(ent, "Points2D:positions", timeline=None)
            y = np.stack(pos)[:, 1]
            y0, y1 = amplitude_range(_Content(tr, pred))
            np.testing.assert_allclose(
                y, -(np.log10(amp * 1e6) - y0) / (y1 - y0) * HEIGHT, rtol=1e-5
            )
            pe = data[f"/compare/{p}/phase/predicted/{n}X"]
            _, ph = _column(pe, "phase_deg", timeline=None)
            sel = (pred.probe == p) & (pred.order == n)
            np.testing.assert_allclose(ph, pred.phase_deg[sel], rtol=1e-12)
    # the true amplitudes are what was measured (1X within 1 %)
    for p, (_, a1, p1, _, _) in TRUE.items():
        m = (tr.probe == p) & (tr.order == 1) & (tr.extra["segment"] == "dwell")
        np.testing.assert_allclose(tr.amplitude_m[m] * 1e6, a1, rtol=0.01)
        np.testing.assert_allclose(tr.phase_deg[m], p1, atol=1.0)


class _Content:
    def __init__(self, measured, predicted):
        self.measured, self.predicted = measured, predicted


def test_orbit_and_vectors_per_window(view):
    """One orbit/vector set per tracked window (3 dwells + the ramp windows), logged at the
    window's time; the 1X orbit is y = Re(Y e^{j theta}), z = Re(Z e^{j theta}) drawn as
    (y, -z) in um with Y, Z the window's probe vectors (probes at 0 and 90 deg): its first
    point is (A_y cos phi_y, -A_z cos phi_z) of the rows, its extent the true amplitudes."""
    tr = view["measured"].to_ordertrack()
    seg = tr.extra["segment"]
    data = view["data"]
    want_t = np.unique(tr.extra["t_start_s"][(seg == "dwell") | (seg == "ramp")])
    t, _ = _column(data["/window/vectors"], "Arrows2D:vectors")
    np.testing.assert_allclose(np.unique(t), want_t, atol=1e-9)
    t, pts = _column(data["/window/orbit/1X"], "LineStrips2D:strips")
    np.testing.assert_allclose(np.unique(t), want_t, atol=1e-9)
    for ti, strip in zip(t, pts, strict=True):
        xy = np.stack(strip)
        row = {}
        for p in TRUE:
            i = np.flatnonzero(
                (tr.probe == p) & (tr.order == 1) & (np.abs(tr.extra["t_start_s"] - ti) < 1e-9)
            )[0]
            row[p] = tr.amplitude_m[i] * np.cos(np.radians(tr.phase_deg[i])) * 1e6
        np.testing.assert_allclose(xy[0], [row["disk_y"], -row["disk_z"]], rtol=1e-5, atol=1e-6)
        assert np.max(np.abs(xy[:, 0])) == pytest.approx(TRUE["disk_y"][1], rel=0.01)
        assert np.max(np.abs(xy[:, 1])) == pytest.approx(TRUE["disk_z"][1], rel=0.01)
    # raw orbit of the first dwell: its last 4 whole revolutions of samples, about the mean
    rec, pulses = view["rec"], view["rec"].tacho_times()
    i = np.flatnonzero(seg == "dwell")[0]
    pw = pulses[(pulses >= tr.extra["t_start_s"][i]) & (pulses <= tr.extra["t_stop_s"][i])][-5:]
    y = rec.read("disk_y", t_start=pw[0], t_stop=pw[-1]).samples * 1e6
    z = rec.read("disk_z", t_start=pw[0], t_stop=pw[-1]).samples * 1e6
    t, raw = _column(data["/window/orbit/raw"], "LineStrips2D:strips")
    first = np.stack(raw[np.flatnonzero(np.abs(t - tr.extra["t_start_s"][i]) < 1e-9)[0]])
    np.testing.assert_allclose(first, np.c_[y - y.mean(), -(z - z.mean())], rtol=1e-5, atol=1e-5)
    # full spectra at every window (dwells: the tracker's; ramps: 2 s around the centre);
    # at +f1 the forward, at -f1 the backward 1X circle radius (flattop: 1 % on a dwell)
    spec = {}
    for c in data["/window/spectrum"]:
        rb = c.to_record_batch()
        if "BarChart:values" not in rb.schema.names or "time" not in rb.schema.names:
            continue
        ts = rb.column("time").cast("int64").to_numpy() / 1e9
        for k in np.flatnonzero(rb.column("BarChart:values").is_valid()):
            v = rb.column("BarChart:values")[k].as_py()[0]
            f = rb.column("BarChart:abscissa")[k].as_py()[0]
            spec[round(ts[k], 6)] = (np.asarray(v["buffer"], float), np.asarray(f["buffer"], float))
    np.testing.assert_allclose(sorted(spec), want_t, atol=1e-6)
    y1 = TRUE["disk_y"][1] * np.exp(-1j * np.radians(TRUE["disk_y"][2]))
    z1 = TRUE["disk_z"][1] * np.exp(-1j * np.radians(TRUE["disk_z"][2]))
    fwd, bwd = abs(y1 + 1j * z1) / 2, abs(np.conj(y1) + 1j * np.conj(z1)) / 2
    i = np.flatnonzero(seg == "dwell")[0]
    v, f = spec[round(tr.extra["t_start_s"][i], 6)]
    f1 = tr.speed_rpm[i] / 60.0
    assert v[np.abs(f - f1) < 1.0].max() == pytest.approx(fwd, rel=0.01)
    assert v[np.abs(f + f1) < 1.0].max() == pytest.approx(bwd, rel=0.01)


def test_rrd_verify(view):
    exe = shutil.which("rerun")
    cmd = [exe] if exe else [sys.executable, "-m", "rerun"]
    out = subprocess.run(
        [*cmd, "rrd", "verify", str(view["path"])], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stdout + out.stderr


def _notes(path: Path) -> str:
    _, v = _column(_read(path)["/notes"], "TextDocument:text", timeline=None)
    return str(v[0])


def test_no_keyphasor_is_stated(tmp_path):
    from rotorlab.viz import rerun_view

    rec, _, _ = _runup(with_tacho=False)
    path = rerun_view(recording=rec, predicted=_predicted(), save=tmp_path / "v.rrd")
    notes = _notes(path)
    assert "no keyphasor" in notes and "left out" in notes
    data = _read(path)
    assert "/signals/filtered" not in data and "/signals/disk_y/1X" not in data


def test_model_probes_not_matching_are_stated(tmp_path):
    from rotorlab.ordertrack import OrderTrack
    from rotorlab.viz import rerun_view

    rec, _, _ = _runup()
    pred = _predicted()
    other = OrderTrack(
        source="model",
        label="x",
        speed_rpm=pred.speed_rpm,
        probe=np.array(["shaft_" + str(p) for p in pred.probe], dtype=object),
        order=pred.order,
        amplitude_m=pred.amplitude_m,
        phase_deg=pred.phase_deg,
        flags=pred.flags,
    )
    path = rerun_view(recording=rec, predicted=other, save=tmp_path / "v.rrd")
    assert "do not match the measured probes" in _notes(path)
    assert not any("/predicted/" in e for e in _read(path))


def test_unwritable_output(tmp_path):
    from rotorlab.errors import RotorlabError
    from rotorlab.viz import rerun_view

    blocker = tmp_path / "file"
    blocker.write_text("x")
    rec, _, _ = _runup()
    with pytest.raises(RotorlabError, match="cannot write"):
        rerun_view(recording=rec, save=blocker / "v.rrd")
    assert blocker.read_text() == "x"


def test_cli_errors_are_messages(tmp_path, capsys):
    from rotorlab.cli import main

    blocker = tmp_path / "file"
    blocker.write_text("x")
    sample = Path(__file__).resolve().parents[2] / "recordings" / "sample_runup.mcap"
    assert main(["view", "--recording", str(sample), "--save", str(blocker / "v.rrd")]) == 2
    err = capsys.readouterr().err
    assert "cannot write" in err and "Traceback" not in err
    assert main(["view", "--recording", str(tmp_path / "missing.mcap"), "--save", "x.rrd"]) == 2
    assert "no such file" in capsys.readouterr().err


def test_import_viz_does_not_import_rerun():
    code = "import rotorlab.viz, sys; print('rerun' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.slow
def test_test_log_with_model(tmp_path):
    """Test log + model, no recording: the observed ranges/resonances and the model's
    unstable ranges are in the view; the model side equals rotorlab.solve.stability run
    independently on the same grid (edges root-refined, 0.05 rpm tolerance)."""
    from rotorlab.model import load_model
    from rotorlab.solve import stability
    from rotorlab.units import rpm_to_rad_s
    from rotorlab.viz import rerun_view

    root = Path(__file__).resolve().parents[2]
    model = root / "analysis" / "models" / "laval2dof_aniso.toml"
    log = root / "analysis" / "testlogs" / "thesis_aniso.toml"
    path = rerun_view(test_log=log, model=model, save=tmp_path / "log.rrd")
    data = _read(path)
    _, lo = _column(data["/compare/disk_y/amplitude/unstable/measured"], "lo_rpm", timeline=None)
    _, hi = _column(data["/compare/disk_y/amplitude/unstable/measured"], "hi_rpm", timeline=None)
    np.testing.assert_allclose(np.c_[lo, hi], [[615, 695], [760, 820], [870, 990]])
    _, res = _column(data["/compare/campbell/resonance/measured"], "speed_rpm", timeline=None)
    assert res.size == 2  # the two 2X bands of the log
    _, plo = _column(data["/compare/disk_z/phase/unstable/predicted"], "lo_rpm", timeline=None)
    _, phi = _column(data["/compare/disk_z/phase/unstable/predicted"], "hi_rpm", timeline=None)
    notes = _notes(path)
    grid = notes.split("correlate.predict on ")[1].split(" rpm")[0]
    a, b, step = (float(v) for v in grid.split(":"))
    st = stability(load_model(model), rpm_to_rad_s(np.arange(a, b + step / 2, step)))
    np.testing.assert_allclose(np.c_[plo, phi], np.array(st.unstable_ranges_rpm), atol=0.1)
    assert "/signals" not in data and "/signals/disk_y" not in data


def test_correlation_result_is_the_source(tmp_path):
    """Given a CorrelationResult, the view takes its tracks, ranges and resonances: the
    ranges/resonances logged are exactly the result's (not recomputed)."""
    from rotorlab.correlate.result import CorrelationResult
    from rotorlab.features import Resonance, UnstableRange
    from rotorlab.signal.track import track
    from rotorlab.viz import rerun_view

    rec, _, _ = _runup()
    meas = track(rec).to_ordertrack()
    res = CorrelationResult(
        measured_kind="recording",
        inputs={},
        measured=meas,
        predicted=_predicted(),
        measured_resonances=[Resonance("measured", "disk_y", 0.0, 1, 912.5)],
        predicted_resonances=[Resonance("model", "disk_z", 90.0, 2, 1001.25)],
        resonance_pairs=[],
        measured_ranges=[UnstableRange("measured", 700.0, 760.0)],
        predicted_ranges=[UnstableRange("model", 690.5, 771.25)],
        range_pairs=[],
        curve_metrics=[],
        unbalance_fit=[],
        speed_scale=None,
        rules=[],
        update=None,
        campbell=None,
        warnings=[],
        notes=[],
        options={},
    )
    path = rerun_view(correlation=res, recording=rec, save=tmp_path / "c.rrd")
    data = _read(path)
    get = lambda e, c: _column(data[e], c, timeline=None)[1]  # noqa: E731
    np.testing.assert_array_equal(
        get("/compare/disk_y/amplitude/unstable/measured", "lo_rpm"), [700.0]
    )
    np.testing.assert_array_equal(
        get("/compare/disk_z/phase/unstable/predicted", "hi_rpm"), [771.25]
    )
    np.testing.assert_array_equal(
        get("/compare/disk_y/amplitude/resonance/measured", "speed_rpm"), [912.5]
    )
    assert "/compare/disk_y/amplitude/resonance/predicted" not in data  # a disk_z resonance
    np.testing.assert_array_equal(
        get("/compare/disk_z/amplitude/resonance/predicted", "order"), [2.0]
    )
    np.testing.assert_array_equal(
        get("/compare/campbell/resonance/predicted", "frequency_hz"), [2 * 1001.25 / 60]
    )
    assert "correlation result" in _notes(path)


@pytest.mark.slow
def test_viewer_renders_the_view_headless(view, tmp_path):
    """The real viewer (headless, Mesa lavapipe Vulkan) loads the file with the default
    blueprint, every view reports no visualizer error, and the screenshot is not blank."""
    import glob

    if not glob.glob("/usr/share/vulkan/icd.d/lvp_icd.*.json"):
        pytest.skip("no lavapipe Vulkan driver (Debian: apt-get install mesa-vulkan-drivers)")
    pil = pytest.importorskip("PIL.Image")
    script = Path(__file__).resolve().parents[2] / "analysis" / "screenshot_rerun.py"
    png = tmp_path / "view.png"
    out = subprocess.run(
        [sys.executable, str(script), str(view["path"]), str(png), "--size", "1280x720"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    views = [ln for ln in out.stdout.splitlines() if ln.startswith("View(")]
    assert (
        len(views) >= 12
    )  # 2 probes + speed + orbit/vectors/spectrum + 4 plots + Campbell + notes
    assert all("reports=[]" in ln for ln in views), views
    # a component of an unexpected arrow type is not drawn and only warned about in the log
    log = out.stdout + out.stderr
    assert "none of the expected physical arrow types" not in log, log[-3000:]
    assert "re_viewer_context" not in log and "re_view_" not in log, log[-3000:]
    img = np.asarray(pil.open(png).convert("L"), float)
    assert img.std() > 10.0  # plots drawn, not an empty window
