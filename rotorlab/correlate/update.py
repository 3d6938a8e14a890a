"""Model updating: least-squares fit of named model-file parameters to measured features.

Parameters are key paths of the model file (:mod:`rotorlab.model.params`), optionally with
bounds in the key's unit: ``"bearings.k_y_N_per_m=5000:20000"``. Without bounds a
parameter may move within ``rel_bounds`` (default 0.5x to 2x) of its value; a parameter that
starts at 0 (e.g. damping) needs explicit bounds.

Residuals (each divided by its uncertainty, so the cost is a chi-square):

* every measured resonance: ``(N_meas - N_pred) / sigma`` of its pair (an unpaired one
  contributes ``max_pair_error_pct`` of its speed: a bounded penalty);
* every edge of every measured unstable range: the edge error of its pair / sigma (an
  unpaired range contributes its width at each edge); open edges are left out;
* with a recording and ``curves=True``: ``log10(A_meas / A_pred) / (sigma_log sqrt(N))``
  of the 1X (unbalance re-fitted at every evaluation: it is linear) and 2X curves on the
  common unflagged grid.

:func:`scipy.optimize.least_squares` (trust-region reflective, bounds) works on the
parameters scaled to [0, 1] between their bounds; standard errors come from the Jacobian
at the solution, ``cov = (J^T J)^-1 max(1, chi2 / (m - n))``. Evaluations are cached by
parameter vector; each evaluation solves only the loads the residuals need.
"""

from __future__ import annotations

import hashlib
import math
import time
import tomllib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rotorlab.correlate.pairing import edge_errors, pair_ranges, pair_resonances, rms
from rotorlab.correlate.predict import CorrelationInputError, predict
from rotorlab.correlate.result import ParameterUpdate, UpdateResult
from rotorlab.model.params import ParameterKeyError, ParameterRef, dump_toml, resolve, set_values


def parse_update_keys(keys: str | Sequence[str]) -> list[tuple[str, tuple[float, float] | None]]:
    """``"a.b,c.d=LO:HI"`` or a list of such items -> ``[(key, bounds or None), ...]``."""
    items = (
        [k.strip() for k in keys.split(",")]
        if isinstance(keys, str)
        else [str(k).strip() for k in keys]
    )
    out = []
    for it in items:
        if not it:
            continue
        if "=" in it:
            key, rng = it.split("=", 1)
            try:
                lo, hi = (float(v) for v in rng.split(":"))
            except ValueError:
                raise ParameterKeyError(
                    f"bounds must be LO:HI in the key's unit, got {rng!r}", key=key.strip()
                ) from None
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ParameterKeyError(
                    f"bounds must satisfy LO < HI, got {rng!r}", key=key.strip()
                )
            out.append((key.strip(), (lo, hi)))
        else:
            out.append((it, None))
    if not out:
        raise ParameterKeyError("no parameter to update (empty key list)", key="--update")
    keys_only = [k for k, _ in out]
    dup = sorted({k for k in keys_only if keys_only.count(k) > 1})
    if dup:
        raise ParameterKeyError(f"parameter given twice: {dup}", key=dup[0])
    return out


def check_update_keys(model: Any, keys: str | Sequence[str]) -> list[ParameterRef]:
    """Resolve the update keys against the model file (fails fast, before any solving)."""
    if not isinstance(model, str | Path):
        raise CorrelationInputError(
            "model updating needs the model file (parameters are its key paths); "
            "pass model= as a path",
            key="--update",
        )
    path = Path(model)
    data = tomllib.loads(path.read_bytes().decode("utf-8"))
    refs = []
    for key, b in parse_update_keys(keys):
        ref = resolve(data, key, path=path)
        if b is None and ref.initial == 0.0:
            raise ParameterKeyError(
                f"{key} starts at 0: give bounds as {key}=LO:HI (in {ref.unit or 'its unit'})",
                path=path,
                key=key,
            )
        refs.append(ref)
    return refs


