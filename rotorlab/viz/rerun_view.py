"""An interactive model-test comparison of a run-up as a Rerun recording (.rrd).

:func:`rerun_view` writes (``save=``) and/or shows (``spawn=True``) one Rerun recording
with the raw probe traces, keyphasor and speed, the 1X/2X filtered waveforms, per-window (dwell or ramp)
orbits, spectra and order vectors on the ``time`` timeline, and the measured-vs-predicted
amplitude/phase, unstable ranges, resonance speeds and Campbell diagram on speed axes,
laid out by a default blueprint. Entity paths and timelines: docs/rerun-view.md.

rerun is imported only inside :func:`rerun_view` (``import rotorlab.viz`` stays cheap).
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import time
import types
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.errors import RotorlabError

#: Default grid step of a model prediction computed here [rpm].
PREDICTION_STEP_RPM = 5.0


@dataclass
class _Inputs:
    rec: Any = None
    owns_rec: bool = False
    measured: Any = None  # MeasuredTrack from tracking the recording (orbits, spectra)
    meas_track: Any = None  # OrderTrack shown on the speed axes
    pulses: np.ndarray | None = None
    content: Any = None  # SpeedContent
    omitted: list[str] = field(default_factory=list)
    test_log: Any = None
    log_range: tuple[float, float] | None = None
    shown: list[str] = field(default_factory=list)
    progress: bool = False

    sources: list[str] = field(default_factory=list)
    #: stage name -> (wall [s], CPU of the calling thread [s]) of the logging stages
    times: dict[str, tuple[float, float]] = field(default_factory=dict)

    def say(self, stage: str) -> None:
        """One progress line on stderr (with ``progress=True``)."""
        if self.progress:
            print(f"rerun view: {stage}", file=sys.stderr, flush=True)

    @contextlib.contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Add the wall and calling-thread CPU time of the block to ``times[name]``."""
        t0, c0 = time.perf_counter(), time.thread_time()
        try:
            yield
        finally:
            w, c = self.times.get(name, (0.0, 0.0))
            self.times[name] = (w + time.perf_counter() - t0, c + time.thread_time() - c0)


def rerun_view(
    *,
    recording: Any = None,
    measured: Any = None,
    predicted: Any = None,
    correlation: Any = None,
    test_log: Any = None,
    model: Any = None,
    mapping: Any = None,
    save: str | os.PathLike | None = None,
    spawn: bool = False,
    progress: bool = False,
    application_id: str = "rotorlab",
    stage_times: dict[str, tuple[float, float]] | None = None,
) -> Path | None:
    """Write and/or show the Rerun view of a run-up (measured vs predicted).

    Parameters
    ----------
    recording
        Recording path or :class:`rotorlab.io.Recording`: raw traces, keyphasor, speed,
        filtered waveforms, orbits and spectra (the recording is tracked here).
    measured
        A :class:`~rotorlab.signal.measured.MeasuredTrack` or an
        :class:`~rotorlab.ordertrack.OrderTrack` (default: tracked from ``recording``).
    predicted
        Model :class:`~rotorlab.ordertrack.OrderTrack` (default: from ``correlation``, or
        computed from ``model``).
    correlation
        A ``CorrelationResult``: measured/predicted tracks, unstable ranges, resonances
        and Campbell are taken from it.
    test_log
        A ``TestLog`` or its path (resonances and ranges observed on the rig; no signals).
    model
        Model file path or model object: prediction computed on the measured speed range
        when neither ``predicted`` nor ``correlation`` is given.
    mapping
        Mapping (TOML path or dict) for a foreign recording layout.
    save
        Write the .rrd here (atomically).
    spawn
        Open the viewer shipped with rerun-sdk.
    progress
        Progress bar on stderr.
    application_id
        Rerun application id.
    stage_times
        If given, filled with ``stage -> (wall [s], CPU of the calling thread [s])`` of
        the logging stages: ``raw`` (reading and sending every sample), ``speed``,
        ``waveforms``, ``windows``, ``speed_plots``, ``finish`` (notes, flush: waiting for
        rerun's encoder thread to drain, footer). Not staged: reading the inputs,
        tracking, prediction, the blueprint and the final rename.

    Returns
    -------
    Path or None
        The written file, or None when only spawned.

    Raises
    ------
    RotorlabError
        Unreadable input, nothing to show, or an unwritable ``save`` path.
    """
    if save is None and not spawn:
        raise RotorlabError("nothing to do: give save=FILE.rrd and/or spawn=True")
    save_path = None if save is None else Path(save)
    if save_path is not None:
        check_writable(save_path)
    if spawn:
        from rotorlab.viz.rerun_spawn import viewer_display_problem

        problem = viewer_display_problem()
        if problem is not None:
            raise RotorlabError(
                f"cannot open the Rerun viewer (spawn): {problem}; write the .rrd without "
                "spawn (CLI: drop --spawn) and open it with `rerun FILE.rrd` where there "
                "is a display"
            )
    inp = _Inputs(progress=progress)
    try:
        _resolve(inp, recording, measured, predicted, correlation, test_log, model, mapping)
        return _write(inp, save_path, spawn, progress, application_id)
    finally:
        if stage_times is not None:
            stage_times.update(inp.times)
        if inp.owns_rec and inp.rec is not None:
            inp.rec.close()


