"""The report's tables and verdict, built from a CorrelationResult (no I/O, no HTML).

Each table is a :class:`Table` of :class:`Cell` rows; a cell carries the text shown
(rounded, with units in the column header) and the full-precision value it came from
(written to the HTML as ``data-value`` so that tools and tests can read the numbers
back without parsing rounded text). Amplitudes are shown in µm peak-to-peak
(``2 * amplitude_m * 1e6``; metrics.json keeps metres 0-to-peak).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

UM_PKPK_PER_M_0PK = 2e6


@dataclass
class Cell:
    """One table cell: display ``text``, machine-readable ``value`` (None if not a number)."""

    text: str
    value: float | str | None = None
    css: str = ""


@dataclass
class Table:
    """A report table: ``id`` (HTML id), header ``columns``, ``rows``; ``empty`` explains
    an empty table (a section is never silently empty)."""

    id: str
    title: str
    columns: list[str]
    rows: list[list[Cell]] = field(default_factory=list)
    empty: str = ""
    note: str = ""


def fmt(x: Any, digits: int = 4, *, signed: bool = False) -> str:
    """Number to text: ``digits`` significant digits, NaN/None -> an em dash, inf -> ∞."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    text = f"{v:+.{digits}g}" if signed else f"{v:.{digits}g}"
    return text.replace("-", "−")


def fixed(x: Any, decimals: int = 1, *, signed: bool = False) -> str:
    """Number to text with a fixed number of decimals (rpm, per cent)."""
    if x is None:
        return "—"
    v = float(x)
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    text = f"{v:+.{decimals}f}" if signed else f"{v:.{decimals}f}"
    return text.replace("-", "−")


def num(x: Any, text: str | None = None, *, decimals: int | None = None, signed=False) -> Cell:
    """A numeric cell; ``value`` is the float (None for NaN/inf/None)."""
    v: float | None
    try:
        v = None if x is None else float(x)
    except (TypeError, ValueError):
        v = None
    value = v if v is not None and math.isfinite(v) else None
    if text is None:
        text = fixed(x, decimals, signed=signed) if decimals is not None else fmt(x, signed=signed)
    return Cell(text=text, value=value, css="num")


def txt(s: Any, css: str = "") -> Cell:
    return Cell(text="" if s is None else str(s), value=None if s is None else str(s), css=css)


def um_pkpk(amplitude_m: Any) -> float:
    """µm pk-pk of a 0-to-peak amplitude in metres (NaN for None)."""
    if amplitude_m is None:
        return math.nan
    return float(amplitude_m) * UM_PKPK_PER_M_0PK


def _band(band: Any) -> str:
    if band is None:
        return "—"
    return f"{fixed(band[0])}–{fixed(band[1])}"


def _speed_text(r: Any) -> str:
    if r is None:
        return "—"
    s = fixed(r.speed_rpm)
    if r.uncertainty_rpm is not None and math.isfinite(r.uncertainty_rpm):
        s += f" ± {fixed(r.uncertainty_rpm)}"
    return s


def _status_css(status: str) -> str:
    return "ok" if status == "paired" else "finding"


def resonance_table(result: Any) -> Table:
    """Resonance pairs: measured vs predicted speeds, errors, amplitudes, AF, phase change."""
    mside = _side_label(result)
    t = Table(
        id="resonance-pairs",
        title="Resonances: pairs and unpaired findings",
        columns=[
            "status",
            "probe",
            "direction [deg]",
            "order",
            f"{mside} speed [rpm]",
            f"{mside} band [rpm]",
            "predicted speed [rpm]",
            f"error {mside} − predicted [rpm]",
            "error [%]",
            f"{mside} peak [µm pk-pk]",
            "predicted peak [µm pk-pk]",
            f"{mside} AF (API 684)",
            "predicted AF",
            f"{mside} phase change [deg]",
        ],
        empty="no resonance found on either side (see warnings)",
        note=(
            "error_pct is relative to the predicted speed; AF: API 684 half-power "
            "amplification factor N_c/(N_2 − N_1), ∞ for an undamped (unbounded) model peak."
        ),
    )
    for p in result.resonance_pairs:
        m, q = p.measured, p.predicted
        any_r = m or q
        t.rows.append(
            [
                txt(p.status.replace("_", " "), _status_css(p.status)),
                txt(any_r.probe),
                num(any_r.direction_deg, decimals=0),
                num(any_r.order, str(any_r.order)),
                num(None if m is None else m.speed_rpm, _speed_text(m)),
                txt(_band(None if m is None else m.band_rpm)),
                num(None if q is None else q.speed_rpm, _speed_text(q)),
                num(p.error_rpm, decimals=1, signed=True),
                num(p.error_pct, decimals=2, signed=True),
                num(um_pkpk(None if m is None else m.amplitude_m)),
                num(
                    um_pkpk(None if q is None else q.amplitude_m),
                    "∞ (undamped)" if q is not None and q.unbounded else None,
                ),
                num(None if m is None else m.amplification_factor, decimals=1),
                num(None if q is None else q.amplification_factor, decimals=1),
                num(None if m is None else m.phase_change_deg, decimals=0),
            ]
        )
    return t