class Evaluator:
    """Model features and residuals of a parameter vector (cached per vector); used by
    :func:`update_model`."""

    def __init__(
        self,
        data,
        path,
        refs,
        *,
        measured,
        test_log,
        stiffness,
        method,
        harmonics,
        probe_info,
        curves,
        sigma_log,
        max_pair_error_pct,
        rpm_tol,
    ):
        self.data, self.path, self.refs = data, path, refs
        self.measured, self.log = measured, test_log
        self.kw = {
            "stiffness": stiffness,
            "method": method,
            "harmonics": harmonics,
            "probe_info": probe_info,
            "rpm_tol": rpm_tol,
            "campbell": False,
        }
        self.curves, self.sigma_log = curves, sigma_log
        self.max_pct = max_pair_error_pct
        self.cache: dict[tuple[float, ...], dict[str, Any]] = {}
        self.n_eval = 0
        self.seconds = 0.0
        if test_log is not None:
            self.m_res = list(test_log.resonances)
            self.m_rng = list(test_log.unstable_ranges)
            self.span = test_log.speed_range_rpm
            self.orders = test_log.orders()
            self.like = test_log
        else:
            from rotorlab.features import find_resonances, find_unstable_ranges

            dirs = {p: d for p, (d, _x) in (probe_info or {}).items()}
            self.m_res = find_resonances(
                measured, orders=(1, 2), directions_deg=dirs, min_amplitude_rel=0.05
            )
            self.m_rng = find_unstable_ranges(measured)
            ok = np.isfinite(measured.speed_rpm)
            self.span = (float(measured.speed_rpm[ok].min()), float(measured.speed_rpm[ok].max()))
            self.orders = [1, 2]
            self.like = measured
        needed = {r.order for r in self.m_res}
        self.loads = tuple(
            ld
            for ld, want in (
                ("gravity", any(m % 2 == 0 for m in needed) or (curves and measured is not None)),
                ("unbalance", any(m % 2 == 1 for m in needed) or (curves and measured is not None)),
            )
            if want
        ) or ("gravity",)

    def model(self, values: Sequence[float]):
        from rotorlab.model.modelfile import model_from_data

        return model_from_data(
            set_values(self.data, dict(zip(self.refs, values, strict=True))), self.path
        )

    def features(self, values: Sequence[float]) -> dict[str, Any]:
        key = tuple(float(v) for v in values)
        if key in self.cache:
            return self.cache[key]
        t0 = time.perf_counter()
        model = self.model(values)
        pred = predict(model, like=self.like, loads=self.loads, **self.kw)
        ufit, fits = None, []
        if self.measured is not None and "unbalance" in self.loads and pred.basis:
            from rotorlab.correlate.unbalance import add_runout, fit_unbalance

            runout: list = []
            fits, ufit, _n = fit_unbalance(self.measured, pred, runout_out=runout)
            if ufit:
                pred = predict(
                    model, like=self.like, loads=self.loads, unbalance=ufit, reuse=pred, **self.kw
                )
                if runout:  # what the probes read: the curves compare like with like
                    pred.track = add_runout(pred.track, runout)
        rp = pair_resonances(
            self.m_res,
            pred.resonances,
            max_error_pct=self.max_pct,
            speed_range_rpm=self.span,
            orders=self.orders,
        )
        gp = pair_ranges(self.m_rng, pred.unstable_ranges, speed_range_rpm=self.span)
        out = {
            "prediction": pred,
            "resonance_pairs": rp,
            "range_pairs": gp,
            "unbalance": ufit,
            "unbalance_fit": fits,
        }
        out["residuals"] = self._residuals(out)
        self.cache[key] = out
        self.n_eval += 1
        self.seconds += time.perf_counter() - t0
        return out

    def _residuals(self, f: dict[str, Any]) -> np.ndarray:
        """The residual vector; ``f["layout"]`` gets the model features the residuals
        depend on, as ``(features, rows, scales)`` (:mod:`rotorlab.correlate.sensitivity`)."""
        from rotorlab.correlate.sensitivity import Feature

        r: list[float] = []
        feats: list[Feature] = []
        rows: list[int] = []
        scales: list[float] = []

        def depends(feature: Feature, s: float) -> None:
            feats.append(feature)
            rows.append(len(r) - 1)
            scales.append(s)

        probe_map = f["prediction"].probe_map
        by_m = {id(p.measured): p for p in f["resonance_pairs"] if p.measured is not None}
        for m in self.m_res:
            s = max(m.uncertainty_rpm, 0.1) if math.isfinite(m.uncertainty_rpm) else 1.0
            p = by_m.get(id(m))
            if p is not None and p.status == "paired":
                r.append(p.error_rpm / s)
                q = p.predicted
                depends(
                    Feature(
                        "peak", q.speed_rpm, probe=probe_map.get(q.probe, q.probe), order=q.order
                    ),
                    s,
                )
            else:
                r.append(self.max_pct / 100.0 * m.speed_rpm / s)
        by_r = {id(p.measured): p for p in f["range_pairs"] if p.measured is not None}
        for m in self.m_rng:
            p = by_r.get(id(m))
            for edge, unc, open_ in (
                ("lo", m.lo_uncertainty_rpm, m.open_lo),
                ("hi", m.hi_uncertainty_rpm, m.open_hi),
            ):
                if open_:
                    continue
                s = max(unc, 0.1) if math.isfinite(unc) else 1.0
                if p is not None and p.status == "paired":
                    open_p = p.predicted.open_lo if edge == "lo" else p.predicted.open_hi
                    e = p.lo_error_rpm if edge == "lo" else p.hi_error_rpm
                    r.append(e / s if not open_p else (m.hi_rpm - m.lo_rpm) / s)
                    if not open_p:
                        v = p.predicted.lo_rpm if edge == "lo" else p.predicted.hi_rpm
                        depends(Feature(edge, v), s)
                else:
                    r.append((m.hi_rpm - m.lo_rpm) / s)
        if self.curves and self.measured is not None:
            from rotorlab.correlate.metrics import common_rows

            pred = f["prediction"].track
            for probe in sorted(f["prediction"].probe_map):
                for order in (1, 2):
                    _s, am, _xm, xp = common_rows(self.measured, pred, probe, order)
                    if am.size:
                        la = np.log10(am / np.abs(xp))
                        r += list(la / (self.sigma_log * math.sqrt(am.size)))
        f["layout"] = (feats, np.array(rows, dtype=int), np.array(scales, dtype=float))
        return np.array(r, dtype=float)

    def system(self, values: Sequence[float]) -> Any:
        """The assembled system of the model at ``values`` (as the prediction assembles it)."""
        model = self.model(values)
        st = self.kw["stiffness"]
        return model.assemble(frame="auto", **({} if st is None else {"stiffness": st}))

    def metrics(self, values: Sequence[float]) -> dict[str, float]:
        f = self.features(values)
        paired = [p for p in f["resonance_pairs"] if p.status == "paired"]
        res = f["residuals"]
        out = {
            "edge_rms_error_rpm": rms(edge_errors(f["range_pairs"])),
            "resonance_rms_error_rpm": rms(np.array([p.error_rpm for p in paired])),
            "n_resonance_pairs": float(len(paired)),
            "n_range_pairs": float(sum(p.status == "paired" for p in f["range_pairs"])),
            "chi2": float(np.sum(res**2)),
            "n_residuals": float(res.size),
        }
        if self.curves and self.measured is not None:
            from rotorlab.correlate.metrics import curve_metrics

            cm = curve_metrics(self.measured, f["prediction"].track, orders=(1, 2))
            if cm:
                out["curve_log_amplitude_rms"] = float(
                    np.sqrt(np.mean([c.log_amplitude_rms**2 for c in cm]))
                )
        return out


