"""Result types of :func:`rotorlab.correlate.correlate` (measured vs predicted).

Every type has ``to_dict()`` (JSON-able: NaN and inf become ``None``); the top-level
:class:`CorrelationResult` also has ``to_dataframe()`` (measured and predicted order
tracks merged) and ``write_report(directory)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rotorlab.features import Resonance, UnstableRange
from rotorlab.jsonable import to_jsonable

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from rotorlab.ordertrack import OrderTrack


class _DictMixin:
    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict of every field (NaN -> ``None``)."""
        return {f.name: to_jsonable(getattr(self, f.name)) for f in fields(self)}  # type: ignore[arg-type]


@dataclass
class ResonancePair(_DictMixin):
    """A measured resonance and its predicted counterpart (either may be missing).

    ``error_rpm = measured - predicted`` [rpm]; ``error_pct`` relative to predicted [%];
    ``status`` is ``"paired"``, ``"measured_only"`` or ``"predicted_only"``.
    """

    measured: Resonance | None
    predicted: Resonance | None
    error_rpm: float
    error_pct: float
    status: str


@dataclass
class RangePair(_DictMixin):
    """A measured unstable range and its predicted counterpart.

    ``lo_error_rpm``/``hi_error_rpm`` are measured minus predicted edges [rpm];
    ``jaccard`` = |intersection| / |union| of the two ranges; ``status`` as for
    :class:`ResonancePair`.
    """

    measured: UnstableRange | None
    predicted: UnstableRange | None
    lo_error_rpm: float
    hi_error_rpm: float
    jaccard: float
    status: str


@dataclass
class CurveMetrics(_DictMixin):
    """Curve agreement of one probe and order on the common speed grid (unflagged points).

    ``log_amplitude_rms`` = RMS of ``log10(A_meas / A_pred)`` [decades];
    ``phase_rms_deg`` = circular RMS of the phase-lag difference [deg] (NaN without phase);
    ``frac`` = FRAC-style coefficient ``|sum X_m conj(X_p)|^2 / (sum|X_m|^2 sum|X_p|^2)``
    in [0, 1] (amplitudes only when phase is missing).
    """

    probe: str
    order: int
    n_points: int
    speed_range_rpm: tuple[float, float]
    log_amplitude_rms: float
    phase_rms_deg: float
    frac: float
    notes: str = ""


@dataclass
class UnbalanceFit(_DictMixin):
    """Unbalance of one plane fitted by complex linear least squares of the measured 1X.

    Magnitudes in kg m (mass times eccentricity), angles in degrees in the model's rotor
    angle convention, each with its standard error.
    """

    plane: str
    magnitude_kg_m: float
    angle_deg: float
    magnitude_std_kg_m: float
    angle_std_deg: float
    model_magnitude_kg_m: float
    model_angle_deg: float
    n_points: int = 0
    amplitude_only: bool = False


@dataclass
class RunoutFit(_DictMixin):
    """Constant complex runout of one probe and order, fitted jointly with the unbalance.

    ``amplitude_m`` 0-to-peak [m], ``phase_deg`` phase lag in the order track's convention
    (``x = A cos(order * angle - phase)``), with the amplitude's standard error.
    """

    probe: str
    amplitude_m: float
    phase_deg: float
    amplitude_std_m: float
    order: int = 1


@dataclass
class SpeedScaleFit(_DictMixin):
    """Factor mapping predicted resonance speeds onto measured ones (``N_meas ~ f N_pred``).

    ``stiffness_factor = factor**2``: the stiffness scale that would move the predicted
    resonances by ``factor`` if mass were right.
    """

    factor: float
    std: float
    n_pairs: int
    stiffness_factor: float
    stiffness_factor_std: float = float("nan")


@dataclass
class RuleResult(_DictMixin):
    """One acceptance rule: ``passed`` is ``None`` when the evidence is missing."""

    rule: str
    passed: bool | None
    threshold: str
    evidence: str


@dataclass
class ParameterUpdate(_DictMixin):
    """One updated model parameter (key path in the model file, SI unit)."""

    key: str
    initial: float
    final: float
    std: float
    lower: float
    upper: float
    at_bound: bool
    unit: str


@dataclass
class UpdateResult(_DictMixin):
    """Model updating: parameters, metrics before/after, convergence, the updated model.

    ``n_evaluations`` counts full evaluations (a prediction each); ``jacobian`` says how
    the Jacobian was computed, ``jacobian_info`` the local columns, their fallbacks to
    full evaluations and the single-speed solves they spent.
    """

    parameters: list[ParameterUpdate]
    before: dict[str, float]
    after: dict[str, float]
    converged: bool
    message: str
    n_evaluations: int
    updated_model_toml: str
    warnings: list[str] = field(default_factory=list)
    resonance_pairs_after: list[ResonancePair] = field(default_factory=list)
    range_pairs_after: list[RangePair] = field(default_factory=list)
    seconds_per_evaluation: float = float("nan")
    unbalance_fit_after: list[UnbalanceFit] = field(default_factory=list)
    jacobian: str = ""
    jacobian_info: dict[str, int] = field(default_factory=dict)


@dataclass
class CorrelationResult:
    """Everything :func:`rotorlab.correlate.correlate` found (see docs/correlation.md)."""

    measured_kind: str
    inputs: dict
    measured: OrderTrack | None
    predicted: OrderTrack
    measured_resonances: list[Resonance]
    predicted_resonances: list[Resonance]
    resonance_pairs: list[ResonancePair]
    measured_ranges: list[UnstableRange]
    predicted_ranges: list[UnstableRange]
    range_pairs: list[RangePair]
    curve_metrics: list[CurveMetrics]
    unbalance_fit: list[UnbalanceFit]
    speed_scale: SpeedScaleFit | None
    rules: list[RuleResult]
    update: UpdateResult | None
    campbell: Any | None
    warnings: list[str]
    notes: list[str]
    options: dict
    summary: dict = field(default_factory=dict)
    operating_margins: list[dict] = field(default_factory=list)
    runout_fit: list[RunoutFit] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict: every number of the correlation (what metrics.json holds).

        The order tracks themselves are not included (they are in the data frame).
        """
        out: dict[str, Any] = {}
        for f in fields(self):
            if f.name in ("measured", "predicted"):
                continue
            v = getattr(self, f.name)
            if f.name == "campbell" and v is not None:
                out["campbell"] = to_jsonable(v.to_dict())
                continue
            out[f.name] = to_jsonable(v)
        out["n_rows"] = {
            "measured": 0 if self.measured is None else len(self.measured),
            "predicted": len(self.predicted),
        }
        return out

    def to_dataframe(self) -> pd.DataFrame:
        """Measured and predicted order tracks in one table (``source`` column tells them
        apart; columns :data:`rotorlab.ordertrack.COLUMNS` then the extra columns)."""
        import pandas as pd

        frames = [self.predicted.to_dataframe()]
        if self.measured is not None:
            frames.insert(0, self.measured.to_dataframe())
        return pd.concat(frames, ignore_index=True, sort=False)

    def write_report(self, directory: str | Path, *, rrd: str | Path | None = None) -> Path:
        """Write report.html, metrics.json and the figures into ``directory`` (see
        :func:`rotorlab.report.write_report`); returns the report path."""
        from rotorlab.report import write_report

        return write_report(self, directory, rrd=rrd)