def _range_text(r: Any) -> str:
    if r is None:
        return "—"
    lo = fixed(r.lo_rpm) + (" (grid start)" if r.open_lo else "")
    hi = fixed(r.hi_rpm) + (" (grid end)" if r.open_hi else "")
    return f"{lo} – {hi}"


def _unc_text(r: Any) -> str:
    if r is None:
        return "—"
    return f"±{fixed(r.lo_uncertainty_rpm)} / ±{fixed(r.hi_uncertainty_rpm)}"


def range_table(result: Any) -> Table:
    """Unstable-range pairs: edges, edge errors, Jaccard overlap."""
    mside = _side_label(result)
    t = Table(
        id="range-pairs",
        title="Unstable speed ranges: pairs and unpaired findings",
        columns=[
            "status",
            f"{mside} range [rpm]",
            f"{mside} edge uncertainty [rpm]",
            "predicted range [rpm]",
            f"{mside} lo [rpm]",
            f"{mside} hi [rpm]",
            "predicted lo [rpm]",
            "predicted hi [rpm]",
            "Δ lo [rpm]",
            "Δ hi [rpm]",
            "Jaccard [-]",
            "predicted max growth [1/s]",
        ],
        empty="no unstable range on either side",
        note=(
            f"Δ = {mside} − predicted edge; Jaccard = |intersection| / |union|. "
            f"A {mside} range without a predicted counterpart is a finding, not noise."
        ),
    )
    for p in result.range_pairs:
        m, q = p.measured, p.predicted
        t.rows.append(
            [
                txt(p.status.replace("_", " "), _status_css(p.status)),
                txt(_range_text(m)),
                txt(_unc_text(m)),
                txt(_range_text(q)),
                num(None if m is None else m.lo_rpm, decimals=1),
                num(None if m is None else m.hi_rpm, decimals=1),
                num(None if q is None else q.lo_rpm, decimals=1),
                num(None if q is None else q.hi_rpm, decimals=1),
                num(p.lo_error_rpm, decimals=1, signed=True),
                num(p.hi_error_rpm, decimals=1, signed=True),
                num(p.jaccard, decimals=3),
                num(None if q is None else q.max_growth_1_per_s),
            ]
        )
    return t


def curve_table(result: Any) -> Table:
    """Curve metrics per probe and order."""
    t = Table(
        id="curve-metrics",
        title="Curve metrics (common speed grid, unflagged points)",
        columns=[
            "probe",
            "order",
            "points",
            "speed range [rpm]",
            "log-amplitude RMS [decades]",
            "phase RMS [deg]",
            "FRAC [-]",
            "notes",
        ],
        empty=(
            "no curve metrics: a test log has no measured curves"
            if result.measured_kind == "testlog"
            else "no common unflagged points between measured and predicted curves"
        ),
        note=(
            "log-amplitude RMS = RMS of log10(A_measured / A_predicted); phase RMS is the "
            "circular RMS of the phase-lag difference; FRAC = |Σ X_m X̄_p|² / (Σ|X_m|² Σ|X_p|²)."
        ),
    )
    for c in result.curve_metrics:
        lo, hi = c.speed_range_rpm
        t.rows.append(
            [
                txt(c.probe),
                num(c.order, str(c.order)),
                num(c.n_points, str(c.n_points)),
                txt(f"{fixed(lo)}–{fixed(hi)}"),
                num(c.log_amplitude_rms),
                num(c.phase_rms_deg, decimals=1),
                num(c.frac),
                txt(getattr(c, "notes", "")),
            ]
        )
    return t