def check_writable(path: Path) -> None:
    """Raise a RotorlabError unless a file can be created next to ``path``."""
    if path.is_dir():
        raise RotorlabError("is a directory; expected an output file name (.rrd)", path=path)
    parent = path.parent if str(path.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=parent)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise RotorlabError(
            f"cannot write the .rrd here: {exc.strerror or exc}", path=path
        ) from None


# ----------------------------------------------------------------------------- inputs


def _resolve(inp, recording, measured, predicted, correlation, test_log, model, mapping) -> None:
    from rotorlab.ordertrack import OrderTrack
    from rotorlab.viz.rerun_speed import SpeedContent

    c = SpeedContent()
    inp.content = c
    if recording is not None:
        _open_recording(inp, recording, mapping)
    if measured is not None and not isinstance(measured, OrderTrack):
        inp.measured = measured
        inp.meas_track = measured.to_ordertrack()
    elif isinstance(measured, OrderTrack):
        inp.meas_track = measured
    if inp.rec is not None and inp.measured is None:
        inp.say("tracking the recording (orders 0-2, spectra)")
        _track(inp)
        if inp.meas_track is None:
            inp.meas_track = inp.measured.to_ordertrack()
    if inp.rec is not None:
        _keyphasor(inp)
    if correlation is not None:
        if getattr(correlation, "measured", None) is not None:
            inp.meas_track = correlation.measured
        predicted = predicted if predicted is not None else correlation.predicted
        c.measured_ranges = [(r.lo_rpm, r.hi_rpm) for r in correlation.measured_ranges]
        c.predicted_ranges = [(r.lo_rpm, r.hi_rpm) for r in correlation.predicted_ranges]
        c.measured_resonances = [_res(r) for r in correlation.measured_resonances]
        c.predicted_resonances = [_res(r) for r in correlation.predicted_resonances]
        c.campbell = getattr(correlation, "campbell", None)
        if c.campbell is None:
            inp.omitted.append(
                "Campbell branches: the correlation result has no Campbell diagram "
                "(1X/2X lines and resonances are drawn)"
            )
        inp.sources.append("correlation result (tracks, ranges, resonances)")
    elif inp.measured is not None:
        c.measured_ranges = list(inp.measured.unstable_ranges_rpm)
        c.measured_resonances = [_res(r) for r in inp.measured.resonances]
    if test_log is not None:
        _test_log(inp, test_log)
    c.measured = inp.meas_track
    if inp.meas_track is not None:
        c.probes = sorted({str(p) for p in inp.meas_track.probe})
    c.predicted = predicted
    c.speed_range_rpm = _speed_range(c)
    if inp.log_range is not None:
        lo, hi = inp.log_range
        c.speed_range_rpm = (min(lo, c.speed_range_rpm[0]), max(hi, c.speed_range_rpm[1]))
    if predicted is None and model is not None:
        inp.say("predicting the model response, stability and Campbell")
        _predict(inp, model)
    elif predicted is None:
        inp.omitted.append("predicted curves: no model, prediction or correlation result given")
    if c.predicted is not None and c.probes:
        _match_probes(inp)
    if not c.probes and c.predicted is not None:
        c.probes = sorted({str(p) for p in c.predicted.probe})
    if inp.rec is None and not c.probes and not c.measured_resonances:
        raise RotorlabError("nothing to show: give a recording, a measured track or a test log")
    c.cursor = _cursor(inp.meas_track)


