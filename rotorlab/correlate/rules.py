"""Acceptance rules in the style of API 613 / API 684 correlation checks, each with evidence.

Rules (thresholds configurable through :class:`Thresholds`):

* ``critical_speeds_within``: every paired resonance's measured speed within +-5 % of the
  predicted one.
* ``criticals_predicted``: every measured resonance has a predicted counterpart.
* ``split_criticals_bracketed``: where the model predicts a split critical (two resonances
  of one order within ``split_pct`` of each other, e.g. the horizontal and vertical modes
  on anisotropic bearings), the measured resonances of that order near it lie inside the
  predicted pair's bracket widened by the speed tolerance.
* ``peak_amplitude_not_above_predicted``: measured peak amplitude <= predicted (an
  unbounded prediction of an undamped model passes, and says so).
* ``unstable_ranges_predicted``: every measured unstable range has a predicted one with
  Jaccard overlap >= ``min_jaccard``.
* ``separation_margin`` (with an operating range): API 684 separation margin of each
  measured (else predicted) resonance from the operating range against the required one:
  AF < 2.5: none required; below the range ``SM = 17 (1 - 1/(AF - 1.5))`` %, above it
  ``SM = 10 + 17 (1 - 1/(AF - 1.5))`` %; an unbounded AF gives 17 % / 27 %.

``passed`` is ``None`` when a rule has no evidence (e.g. no pairs).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

from rotorlab.correlate.result import RangePair, ResonancePair, RuleResult
from rotorlab.features import Resonance


@dataclass(frozen=True)
class Thresholds:
    """Rule thresholds."""

    speed_pct: float = 5.0
    split_pct: float = 15.0
    amplitude_ratio: float = 1.0
    min_jaccard: float = 0.5

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


def _fmt(r: Resonance) -> str:
    where = f"{r.probe} " if r.probe else ""
    return f"{where}{r.order}X {r.speed_rpm:.1f} rpm"


def required_margin_pct(af: float, *, above: bool) -> float:
    """API 684 required separation margin [%] for amplification factor ``af``."""
    if math.isnan(af):
        return math.nan
    if af < 2.5:
        return 0.0
    base = 17.0 * (1.0 - 1.0 / (af - 1.5)) if math.isfinite(af) else 17.0
    return base + (10.0 if above else 0.0)


def separation_margins(
    resonances: Sequence[Resonance], operating_range_rpm: tuple[float, float]
) -> list[dict[str, Any]]:
    """Separation margin of each resonance from the operating range vs API 684's."""
    lo, hi = operating_range_rpm
    out = []
    for r in resonances:
        af = r.amplification_factor
        if r.speed_rpm < lo:
            sm, above = 100.0 * (lo - r.speed_rpm) / lo, False
        elif r.speed_rpm > hi:
            sm, above = 100.0 * (r.speed_rpm - hi) / hi, True
        else:
            sm, above = 0.0, False
        inside = lo <= r.speed_rpm <= hi
        req = required_margin_pct(af, above=above)
        if math.isnan(req):  # AF unknown: the conservative unbounded requirement
            req = required_margin_pct(math.inf, above=above)
        out.append(
            {
                "source": r.source,
                "probe": r.probe,
                "order": r.order,
                "speed_rpm": r.speed_rpm,
                "amplification_factor": af,
                "side": "inside" if inside else ("above" if above else "below"),
                "margin_pct": -0.0 if inside else sm,
                "required_margin_pct": 0.0 if (math.isfinite(af) and af < 2.5) else req,
                "passed": (not inside or (math.isfinite(af) and af < 2.5)) and sm >= req,
                "af_assumed": math.isnan(af),
            }
        )
    return out