def unbalance_table(result: Any) -> Table:
    t = Table(
        id="unbalance-fit",
        title="Unbalance fit (robust least squares of the relative 1X residuals)",
        columns=[
            "plane",
            "fitted [kg m]",
            "± [kg m]",
            "fitted angle [deg]",
            "± [deg]",
            "model [kg m]",
            "model angle [deg]",
            "fitted / model [-]",
            "points",
            "amplitude only",
        ],
        empty=(
            "no unbalance fit: a test log carries no 1X curves"
            if result.measured_kind == "testlog"
            else "no unbalance fit (no usable 1X points; see warnings)"
        ),
        note="angles in the model's rotor angle convention (unbalance phase δ)."
        + "".join(
            f" 1X runout fitted jointly, {r.probe}: {2e6 * r.amplitude_m:.1f} µm pk-pk "
            f"(± {2e6 * r.amplitude_std_m:.1f}), phase lag {r.phase_deg:.1f} deg."
            for r in getattr(result, "runout_fit", [])
        ),
    )
    for u in result.unbalance_fit:
        ratio = (
            u.magnitude_kg_m / u.model_magnitude_kg_m
            if u.model_magnitude_kg_m not in (0, None) and math.isfinite(u.model_magnitude_kg_m)
            else math.nan
        )
        t.rows.append(
            [
                txt(u.plane),
                num(u.magnitude_kg_m),
                num(u.magnitude_std_kg_m, fmt(u.magnitude_std_kg_m, 2)),
                num(u.angle_deg, decimals=1),
                num(u.angle_std_deg, decimals=1),
                num(u.model_magnitude_kg_m),
                num(u.model_angle_deg, decimals=1),
                num(ratio),
                num(u.n_points, str(u.n_points)),
                txt("yes (tacholess: no phase)" if u.amplitude_only else "no"),
            ]
        )
    return t


def speed_scale_table(result: Any) -> Table:
    t = Table(
        id="speed-scale",
        title=f"Speed-scale fit ({_side_label(result)} ≈ factor × predicted resonance speeds)",
        columns=["factor [-]", "± [-]", "pairs", "stiffness factor = factor² [-]", "± [-]"],
        empty="no speed-scale fit (no paired resonance)",
    )
    s = result.speed_scale
    if s is not None:
        t.rows.append(
            [
                num(s.factor, fmt(s.factor, 5)),
                num(s.std, fmt(s.std, 2)),
                num(s.n_pairs, str(s.n_pairs)),
                num(s.stiffness_factor, fmt(s.stiffness_factor, 5)),
                num(
                    getattr(s, "stiffness_factor_std", math.nan),
                    fmt(getattr(s, "stiffness_factor_std", math.nan), 2),
                ),
            ]
        )
        if math.isfinite(s.stiffness_factor):
            pct = (s.stiffness_factor - 1.0) * 100.0
            word = "stiffer" if pct > 0 else "softer"
            t.note = (
                f"If the masses are right, the {_side_label(result)} rotor behaves "
                f"{abs(pct):.1f} % {word} than the model (stiffness ∝ speed²)."
            )
    return t


def rules_table(result: Any) -> Table:
    t = Table(
        id="rules",
        title="Acceptance summary (API 613 / API 684 style rules)",
        columns=["rule", "result", "threshold", "evidence"],
        empty="no rule evaluated",
    )
    for r in result.rules:
        verdict = "n/a (no evidence)" if r.passed is None else ("PASS" if r.passed else "FAIL")
        css = "na" if r.passed is None else ("ok" if r.passed else "fail")
        t.rows.append(
            [
                txt(r.rule),
                Cell(text=verdict, value=None if r.passed is None else bool(r.passed), css=css),
                txt(r.threshold),
                txt(r.evidence),
            ]
        )
    return t


def margins_table(result: Any) -> Table:
    """Separation margins to the operating range (API 684), one row per resonance."""
    rows = list(getattr(result, "operating_margins", []) or [])
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    t = Table(
        id="operating-margins",
        title="Separation margins to the operating range (API 684)",
        columns=cols,
        empty=(
            "no operating range given (--operating-range LO:HI)"
            if not (result.options or {}).get("operating_range_rpm")
            else "no resonance to compare with the operating range"
        ),
    )
    for r in rows:
        row = []
        for k in cols:
            v = r.get(k)
            if isinstance(v, bool) or v is None or isinstance(v, str):
                row.append(txt("—" if v is None else fmt(v) if isinstance(v, bool) else v))
            elif isinstance(v, int | float):
                row.append(num(v))
            else:
                row.append(txt(v))
        t.rows.append(row)
    return t