def update_model(
    model: Any,
    keys: str | Sequence[str],
    *,
    measured: Any = None,
    test_log: Any = None,
    prediction: Any = None,
    stiffness: str | None = None,
    method: str = "auto",
    harmonics: Any = "auto",
    probe_info: dict[str, tuple[float, float]] | None = None,
    curves: bool | str = "auto",
    sigma_log: float = 0.02,
    rel_bounds: tuple[float, float] = (0.5, 2.0),
    max_nfev: int = 60,
    max_pair_error_pct: float = 20.0,
    rpm_tol: float = 0.01,
    jacobian: str = "auto",
    progress: Callable[[str, float], None] | None = None,
) -> UpdateResult:
    """Fit model-file parameters to a measured track or a test log.

    Parameters
    ----------
    model
        The model *file* (key paths refer to it).
    keys
        ``"key[=LO:HI],key..."`` or a list (see :mod:`rotorlab.model.params`).
    measured, test_log
        The measured side: a measured :class:`~rotorlab.ordertrack.OrderTrack` or a
        :class:`~rotorlab.correlate.testlog.TestLog`.
    prediction
        Unused placeholder for callers that already predicted (kept for API symmetry).
    stiffness, method, harmonics, probe_info
        As for :func:`~rotorlab.correlate.predict.predict`.
    curves
        Include curve residuals (``"auto"``: with a recording).
    sigma_log
        Curve residual scale [decades].
    rel_bounds
        Default bounds as factors of the initial value.
    max_nfev
        Evaluation budget of :func:`scipy.optimize.least_squares`.
    max_pair_error_pct, rpm_tol
        Pairing distance and feature refinement tolerance [rpm].
    jacobian
        ``"local"``: the Jacobian from solves next to each paired feature
        (:mod:`rotorlab.correlate.sensitivity`; test logs only: no curve residuals, no
        unbalance re-fit); ``"full"``: forward differences of full evaluations;
        ``"auto"`` (default): local for a test log, full otherwise.
    progress
        ``progress(stage, fraction)``.

    Returns
    -------
    UpdateResult
    """
    import scipy.optimize

    del prediction
    if not isinstance(model, str | Path):
        raise CorrelationInputError(
            "model updating needs the model file (parameters are its key paths); "
            "pass model= as a path",
            key="--update",
        )
    if (measured is None) == (test_log is None):
        raise CorrelationInputError("update_model needs exactly one of measured=, test_log=")
    if jacobian not in ("auto", "local", "full"):
        raise CorrelationInputError(
            f"jacobian={jacobian!r}: expected 'auto', 'local' or 'full'", key="jacobian"
        )
    if jacobian == "local" and measured is not None:
        raise CorrelationInputError(
            "jacobian='local' needs a test log (curve residuals and the unbalance re-fit of a "
            "recording need full evaluations): use 'full' or 'auto'",
            key="jacobian",
        )
    path = Path(model)
    raw = path.read_bytes()
    data = tomllib.loads(raw.decode("utf-8"))
    specs = parse_update_keys(keys)
    refs: list[ParameterRef] = []
    lower, upper = [], []
    warnings: list[str] = []
    for key, b in specs:
        ref = resolve(data, key, path=path)
        refs.append(ref)
        if b is None:
            if ref.initial == 0.0:
                raise ParameterKeyError(
                    f"{key} starts at 0: give bounds as {key}=LO:HI (in {ref.unit or 'its unit'})",
                    path=path,
                    key=key,
                )
            lo, hi = sorted((ref.initial * rel_bounds[0], ref.initial * rel_bounds[1]))
        else:
            lo, hi = b
        if not lo <= ref.initial <= hi:
            raise ParameterKeyError(
                f"initial value {ref.initial:g} lies outside the bounds {lo:g}:{hi:g}",
                path=path,
                key=key,
            )
        lower.append(lo)
        upper.append(hi)
    lo_a, hi_a = np.array(lower), np.array(upper)
    x0_p = np.array([r.initial for r in refs])
    use_curves = (measured is not None) if curves == "auto" else bool(curves)
    ev = Evaluator(
        data,
        path,
        refs,
        measured=measured,
        test_log=test_log,
        stiffness=stiffness,
        method=method,
        harmonics=harmonics,
        probe_info=probe_info,
        curves=use_curves,
        sigma_log=sigma_log,
        max_pair_error_pct=max_pair_error_pct,
        rpm_tol=rpm_tol,
    )

    def to_p(x: np.ndarray) -> np.ndarray:
        return lo_a + np.asarray(x) * (hi_a - lo_a)

    def fun(x: np.ndarray) -> np.ndarray:
        res = ev.features(to_p(x))["residuals"]
        if progress is not None:
            progress("model updating", min(ev.n_eval / max(max_nfev, 1), 1.0))
        return res

    x0 = (x0_p - lo_a) / (hi_a - lo_a)
    before = ev.metrics(x0_p)
    r0 = fun(x0)
    if r0.size < len(refs):
        warnings.append(
            f"{r0.size} residuals for {len(refs)} parameters: the fit is underdetermined"
        )
    step = 1e-3  # forward-difference step in the scaled parameters (both Jacobians)
    local = None
    jac: Any = "2-point"
    if jacobian == "local" or (jacobian == "auto" and measured is None):
        from rotorlab.correlate.sensitivity import LocalJacobian

        local = LocalJacobian(stiffness=stiffness, method=method, harmonics=harmonics)

        def full_column(x: np.ndarray, j: int, h: float) -> np.ndarray:
            xj = np.array(x, dtype=float)
            xj[j] += h
            return (fun(xj) - fun(x)) / h

        def jac(x: np.ndarray) -> np.ndarray:
            feats, rows, scales = ev.features(to_p(x))["layout"]
            return local.columns(
                np.asarray(x, dtype=float),
                feats,
                rows,
                scales,
                lambda xx: ev.system(to_p(xx)),
                full_column,
                r0.size,
                full_step=step,
            )

    sol = scipy.optimize.least_squares(
        fun,
        x0,
        jac=jac,
        bounds=(np.zeros(len(refs)), np.ones(len(refs))),
        method="trf",
        diff_step=step,
        x_scale="jac",
        max_nfev=max_nfev,
    )
    p = to_p(sol.x)
    after = ev.metrics(p)
    m, n = sol.fun.size, len(refs)
    chi2 = float(np.sum(sol.fun**2))
    free = (sol.active_mask == 0) & (sol.x > 1e-4) & (sol.x < 1 - 1e-4)  # bound: 1e-4 of range
    std = np.full(n, np.nan)
    if free.any():
        J = np.asarray(sol.jac)[:, free]
        jtj = J.T @ J
        if np.linalg.matrix_rank(jtj) < int(free.sum()):
            warnings.append(
                "the Jacobian is rank deficient at the solution: the free parameters are not "
                "all identifiable from these residuals (standard errors from a pseudo-inverse)"
            )
        cov = np.linalg.pinv(jtj) * max(1.0, chi2 / max(m - n, 1))
        std[free] = np.sqrt(np.clip(np.diag(cov), 0, None)) * (hi_a - lo_a)[free]
    params = []
    for i, ref in enumerate(refs):
        at = not bool(free[i])
        params.append(
            ParameterUpdate(
                key=ref.key,
                initial=float(ref.initial),
                final=float(p[i]),
                std=float(std[i]),
                lower=float(lo_a[i]),
                upper=float(hi_a[i]),
                at_bound=at,
                unit=ref.unit,
            )
        )
        if at:
            side = "lower" if sol.x[i] < 0.5 else "upper"
            warnings.append(
                f"{ref.key} = {p[i]:.6g} {ref.unit} is at its {side} bound "
                f"({lo_a[i] if side == 'lower' else hi_a[i]:.6g}); its standard error is not meaningful "
                "and the optimum may lie beyond the bound"
            )
    converged = bool(sol.status > 0)
    if not converged:
        warnings.append(f"least squares did not converge: {sol.message} ({sol.nfev} evaluations)")
    header = (
        f"Updated by rotorlab correlate from {path.name} (sha256 {hashlib.sha256(raw).hexdigest()[:16]})\n"
        + "\n".join(
            f"{q.key}: {q.initial:.6g} -> {q.final:.6g} {q.unit} (+- {q.std:.3g})" for q in params
        )
        + f"\nedge RMS {before['edge_rms_error_rpm']:.3g} -> {after['edge_rms_error_rpm']:.3g} rpm"
    )
    text = dump_toml(set_values(data, dict(zip(refs, p, strict=True))), header=header)
    final = ev.features(p)
    result = UpdateResult(
        parameters=params,
        before=before,
        after=after,
        converged=converged,
        message=str(sol.message),
        n_evaluations=ev.n_eval,
        updated_model_toml=text,
        warnings=warnings,
        resonance_pairs_after=final["resonance_pairs"],
        range_pairs_after=final["range_pairs"],
        seconds_per_evaluation=ev.seconds / max(ev.n_eval, 1),
        unbalance_fit_after=final["unbalance_fit"],
        jacobian="finite differences of full evaluations" if local is None else "local",
        jacobian_info={}
        if local is None
        else {
            "n_local_columns": local.n_columns,
            "n_fallback_columns": local.n_fallbacks,
            "n_local_solves": local.n_solves,
        },
    )
    return result