def _res(r: Any) -> tuple[float, str, int]:
    """(speed_rpm, probe, order) of a resonance of either rotorlab resonance type."""
    return (float(r.speed_rpm), str(getattr(r, "probe", "")), int(getattr(r, "order", 1)))


def _open_recording(inp, recording, mapping) -> None:
    from rotorlab.io import Recording, read_recording

    if isinstance(recording, Recording):
        inp.rec = recording
    else:
        inp.rec = read_recording(recording, mapping=mapping)
        inp.owns_rec = True
    inp.sources.append(f"recording {inp.rec.sources[0] if inp.rec.sources else '<memory>'}")


def _track(inp) -> None:
    from rotorlab.signal.track import TrackOptions, track

    inp.measured = track(inp.rec, orders=(0, 1, 2), options=TrackOptions(spectra=True))


def _keyphasor(inp) -> None:
    """The repaired keyphasor marks (the same cleaning as the tracker), or a stated omission."""
    from rotorlab.signal.keyphasor import clean_pulses

    rec = inp.rec
    if rec.has_tacho:
        inp.pulses, _ = clean_pulses(rec.tacho_times(), key="/tacho")
        return
    src = inp.measured.speed_source if inp.measured is not None else "none"
    inp.omitted.append(
        "1X/2X filtered waveforms and raw orbits: the recording has no keyphasor (/tacho), "
        f"so the shaft angle has no mark (speed source: {src}); measured phases are "
        "relative (flag tacholess)"
    )


def _test_log(inp, test_log) -> None:
    from rotorlab.correlate.testlog import load_test_log

    log = test_log if not isinstance(test_log, str | os.PathLike) else load_test_log(test_log)
    inp.test_log = log
    c = inp.content
    # observations carry a direction label, not a probe name: drawn in every probe's plots
    c.measured_resonances += [(float(r.speed_rpm), "", int(r.order)) for r in log.resonances]
    c.measured_ranges += [(r.lo_rpm, r.hi_rpm) for r in log.unstable_ranges]
    inp.sources.append(f"test log {log.path or log.name}")
    if log.speed_range_rpm is not None:
        inp.log_range = tuple(float(v) for v in log.speed_range_rpm)


def _speed_range(c) -> tuple[float, float]:
    vals = []
    for tr in (c.measured, c.predicted):
        if tr is not None and len(tr):
            v = tr.speed_rpm[np.isfinite(tr.speed_rpm)]
            vals += [v.min(), v.max()] if v.size else []
    for r in c.measured_resonances + c.predicted_resonances:
        vals.append(r[0])
    for lo, hi in c.measured_ranges + c.predicted_ranges:
        vals += [lo, hi]
    if not vals:
        return 0.0, 1000.0
    lo, hi = float(min(vals)), float(max(vals))
    pad = 0.03 * max(hi - lo, 1.0)
    return max(0.0, lo - pad), hi + pad


def _predict(inp, model) -> None:
    """Model order track, unstable ranges, resonances and Campbell on the measured range.

    Uses :func:`rotorlab.correlate.predict.predict` (probe matching by name or direction,
    resonances by the shared rule, refined peaks); a model whose probes match none of the
    measured ones is a stated omission, not an error.
    """
    from rotorlab.correlate.predict import CorrelationInputError, predict
    from rotorlab.model import load_model

    c = inp.content
    if isinstance(model, str | os.PathLike):
        inp.sources.append(f"model {model}")
        model = load_model(model)
    lo = max(
        PREDICTION_STEP_RPM,
        np.floor(c.speed_range_rpm[0] / PREDICTION_STEP_RPM) * PREDICTION_STEP_RPM,
    )
    hi = np.ceil(c.speed_range_rpm[1] / PREDICTION_STEP_RPM) * PREDICTION_STEP_RPM
    rpm = np.arange(lo, hi + 0.5 * PREDICTION_STEP_RPM, PREDICTION_STEP_RPM)
    like = inp.meas_track if inp.meas_track is not None else inp.test_log
    info = None
    if inp.rec is not None:
        info = {n: (p.direction_deg, p.axial_position_m) for n, p in inp.rec.probes.items()}
    try:
        pr = predict(model, like=like, speeds_rpm=rpm, probe_info=info, campbell=True)
    except CorrelationInputError as exc:
        inp.omitted.append(f"predicted curves: {exc}")
        return
    c.predicted = pr.track
    c.predicted_ranges = [(r.lo_rpm, r.hi_rpm) for r in pr.unstable_ranges]
    c.predicted_resonances = [_res(r) for r in pr.resonances]
    c.campbell = pr.campbell
    inp.sources.append(
        f"prediction: rotorlab.correlate.predict on {rpm[0]:g}:{rpm[-1]:g}:"
        f"{PREDICTION_STEP_RPM:g} rpm ({pr.method})"
    )
    inp.shown += [f"prediction note: {n}" for n in pr.notes]
    inp.omitted += [f"prediction: {w}" for w in pr.warnings]