def update_tables(result: Any) -> tuple[Table, Table]:
    """Model updating: parameters, and metrics before/after."""
    u = result.update
    params = Table(
        id="update-parameters",
        title="Updated parameters",
        columns=[
            "key",
            "unit",
            "initial",
            "final",
            "± (1σ)",
            "final / initial [-]",
            "lower bound",
            "upper bound",
            "at bound",
        ],
        empty="model updating not requested (--update KEYS)",
    )
    metrics = Table(
        id="update-metrics",
        title="Mismatch metrics before / after updating",
        columns=["metric", "before", "after", "after / before [-]"],
        empty="model updating not requested (--update KEYS)",
    )
    if u is None:
        return params, metrics
    params.note = (
        f"{'converged' if u.converged else 'NOT converged'}: {u.message}; "
        f"{u.n_evaluations} model evaluations."
    )
    for p in u.parameters:
        ratio = p.final / p.initial if p.initial else math.nan
        params.rows.append(
            [
                txt(p.key),
                txt(p.unit),
                num(p.initial, fmt(p.initial, 6)),
                num(p.final, fmt(p.final, 6)),
                num(p.std, fmt(p.std, 2)),
                num(ratio, fmt(ratio, 5)),
                num(p.lower),
                num(p.upper),
                Cell(
                    text="YES" if p.at_bound else "no",
                    value=bool(p.at_bound),
                    css="fail" if p.at_bound else "",
                ),
            ]
        )
    for k, b in u.before.items():
        a = u.after.get(k, math.nan)
        ratio = a / b if b not in (0, None) and a is not None else math.nan
        metrics.rows.append([txt(k), num(b), num(a), num(ratio, fmt(ratio, 3))])
    return params, metrics


def _side_label(result: Any) -> str:
    return "test log" if result.measured_kind == "testlog" else "measured"


def verdict_lines(result: Any) -> list[str]:
    """Short verdict: pairs with errors, unpaired findings, ranges, rules (plain ASCII
    signs, so that a terminal log can be searched for them)."""
    return [line.replace("−", "-") for line in _verdict_lines(result)]


def _verdict_lines(result: Any) -> list[str]:
    side = _side_label(result)
    lines: list[str] = []
    paired = [p for p in result.resonance_pairs if p.status == "paired"]
    for p in paired:
        m, q = p.measured, p.predicted
        lines.append(
            f"resonance {m.order}X {m.probe}: {side} {m.speed_rpm:.1f} rpm vs predicted "
            f"{q.speed_rpm:.1f} rpm, error {fixed(p.error_rpm, 1, signed=True)} rpm "
            f"({fixed(p.error_pct, 2, signed=True)} %)"
        )
    for p in result.resonance_pairs:
        if p.status == "measured_only":
            m = p.measured
            lines.append(
                f"FINDING: {side} resonance {m.order}X {m.probe} at {m.speed_rpm:.1f} rpm "
                "has no predicted counterpart"
            )
        elif p.status == "predicted_only":
            q = p.predicted
            lines.append(
                f"predicted resonance {q.order}X {q.probe} at {q.speed_rpm:.1f} rpm "
                f"not seen in the {side} data"
            )
    for p in result.range_pairs:
        m, q = p.measured, p.predicted
        if p.status == "paired":
            lines.append(
                f"unstable range: {side} {m.lo_rpm:.1f}-{m.hi_rpm:.1f} rpm vs predicted "
                f"{q.lo_rpm:.1f}-{q.hi_rpm:.1f} rpm (edges {fixed(p.lo_error_rpm, 1, signed=True)}"
                f"/{fixed(p.hi_error_rpm, 1, signed=True)} rpm, Jaccard {fixed(p.jaccard, 2)})"
            )
        elif p.status == "measured_only":
            lines.append(
                f"FINDING: {side} unstable range {m.lo_rpm:.1f}-{m.hi_rpm:.1f} rpm has no "
                "predicted counterpart"
            )
        else:
            lines.append(
                f"predicted unstable range {q.lo_rpm:.1f}-{q.hi_rpm:.1f} rpm not seen in the "
                f"{side} data"
            )
    if not result.range_pairs:
        lines.append("unstable ranges: none on either side")
    s = result.speed_scale
    if s is not None and math.isfinite(s.factor):
        lines.append(
            f"speed scale {side}/predicted {s.factor:.4f} ± {fmt(s.std, 2)} from {s.n_pairs} "
            f"pair(s) (stiffness factor {s.stiffness_factor:.4f})"
        )
    n_pass = sum(1 for r in result.rules if r.passed is True)
    n_fail = sum(1 for r in result.rules if r.passed is False)
    n_na = sum(1 for r in result.rules if r.passed is None)
    lines.append(f"rules: {n_pass} pass, {n_fail} fail, {n_na} without evidence")
    for r in result.rules:
        if r.passed is False:
            lines.append(f"FAIL: {r.rule} ({r.threshold}): {r.evidence}")
    u = result.update
    if u is not None:
        parts = [f"{k} {fmt(u.before[k])} -> {fmt(u.after.get(k))}" for k in u.before]
        lines.append(
            f"model updating {'converged' if u.converged else 'did NOT converge'}: "
            + "; ".join(parts)
        )
    return lines
