"""correlate(): measured (recording, track or test log) vs predicted (model), with metrics,
acceptance rules and optional model updating. See docs/correlation.md."""

from __future__ import annotations

import functools
import hashlib
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.correlate.pairing import edge_errors, pair_ranges, pair_resonances, rms
from rotorlab.correlate.predict import CorrelationInputError, predict
from rotorlab.correlate.result import CorrelationResult
from rotorlab.correlate.rules import Thresholds, evaluate_rules
from rotorlab.correlate.scale import speed_scale
from rotorlab.features import find_resonances, find_unstable_ranges, has_flag
from rotorlab.ordertrack import OrderTrack


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _input_entry(path: Any) -> dict[str, Any]:
    if path is None:
        return {"path": None, "sha256": None}
    p = Path(path)
    return {"path": str(p), "sha256": _sha256(p) if p.is_file() else None}


def _parse_range(v: Any, name: str) -> tuple[float, float] | None:
    if v is None:
        return None
    if isinstance(v, str):
        try:
            lo, hi = (float(x) for x in v.split(":"))
        except ValueError:
            raise CorrelationInputError(f"expected LO:HI in rpm, got {v!r}", key=name) from None
    else:
        try:
            lo, hi = (float(x) for x in v)
        except (TypeError, ValueError):
            raise CorrelationInputError(f"expected (lo, hi) in rpm, got {v!r}", key=name) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
        raise CorrelationInputError(
            f"range must satisfy 0 <= lo < hi, got {lo:g}:{hi:g} rpm", key=name
        )
    return lo, hi


def summarize(resonance_pairs, range_pairs) -> dict[str, Any]:
    """Headline numbers: counts and RMS errors of the pairs."""
    paired = [p for p in resonance_pairs if p.status == "paired"]
    e = np.array([p.error_rpm for p in paired])
    edges = edge_errors(range_pairs)
    rp = [p for p in range_pairs if p.status == "paired"]
    return {
        "n_resonance_pairs": len(paired),
        "n_resonances_measured_only": sum(p.status == "measured_only" for p in resonance_pairs),
        "n_resonances_predicted_only": sum(p.status == "predicted_only" for p in resonance_pairs),
        "resonance_rms_error_rpm": rms(e),
        "resonance_max_abs_error_pct": float(np.max(np.abs([p.error_pct for p in paired])))
        if paired
        else math.nan,
        "n_range_pairs": len(rp),
        "n_ranges_measured_only": sum(p.status == "measured_only" for p in range_pairs),
        "n_ranges_predicted_only": sum(p.status == "predicted_only" for p in range_pairs),
        "edge_rms_error_rpm": rms(edges),
        "mean_jaccard": float(np.mean([p.jaccard for p in rp])) if rp else math.nan,
    }


def _measured_from_track(track: Any) -> tuple[OrderTrack, Any]:
    if isinstance(track, OrderTrack):
        return track, None
    if hasattr(track, "to_ordertrack"):
        return track.to_ordertrack(), track
    raise CorrelationInputError(
        f"track= must be an OrderTrack or MeasuredTrack, got {type(track).__name__}", key="track"
    )