def _match_probes(inp) -> None:
    c = inp.content
    have = set(c.probes)
    model_probes = {str(p) for p in c.predicted.probe}
    missing = sorted(have - model_probes)
    if not (have & model_probes):
        inp.omitted.append(
            f"predicted curves: the model's probes {sorted(model_probes)} do not match the "
            f"measured probes {sorted(have)}"
        )
        c.predicted = None
    elif missing:
        inp.omitted.append(f"predicted curves of {missing}: no probe of that name in the model")


def _cursor(track) -> list[tuple[float, float]]:
    if track is None or "t_start_s" not in track.extra:
        return []
    t0 = track.extra["t_start_s"].astype(float)
    t1 = track.extra["t_stop_s"].astype(float)
    seg = track.extra.get("segment", np.full(len(track), "dwell", dtype=object))
    t = np.where(seg == "dwell", t0, 0.5 * (t0 + t1))
    keys = sorted(
        {(float(a), float(s)) for a, s in zip(t, track.speed_rpm, strict=True) if np.isfinite(a)}
    )
    return keys


# ------------------------------------------------------------------------------ output


def _write(inp, save_path, spawn, progress, application_id) -> Path | None:
    import rerun as rr
    import rerun.blueprint as rrb

    from rotorlab.fileutil import atomic_path
    from rotorlab.viz import rerun_signals as sig
    from rotorlab.viz.rerun_blueprint import build_blueprint
    from rotorlab.viz.rerun_speed import frame_bounds, log_speed_plots
    from rotorlab.viz.rerun_windows import (
        log_windows,
        ramp_spectrum_spans,
        raw_orbit_spans,
        windows,
    )

    c = inp.content
    rec = inp.rec
    probes = list(rec.probes) if rec is not None else []
    pair = _pair(rec, probes)
    shared = rec is not None and sig.shared_clock(rec, probes)
    has_windows = inp.measured is not None
    bp = build_blueprint(
        rrb,
        probes=probes,
        shared_raw=shared,
        has_signals=rec is not None,
        has_windows=has_windows,
        has_campbell=c.campbell is not None
        or bool(c.measured_resonances or c.predicted_resonances),
        compare_probes=c.probes,
        plot_bounds=frame_bounds(),
    )
    stream = rr.RecordingStream(application_id, recording_id=str(uuid.uuid4()))

    def log_all() -> None:
        inp.say(f"writing {'the viewer stream' if save_path is None else save_path}")
        bar = _bar(progress, rec, probes)
        if rec is not None:
            wins = windows(inp.measured.to_ordertrack()) if has_windows else []
            spans = []
            if pair is not None:  # raw orbits, then the ramp windows' spectrum spans
                spans = raw_orbit_spans(wins, inp.pulses) + ramp_spectrum_spans(wins)[0]
            raw: dict[int, dict[str, list]] = {}
            with inp.stage("raw"):
                sig.log_raw(
                    rr,
                    rec,
                    probes,
                    stream=stream,
                    shared=shared,
                    tick=None if bar is None else bar.update,
                    capture=spans,
                    captured=raw,
                )
            with inp.stage("speed"):
                sig.log_speed(rr, inp.measured.speed, inp.pulses, stream=stream)
            if inp.pulses is not None:
                with inp.stage("waveforms"):
                    sig.log_waveforms(
                        rr,
                        inp.measured.to_ordertrack(),
                        inp.pulses,
                        probes,
                        stream=stream,
                        segments=inp.measured.segments,
                    )
                inp.shown.append("1X/2X waveforms A_n cos(n theta - phi_n) per tracked window")
            if has_windows:
                with inp.stage("windows"):
                    n = log_windows(
                        rr,
                        rec=rec,
                        measured=inp.measured,
                        wins=wins,
                        pair=pair,
                        raw=raw,
                        stream=stream,
                    )
                inp.shown.append(
                    f"{n['dwell']} dwell and {n['ramp']} ramp windows: filtered orbits "
                    f"({n['orbits']}), order vectors; raw orbits where the keyphasor gives "
                    "revolutions; full spectra (dwells: the tracker's; ramp windows: "
                    "the 2 s block of the ramp around the centre)"
                )
            if pair is None:
                inp.omitted.append(
                    "orbits and full spectra: no pair of probes at least 10 deg apart in the recording"
                )
        if bar is not None:
            bar.close()
        with inp.stage("speed_plots"):
            log_speed_plots(rr, c, stream=stream)

    def finish() -> None:
        stream.log("notes", rr.TextDocument(_notes(inp), media_type="text/markdown"), static=True)
        stream.flush()

    if save_path is None:
        stream.spawn(default_blueprint=bp)
        log_all()
        try:
            finish()
        except RuntimeError as exc:  # the SDK's gRPC client: the viewer did not come up
            raise RotorlabError(f"could not stream to the Rerun viewer: {exc}") from None
        return None
    with atomic_path(save_path) as tmp:
        stream.save(tmp, default_blueprint=bp)
        log_all()
        with inp.stage("finish"):
            finish()
            stream.disconnect()
    if spawn:
        from rotorlab.viz.rerun_spawn import spawn_file

        spawn_file(save_path)
    return save_path


