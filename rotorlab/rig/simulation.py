"""``rotorlab.rig.simulate`` (module ``rotorlab.rig.simulation``): a rotor model run through a speed schedule into a Recording.

The model is integrated in the fixed frame (:mod:`rotorlab.rig.integrate`) along the
schedule's speed profile (:mod:`rotorlab.rig.schedule`), with the optional stopper
(:mod:`rotorlab.rig.stopper`); the probes are read through the measurement chain of
:mod:`rotorlab.rig.sensors`; the logger keeps only its recording windows (one segment
per dwell, logged ramp or coast-down) and the keyphasor pulses inside them.
Everything that shaped the data (schedule, imperfections, stopper, integration step and
scheme, seed, and a caller-supplied ``truth`` record) goes to the metadata under
``extra["rig"]``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.rig.schedule import UNITS_OUT, Schedule, load_schedule
from rotorlab.rig.sensors import (
    BandwidthFilter,
    KeyphasorModel,
    SensorModel,
    finish_samples,
    keyphasor_pulses,
    runout_signal,
)
from rotorlab.rig.stopper import Stopper, static_centre, stopper_dofs

#: default absolute start of a simulated run: 2026-01-15T10:00:00Z [ns]
START_NS = 1_768_471_200_000_000_000


@dataclass
class SimulationInfo:
    """How a run was integrated (also stored in the metadata)."""

    step_s: float
    substeps: int
    scheme: str
    n_steps: int
    contact_steps: int
    simulated_s: float
    elapsed_s: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return dict(self.__dict__)


def _system(model: Any):
    from rotorlab.model.system import PeriodicSystem

    if isinstance(model, str | Path):
        from rotorlab.model import load_model

        model = load_model(model)
    if isinstance(model, PeriodicSystem):
        if model.frame != "fixed":
            raise ValueError("the rig needs a fixed-frame system (assemble(frame='fixed'))")
        return model, None
    return model.assemble("fixed"), model


def default_substeps(
    schedule: Schedule, system, stopper_m0inv: float | None, stiffness: float | None
) -> int:
    """Integration steps per sample: ``h * 2 W_max <= 0.3`` (2X at the top speed) and,
    with a stopper, ``h sqrt(k_c / m) <= 0.5``."""
    prof = schedule.profile()
    fs = schedule.sample_rate_hz
    need = 2.0 * max(prof.max_speed_rad_s, 1e-9) / 0.3
    if stopper_m0inv is not None:
        need = max(need, math.sqrt(stiffness * stopper_m0inv) / 0.5)
    return max(1, math.ceil(need / fs))


def simulate(
    model: Any,
    schedule: Schedule | str | Path,
    *,
    seed: int = 0,
    out: str | Path | None = None,
    sensors: SensorModel | None = None,
    keyphasor: KeyphasorModel | None = None,
    stopper: Stopper | bool | None = None,
    loads: tuple[str, ...] = ("unbalance", "gravity"),
    substeps: int | None = None,
    scheme: str | None = None,
    x0: np.ndarray | None = None,
    truth: Mapping[str, Any] | None = None,
    start_ns: int = START_NS,
    logger: str | None = None,
    gravity_direction_deg: float | None = None,
    progress: Callable[[float], None] | None = None,
    write_options: Mapping[str, Any] | None = None,
):
    """Simulate a rig run of ``model`` through ``schedule``.

    Parameters
    ----------
    model
        A model file path, a rotor (``LavalRotor``/``Rotor``: assembled in the fixed
        frame) or a fixed-frame :class:`~rotorlab.model.system.PeriodicSystem`.
    schedule
        A :class:`Schedule` or a schedule file (TOML, docs/rig.md).
    seed
        Seed of the random generator (noise, jitter, dropouts): same seed, same samples.
    out
        Optional output path: ``*.mcap`` (MCAP profile v1) or a folder (one .mat file
        per dwell); written atomically.
    sensors, keyphasor
        Override the schedule's imperfections (``SensorModel()`` = ideal probes).
    stopper
        Override the schedule's stopper (``False``: none).
    loads
        Loads of the model to apply.
    substeps
        Integration steps per logger sample (default: schedule's, else :func:`default_substeps`).
    scheme
        ``"auto"``, ``"magnus4"`` or ``"cf4"`` (default: schedule's).
    x0
        Initial state ``[q, q']`` (default: static equilibrium at t = 0, at rest).
    truth
        Free record of the rig truth (parameters that differ from the nominal model),
        stored in the metadata.
    start_ns
        Absolute time of t = 0 [ns].
    gravity_direction_deg
        Gravity direction for the metadata when ``model`` is a system (a rotor states its own).
    logger
        Override the schedule's logger mode (``"windows"`` or ``"continuous"``).
    progress
        Called with the fraction done (0..1) as the integration proceeds.
    write_options
        Passed to the writer when ``out`` is given.

    Returns
    -------
    Recording
        In memory (also written to ``out`` when given); ``recording.simulation`` holds
        the :class:`SimulationInfo`.
    """
    from rotorlab.io.backend import NS_PER_S, ArrayBackend, ProbeInfo, RecordingMetadata
    from rotorlab.io.backend import SampleRun as Segment
    from rotorlab.io.recording import Recording
    from rotorlab.rig.integrate import Chunk, Contact, LinearRig, choose_scheme, integrate

    t_wall = time.perf_counter()
    if not isinstance(schedule, Schedule):
        schedule = load_schedule(schedule)
    system, rotor = _system(model)
    sensors = schedule.sensors if sensors is None else sensors
    keyphasor = schedule.keyphasor if keyphasor is None else keyphasor
    if stopper is None:
        stopper = schedule.stopper
    elif stopper is False:
        stopper = None
    scheme = scheme or schedule.scheme
    prof = schedule.profile()
    rig = LinearRig(system, prof, loads=loads)
    n = system.ndof
    contact = None
    m_inv = None
    if stopper is not None:
        dofs = stopper_dofs(system, stopper.position_m)
        centre = stopper.centre_m or static_centre(system, dofs)
        stopper = replace(stopper, centre_m=(float(centre[0]), float(centre[1])))
        contact = Contact(
            dofs,
            stopper.centre_m,
            stopper.clearance_m,
            stopper.stiffness_N_per_m,
            friction=stopper.friction,
            shaft_radius=stopper.shaft_radius_m,
            rotation_sign=system.rotation_sign,
        )
        m_inv = float(rig.m0_inv[dofs[0], dofs[0]])
    fs = float(schedule.sample_rate_hz)
    m = (
        substeps
        or schedule.substeps
        or default_substeps(
            schedule, system, m_inv, None if stopper is None else stopper.stiffness_N_per_m
        )
    )
    h = 1.0 / (fs * m)
    n_steps = int(math.ceil(prof.t_end / h - 1e-9)) + 1
    # logger sample indices of every logged span
    wins = []
    for a, b in prof.logged_spans(logger or schedule.logger):
        j0 = int(math.ceil(a * fs - 1e-9))
        j1 = int(math.ceil(b * fs - 1e-9))
        if j1 > j0:
            wins.append((a, j0, j1))
    if not wins:
        raise ValueError("the schedule records no samples")
    n_steps = max(n_steps, wins[-1][2] * m)
    if x0 is None:
        a = rig.matrices(np.zeros(1))[0]
        q0 = -np.linalg.solve(a[n : 2 * n, :n], a[n : 2 * n, 2 * n])
        x0 = np.concatenate([q0, np.zeros(n)])
    probes = system.probes
    rows = np.array(
        [
            math.cos(math.radians(p.direction_deg)) * p.row_a
            + math.sin(math.radians(p.direction_deg)) * p.row_b
            for p in probes
        ]
    )
    filt = BandwidthFilter(sensors, fs * m, len(probes))
    # wanted step indices (multiples of m) -> destination (window, offset)
    want = np.concatenate([np.arange(j0, j1) * m for _, j0, j1 in wins])
    raw = np.empty((len(probes), want.size))
    pos = 0
    contact_steps = 0

    def on_progress(done: int) -> None:
        if progress is not None:
            progress(min(1.0, done / n_steps))

    # step 0 (the initial state) then the integrated chunks
    first = np.asarray(x0, dtype=float)[:n][None, :]
    chunks = integrate(
        rig,
        step_s=h,
        n_steps=n_steps,
        x0=x0,
        contact=contact,
        scheme=scheme,
        progress=on_progress,
    )
    stream = [Chunk(0, first, np.zeros(1, dtype=bool))]
    for chunk in _chain(stream, chunks):
        i_idx = chunk.i0 + np.arange(chunk.q.shape[0])
        psi = prof.at(i_idx * h)[0]
        sig = rows @ chunk.q.T
        for k, p in enumerate(probes):
            if sensors.runout:
                sig[k] += runout_signal(
                    psi,
                    direction_deg=p.direction_deg,
                    rotation_sign=system.rotation_sign,
                    runout=sensors.runout,
                )
        sig = filt(sig)
        contact_steps += int(chunk.contact.sum())
        hi = int(np.searchsorted(want, i_idx[-1], side="right"))
        if hi > pos:
            raw[:, pos:hi] = sig[:, want[pos:hi] - chunk.i0]
            pos = hi
    used_scheme = choose_scheme(rig, h, scheme)
    # independent random streams per probe and for the keyphasor: a schedule that is a
    # prefix of another gives the same samples over the common span
    streams = [
        np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(len(probes) + 2)
    ]
    unit_factor = UNITS_OUT[schedule.unit]
    samples = np.empty_like(raw)
    pulses = []
    segments = []
    off = 0
    for _, j0, j1 in wins:
        cnt = j1 - j0
        for k in range(len(probes)):
            samples[k, off : off + cnt] = finish_samples(
                raw[k, off : off + cnt], sensors, streams[k], unit_factor=unit_factor
            )
        ideal = prof.angle_crossings(j0 / fs, j1 / fs)
        pulses.append(keyphasor_pulses(ideal, keyphasor, streams[-2], streams[-1]))
        segments.append(Segment(off, cnt, start_ns + round(j0 * NS_PER_S / fs)))
        off += cnt
    tacho = start_ns + np.round(np.concatenate(pulses) * NS_PER_S).astype(np.int64)
    info = SimulationInfo(
        step_s=h,
        substeps=m,
        scheme=used_scheme,
        n_steps=n_steps,
        contact_steps=contact_steps,
        simulated_s=n_steps * h,
        elapsed_s=0.0,
    )
    table = {}
    for k, p in enumerate(probes):
        table[p.name] = (
            ProbeInfo(
                name=p.name,
                unit=schedule.unit,
                direction_deg=float(p.direction_deg),
                axial_position_m=float(p.axial_position_m),
                sample_rate_hz=fs,
                n_samples=int(samples.shape[1]),
                t0_s=0.0,
                sensor="virtual laser probe (rotorlab.rig)",
                t0_ns=segments[0].t0_ns,
            ),
            samples[k].copy(),
        )
    setpoints = tuple(schedule.dwell_setpoints_rpm) or None
    g_dir = getattr(rotor, "gravity_direction_deg", gravity_direction_deg)
    if "gravity" not in system.loads:
        g_dir = None
    info.elapsed_s = time.perf_counter() - t_wall
    sched = schedule.to_dict()
    sched["sensors"] = sensors.to_dict()
    sched["keyphasor"] = keyphasor.to_dict()
    sched["stopper"] = None if stopper is None else stopper.to_dict()
    meta = RecordingMetadata(
        rig=schedule.rig,
        rotor_model=system.name or None,
        rotation_sense="positive_x" if system.rotation_sign > 0 else "negative_x",
        gravity_direction_deg=None if g_dir is None else float(g_dir),
        dwell_setpoints_rpm=setpoints,
        notes=schedule.notes
        or "SIMULATED by rotorlab.rig: fixed-frame time integration of the model through the schedule",
        extra={
            "rig": {
                "simulator": "rotorlab.rig.simulate",
                "start_ns": int(start_ns),
                "seed": int(seed),
                "loads": list(loads),
                "schedule": sched,
                "integration": {k: v for k, v in info.to_dict().items() if k != "elapsed_s"},
                "windows": [
                    {
                        "kind": w.kind,
                        "setpoint_rpm": w.setpoint_rpm,
                        "t_start_s": w.t_start_s,
                        "t_stop_s": w.t_stop_s,
                    }
                    for w in prof.windows
                ],
                "truth": dict(truth or {}),
            }
        },
    )
    backend = ArrayBackend(
        table, tacho_ns=tacho, metadata=meta, segments={p.name: list(segments) for p in probes}
    )
    rec = Recording(backend)
    rec.simulation = info
    if out is not None:
        write(rec, out, **dict(write_options or {}))
    return rec


def _chain(*its):
    for it in its:
        yield from it


def dwell_view(recording, *, keyphasor: bool = True):
    """The dwell records of a simulated recording as one segment per dwell (same samples).

    The dwell windows are read from the metadata (``extra["rig"]["windows"]``); each must
    lie inside a logged segment. With ``keyphasor=False`` the pulses are left out (the
    thesis rig saved the two laser signals only; rotorlab then tracks each dwell from
    its set-point and the 1X line).
    """
    from rotorlab.io.backend import NS_PER_S, ArrayBackend, ProbeInfo
    from rotorlab.io.backend import SampleRun as Segment
    from rotorlab.io.recording import Recording

    meta = recording.metadata
    wins = [w for w in meta.extra.get("rig", {}).get("windows", []) if w["kind"] == "dwell"]
    if not wins:
        raise ValueError("the recording has no simulated dwell windows in its metadata")
    names = list(recording.probes)
    fs = recording.probes[names[0]].sample_rate_hz
    segs = recording.segments(names[0])
    t0_sim = int(meta.extra["rig"]["start_ns"])  # simulation t = 0 on the file clock
    pieces: dict[str, list[np.ndarray]] = {p: [] for p in names}
    out_segs, pulses, off = [], [], 0
    tacho = recording.tacho_times_ns()
    for w in wins:
        j0 = int(math.ceil(w["t_start_s"] * fs - 1e-9))
        j1 = int(math.ceil(w["t_stop_s"] * fs - 1e-9))
        t_ns = t0_sim + round(j0 * NS_PER_S / fs)
        seg = next(
            (g for g in segs if g.t0_ns <= t_ns < g.t0_ns + g.n_samples * NS_PER_S / fs), None
        )
        if seg is None:
            raise ValueError(f"dwell at {w['setpoint_rpm']} rpm was not logged")
        a = seg.start + round((t_ns - seg.t0_ns) * fs / NS_PER_S)
        b = min(a + (j1 - j0), seg.stop)
        for p in names:
            pieces[p].append(np.asarray(recording.read_raw(p, start=a, stop=b)))
        out_segs.append(Segment(off, b - a, t_ns))
        if tacho is not None and keyphasor:
            t_end = t_ns + round((b - a) * NS_PER_S / fs)
            pulses.append(tacho[(tacho >= t_ns) & (tacho < t_end)])
        off += b - a
    table = {}
    for p in names:
        info = recording.probes[p]
        data = np.concatenate(pieces[p])
        table[p] = (
            ProbeInfo(
                p,
                info.unit,
                info.direction_deg,
                info.axial_position_m,
                fs,
                data.size,
                0.0,
                info.sensor,
                out_segs[0].t0_ns,
            ),
            data,
        )
    from dataclasses import replace as _replace

    md = _replace(
        meta,
        dwell_setpoints_rpm=tuple(float(w["setpoint_rpm"]) for w in wins),
        extra={
            **meta.extra,
            "rig": {**meta.extra["rig"], "view": "dwells", "keyphasor_saved": keyphasor},
        },
    )
    backend = ArrayBackend(
        table,
        tacho_ns=np.concatenate(pulses) if (pulses and keyphasor) else None,
        metadata=md,
        segments={p: list(out_segs) for p in names},
    )
    return Recording(backend)


def write(recording, out: str | Path, **options: Any) -> Path:
    """Write a simulated recording: ``*.mcap``, or a folder of one .mat file per dwell
    (:func:`dwell_view`)."""
    from rotorlab.io import write_recording

    p = Path(out)
    if p.suffix.lower() == ".mcap":
        return write_recording(recording, p, format="mcap", **options)
    if p.suffix == "":
        if recording.metadata.extra.get("rig", {}).get("view") != "dwells":
            recording = dwell_view(recording)
        return write_recording(recording, p, format="mat-folder", **options)
    raise ValueError(f"{p}: expected an output ending in .mcap or a folder name (no suffix)")