def evaluate_rules(
    resonance_pairs: Sequence[ResonancePair],
    range_pairs: Sequence[RangePair],
    *,
    predicted_resonances: Sequence[Resonance] = (),
    operating_range_rpm: tuple[float, float] | None = None,
    thresholds: Thresholds | None = None,
) -> tuple[list[RuleResult], list[dict[str, Any]]]:
    """Evaluate the rules; returns ``(rules, separation_margins)``."""
    t = thresholds or Thresholds()
    rules: list[RuleResult] = []
    paired = [p for p in resonance_pairs if p.status == "paired"]
    # 1. speeds within +-x %
    if paired:
        bad = [p for p in paired if abs(p.error_pct) > t.speed_pct]
        ev = "; ".join(
            f"{_fmt(p.measured)} vs predicted {p.predicted.speed_rpm:.1f} rpm: {p.error_pct:+.1f} %"
            for p in paired
        )
        rules.append(RuleResult("critical_speeds_within", not bad, f"+-{t.speed_pct:g} %", ev))
    else:
        rules.append(
            RuleResult(
                "critical_speeds_within", None, f"+-{t.speed_pct:g} %", "no paired resonance"
            )
        )
    # 2. every measured critical predicted
    meas_only = [p for p in resonance_pairs if p.status == "measured_only"]
    n_meas = len(paired) + len(meas_only)
    if n_meas:
        ev = (
            "unpaired measured: " + ", ".join(_fmt(p.measured) for p in meas_only)
            if meas_only
            else f"all {n_meas} measured resonances paired"
        )
        rules.append(
            RuleResult("criticals_predicted", not meas_only, "every measured resonance", ev)
        )
    else:
        rules.append(
            RuleResult(
                "criticals_predicted", None, "every measured resonance", "no measured resonance"
            )
        )
    # 3. split criticals bracketed
    splits = []
    from rotorlab.correlate.pairing import merge_probes

    meas_orders = {p.measured.order for p in resonance_pairs if p.measured is not None}
    pred = merge_probes([r for r in predicted_resonances if r.order in meas_orders])
    pred = sorted(pred, key=lambda r: (r.order, r.speed_rpm))
    for a, b in zip(pred, pred[1:], strict=False):
        if (
            a.order == b.order
            and 0 < (b.speed_rpm - a.speed_rpm) / a.speed_rpm * 100.0 <= t.split_pct
        ):
            splits.append((a, b))
    if splits:
        ok, ev, seen = True, [], False
        for a, b in splits:
            lo = a.speed_rpm * (1 - t.speed_pct / 100.0)
            hi = b.speed_rpm * (1 + t.speed_pct / 100.0)
            near = [
                p.measured
                for p in resonance_pairs
                if p.measured is not None
                and p.measured.order == a.order
                and a.speed_rpm * (1 - t.split_pct / 100)
                <= p.measured.speed_rpm
                <= b.speed_rpm * (1 + t.split_pct / 100)
            ]
            inside = [m for m in near if lo <= m.speed_rpm <= hi]
            seen |= bool(near)
            ok &= len(inside) == len(near)
            ev.append(
                f"predicted split {a.order}X {a.speed_rpm:.1f}/{b.speed_rpm:.1f} rpm "
                f"(bracket {lo:.1f}-{hi:.1f} rpm): measured "
                + (", ".join(f"{m.speed_rpm:.1f}" for m in near) or "none near it")
            )
        rules.append(
            RuleResult(
                "split_criticals_bracketed",
                ok if seen else None,
                f"within the predicted pair +-{t.speed_pct:g} %",
                "; ".join(ev),
            )
        )
    else:
        rules.append(
            RuleResult(
                "split_criticals_bracketed",
                None,
                f"split = two predicted resonances of one order within {t.split_pct:g} %",
                "no split critical predicted",
            )
        )
    # 4. measured amplitude not above predicted
    amp = [
        p
        for p in paired
        if math.isfinite(p.measured.amplitude_m) and not math.isnan(p.predicted.amplitude_m)
    ]
    if amp:
        bad = [
            p
            for p in amp
            if not p.predicted.unbounded
            and p.measured.amplitude_m > t.amplitude_ratio * p.predicted.amplitude_m
        ]
        ev = "; ".join(
            f"{_fmt(p.measured)}: measured {p.measured.amplitude_m * 1e6:.3g} um 0-pk vs "
            + (
                "predicted unbounded (undamped model)"
                if p.predicted.unbounded
                else f"predicted {p.predicted.amplitude_m * 1e6:.3g} um 0-pk"
            )
            for p in amp
        )
        rules.append(
            RuleResult(
                "peak_amplitude_not_above_predicted",
                not bad,
                f"A_meas <= {t.amplitude_ratio:g} x A_pred",
                ev,
            )
        )
    else:
        rules.append(
            RuleResult(
                "peak_amplitude_not_above_predicted",
                None,
                f"A_meas <= {t.amplitude_ratio:g} x A_pred",
                "no paired resonance with both amplitudes",
            )
        )
    # 5. unstable ranges predicted
    meas_ranges = [p for p in range_pairs if p.measured is not None]
    if meas_ranges:
        bad = [p for p in meas_ranges if p.status != "paired" or p.jaccard < t.min_jaccard]
        ev = "; ".join(
            f"measured {p.measured.lo_rpm:.0f}-{p.measured.hi_rpm:.0f} rpm: "
            + (
                f"predicted {p.predicted.lo_rpm:.0f}-{p.predicted.hi_rpm:.0f} rpm, Jaccard {p.jaccard:.2f}"
                if p.predicted is not None
                else "no predicted counterpart"
            )
            for p in meas_ranges
        )
        rules.append(
            RuleResult("unstable_ranges_predicted", not bad, f"Jaccard >= {t.min_jaccard:g}", ev)
        )
    else:
        rules.append(
            RuleResult(
                "unstable_ranges_predicted",
                None,
                f"Jaccard >= {t.min_jaccard:g}",
                "no measured unstable range",
            )
        )
    margins: list[dict[str, Any]] = []
    if operating_range_rpm is not None:
        basis = [p.measured for p in resonance_pairs if p.measured is not None] or list(
            predicted_resonances
        )
        margins = separation_margins(basis, operating_range_rpm)
        bad = [m for m in margins if not m["passed"]]
        ev = "; ".join(
            f"{m['probe']} {m['order']}X {m['speed_rpm']:.1f} rpm ({m['side']}): SM "
            f"{m['margin_pct']:.1f} % vs required {m['required_margin_pct']:.1f} %"
            + (" (AF unknown: unbounded assumed)" if m["af_assumed"] else "")
            for m in margins
        )
        lo, hi = operating_range_rpm
        rules.append(
            RuleResult(
                "separation_margin",
                (not bad) if margins else None,
                f"API 684 margin from the operating range {lo:g}-{hi:g} rpm",
                ev or "no resonance",
            )
        )
    return rules, margins