def _pair(rec, probes) -> tuple[str, str] | None:
    if rec is None:
        return None
    for i, a in enumerate(probes):
        for b in probes[i + 1 :]:
            d = abs(rec.probes[a].direction_deg - rec.probes[b].direction_deg) % 180.0
            if 10.0 <= d <= 170.0:
                return a, b
    return None


def _bar(progress, rec, probes):
    if not progress or rec is None:
        return None
    from tqdm import tqdm

    total = sum(rec.probes[p].n_samples for p in probes) / 1e6
    return tqdm(total=total, unit="MS", desc="rerun: raw samples", file=sys.stderr, leave=False)


def _notes(inp) -> str:
    c = inp.content
    lines = ["## rotorlab run-up view", ""]
    lines += [f"- source: {s}" for s in inp.sources]
    lines += [
        "- displacements in um (0-pk for orders), phase lag in deg from the keyphasor mark "
        "to the positive peak; speed in rpm; time in s from the recording start",
        f"- measured unstable ranges [rpm]: {_fmt_ranges(c.measured_ranges)}",
        f"- predicted unstable ranges [rpm]: {_fmt_ranges(c.predicted_ranges)}",
        f"- measured resonances: {_fmt_res(c.measured_resonances)}",
        f"- predicted resonances (1X/2X): {_fmt_res(c.predicted_resonances)}",
    ]
    lines += [f"- shown: {s}" for s in inp.shown]
    if c.measured is not None:
        bad = ~np.isfinite(c.measured.amplitude_m) & np.isin(c.measured.order, (1, 2))
        if np.any(bad):
            lines.append(
                f"- {int(bad.sum())} measured 1X/2X rows have no amplitude (no_data): not drawn"
            )
    lines += ["", "### left out", ""]
    lines += [f"- {s}" for s in inp.omitted] or ["- nothing"]
    return "\n".join(lines)


def _fmt_ranges(r) -> str:
    return ", ".join(f"{a:.1f}-{b:.1f}" for a, b in r) if r else "none"


def _fmt_res(r) -> str:
    return ", ".join(f"{s:.1f} rpm {p} {n}X" for s, p, n in r) if r else "none"


class _CallableModule(types.ModuleType):
    """``rotorlab.viz.rerun_view`` is both this module and the function: importing the
    submodule rebinds the package attribute to the module, so the module forwards calls."""

    def __call__(self, **kwargs: Any) -> Path | None:
        return rerun_view(**kwargs)


sys.modules[__name__].__class__ = _CallableModule