def correlate(
    *,
    model: Any,
    recording: Any = None,
    test_log: Any = None,
    track: Any = None,
    mapping: Any = None,
    slow_roll_rpm: float | None = None,
    operating_range_rpm: Any = None,
    update: Any = None,
    progress: Callable[[str, float], None] | None = None,
    stiffness: str | None = None,
    method: str = "auto",
    harmonics: Any = "auto",
    thresholds: Thresholds | dict | None = None,
    track_options: Any = None,
    campbell: bool | str = "auto",
    max_pair_error_pct: float = 20.0,
    fit_unbalance: bool = True,
    update_options: dict | None = None,
    speeds_rpm: Any = None,
) -> CorrelationResult:
    """Correlate a measurement with a rotor model.

    Parameters
    ----------
    model
        Model file path or a loaded model.
    recording, test_log, track
        Exactly one measured side: a recording (path or :class:`~rotorlab.io.Recording`,
        tracked with :func:`rotorlab.signal.track.track`), a test log (path or
        :class:`~rotorlab.correlate.testlog.TestLog`) or an already computed track
        (:class:`~rotorlab.signal.track.MeasuredTrack` or measured
        :class:`~rotorlab.ordertrack.OrderTrack`).
    mapping
        Layout mapping for a foreign recording (see :func:`rotorlab.io.read_recording`).
    slow_roll_rpm
        Subtract the slow-roll vectors of the dwell nearest this speed (orders >= 1).
    operating_range_rpm
        ``(lo, hi)`` or ``"LO:HI"`` [rpm]: adds the API 684 separation-margin rule.
    update
        Model parameters to fit: comma-separated key paths or a list
        (``"bearings.k_y_N_per_m,damping.external_N_s_per_m"``; bounds as
        ``key=LO:HI`` in the key's unit); see :func:`rotorlab.correlate.update.update_model`.
    progress
        ``progress(stage, fraction)`` callback.
    stiffness, method, harmonics
        Solver options (Laval stiffness ``"exact"``/``"linearized"``).
    thresholds
        Rule thresholds (:class:`~rotorlab.correlate.rules.Thresholds` or a dict of its fields).
    track_options
        :class:`~rotorlab.signal.track.TrackOptions` for a recording.
    campbell
        Compute the model's Campbell diagram (``"auto"``: small models).
    max_pair_error_pct
        Resonances farther apart than this are not paired.
    fit_unbalance
        Fit the unbalance to the measured 1X before comparing 1X curves.
    update_options
        Passed to :func:`~rotorlab.correlate.update.update_model` (``curves``, ``max_nfev``...).
    speeds_rpm
        Prediction grid [rpm] instead of the measured one (e.g. a coarser grid for a large
        FE model); every measured speed should lie inside it.

    Returns
    -------
    CorrelationResult
    """
    import rotorlab
    from rotorlab.correlate.testlog import TestLog, load_test_log

    def tick(stage: str, f: float) -> None:
        if progress is not None:
            progress(stage, f)

    given = [
        n
        for n, v in (("recording", recording), ("test_log", test_log), ("track", track))
        if v is not None
    ]
    if len(given) != 1:
        raise CorrelationInputError(
            f"give exactly one of recording=, test_log=, track= (got {given or 'none'})"
        )
    op = _parse_range(operating_range_rpm, "operating_range_rpm")
    if isinstance(thresholds, dict):
        thresholds = Thresholds(**thresholds)
    warnings: list[str] = []
    notes: list[str] = []
    inputs: dict[str, Any] = {"rotorlab_version": rotorlab.__version__}
    model_path = None
    if isinstance(model, str | Path):
        from rotorlab.model import load_model

        model_path = Path(model)
        model_obj = load_model(model_path)
    else:
        model_obj = model
    inputs["model"] = {**_input_entry(model_path), "name": getattr(model_obj, "name", "")}
    if update:
        from rotorlab.correlate.update import check_update_keys

        check_update_keys(model_path if model_path is not None else model_obj, update)
    tick("reading input", 0.0)
    probe_info: dict[str, tuple[float, float]] = {}
    log: TestLog | None = None
    measured: OrderTrack | None = None
    if test_log is not None:
        log = test_log if isinstance(test_log, TestLog) else load_test_log(test_log)
        inputs["test_log"] = {"path": log.path or None, "sha256": log.sha256 or None}
        kind = "testlog"
        notes += log.notes
    else:
        kind = "recording"
        if recording is not None:
            from rotorlab.io import Recording, read_recording
            from rotorlab.signal.track import track as track_fn

            if isinstance(recording, Recording):
                rec = recording
                inputs["recording"] = {"path": getattr(rec, "path", None), "sha256": None}
            else:
                inputs["recording"] = _input_entry(recording)
                rec = read_recording(recording, mapping=mapping)
            for name, pi in rec.probes.items():
                if math.isfinite(pi.direction_deg):
                    probe_info[name] = (float(pi.direction_deg), float(pi.axial_position_m))
            tick("tracking", 0.1)
            mtrack = track_fn(rec, slow_roll_rpm=slow_roll_rpm, options=track_options)
            measured = mtrack.to_ordertrack()
            notes += [f"tracking: {n}" for n in mtrack.notes]
        else:
            measured, _mt = _measured_from_track(track)
            inputs["track"] = {"label": measured.label, "n_rows": len(measured)}
            if slow_roll_rpm is not None:
                from rotorlab.correlate.unbalance import subtract_slow_roll

                measured, msg = subtract_slow_roll(measured, float(slow_roll_rpm))
                notes.append(msg)
        if measured.source != "measured":
            raise CorrelationInputError(
                f"the measured track has source {measured.source!r}, expected 'measured'",
                key="track",
            )
        if len(measured) == 0:
            raise CorrelationInputError("the measured track has no rows", key="track")
        if has_flag(measured.flags, "tacholess").any():
            warnings.append(
                "rows flagged 'tacholess' have no phase reference: their 1X/2X are compared "
                "by amplitude only (no phase RMS, FRAC on amplitudes)"
            )
    like = log if log is not None else measured
    tick("prediction", 0.2)
    predict_like = functools.partial(
        predict,
        model_obj,
        like=like,
        probe_info=probe_info or None,
        stiffness=stiffness,
        method=method,
        harmonics=harmonics,
        speeds_rpm=speeds_rpm,
    )
    pred = predict_like(campbell=campbell, progress=lambda s, f: tick(s, 0.2 + 0.4 * f))
    warnings += pred.warnings
    notes += pred.notes
    if log is not None:
        from rotorlab.correlate.testlog import DIRECTIONS

        named = sorted(
            {
                r.probe
                for r in log.resonances
                if r.probe not in DIRECTIONS and not r.probe.endswith("deg")
            }
            - set(pred.probe_map)
        )
        if named:
            raise CorrelationInputError(
                f"the test log names probe(s) {named} that the model does not have; model probes: "
                f"{sorted(pred.probe_map)} (or use direction = 'y' | 'z' | 'any')",
                path=log.path or None,
                key="resonances.probe",
            )
    unbalance_fit = []
    runout_fit: list = []
    if measured is not None and fit_unbalance and pred.basis:
        from rotorlab.correlate.unbalance import fit_unbalance as fit_fn

        tick("unbalance fit", 0.62)
        unbalance_fit, ufit, unotes = fit_fn(
            measured, pred, runout=slow_roll_rpm is None, runout_out=runout_fit
        )
        notes += unotes
        if ufit:
            pred = predict_like(campbell=False, unbalance=ufit, reuse=pred)
            notes.append(
                "predicted 1X uses the fitted unbalance (the 2X gravity response needs no fit)"
            )
            if runout_fit:
                from rotorlab.correlate.unbalance import add_runout

                pred.track = add_runout(pred.track, runout_fit)
                notes.append("predicted 1X includes the fitted 1X runout (what the probes read)")
    # features
    if log is not None:
        m_res, m_rng = list(log.resonances), list(log.unstable_ranges)
        span = log.speed_range_rpm
        res_orders = log.orders()
    else:
        dirs = {p: d for p, (d, _x) in probe_info.items()}
        m_res = find_resonances(
            measured, orders=(1, 2), directions_deg=dirs, min_amplitude_rel=0.05
        )
        m_rng = find_unstable_ranges(measured)
        ok = np.isfinite(measured.speed_rpm)
        span = (float(measured.speed_rpm[ok].min()), float(measured.speed_rpm[ok].max()))
        res_orders = [1, 2]
    p_res = pred.resonances
    rpairs = pair_resonances(
        m_res, p_res, max_error_pct=max_pair_error_pct, speed_range_rpm=span, orders=res_orders
    )
    gpairs = pair_ranges(m_rng, pred.unstable_ranges, speed_range_rpm=span)
    curves = []
    if measured is not None:
        from rotorlab.correlate.metrics import curve_metrics

        curves = curve_metrics(measured, pred.track, orders=(1, 2))
        if not curves:
            warnings.append("no common unflagged speeds and probes: no curve metrics")
    scale = speed_scale(rpairs)
    rules, margins = evaluate_rules(
        rpairs, gpairs, predicted_resonances=p_res, operating_range_rpm=op, thresholds=thresholds
    )
    # findings that must not stay silent
    for p in gpairs:
        if p.status == "measured_only":
            warnings.append(
                f"measured unstable range {p.measured.lo_rpm:.0f}-{p.measured.hi_rpm:.0f} rpm has "
                "no predicted counterpart"
            )
    for p in rpairs:
        if p.status == "measured_only":
            r = p.measured
            warnings.append(
                f"measured resonance {r.probe} {r.order}X {r.speed_rpm:.1f} rpm has no predicted "
                f"counterpart within {max_pair_error_pct:g} %"
            )
    if not m_res:
        warnings.append("no measured resonance found (nothing to pair)")
    if not m_rng:
        notes.append("no measured unstable range")
    if not p_res:
        warnings.append("the model predicts no resonance in the measured speed range")
    upd = None
    if update:
        from rotorlab.correlate.update import update_model

        tick("model updating", 0.7)
        upd = update_model(
            model_path if model_path is not None else model_obj,
            update,
            measured=measured,
            test_log=log,
            prediction=pred,
            stiffness=stiffness,
            method=method,
            harmonics=harmonics,
            probe_info=probe_info or None,
            progress=lambda s, f: tick(s, 0.7 + 0.3 * f),
            **(update_options or {}),
        )
        warnings += [f"update: {w}" for w in upd.warnings]
    tick("done", 1.0)
    options = {
        "operating_range_rpm": None if op is None else list(op),
        "slow_roll_rpm": slow_roll_rpm,
        "thresholds": (thresholds or Thresholds()).to_dict(),
        "stiffness": stiffness,
        "method": pred.method,
        "harmonics": harmonics,
        "max_pair_error_pct": max_pair_error_pct,
        "measured_grid_rpm": [float(v) for v in pred.measured_grid_rpm],
        "n_predicted_speeds": int(pred.speeds_rpm.size),
        "probe_map": dict(pred.probe_map),
        "update": update if isinstance(update, str | type(None)) else list(update),
        "undamped_model": pred.undamped,
    }
    result = CorrelationResult(
        measured_kind=kind,
        inputs=inputs,
        measured=measured,
        predicted=pred.track,
        measured_resonances=m_res,
        predicted_resonances=p_res,
        resonance_pairs=rpairs,
        measured_ranges=m_rng,
        predicted_ranges=pred.unstable_ranges,
        range_pairs=gpairs,
        curve_metrics=curves,
        unbalance_fit=unbalance_fit,
        speed_scale=scale,
        rules=rules,
        update=upd,
        campbell=pred.campbell,
        warnings=list(dict.fromkeys(warnings)),
        notes=list(dict.fromkeys(notes)),
        options=options,
        summary=summarize(rpairs, gpairs),
        operating_margins=margins,
        runout_fit=runout_fit,
    )
    if log is not None:
        result.inputs["test_log_content"] = log.to_dict()
    return result
