"""Correlation reports: a self-contained HTML page, metrics.json and the figures.

:func:`write_report` is the entry point (also reached as
``CorrelationResult.write_report``). jinja2 and matplotlib are imported only when a
report is written.
"""

from rotorlab.report.writer import (
    METRICS_SCHEMA,
    METRICS_SCHEMA_VERSION,
    ReportError,
    metrics_dict,
    write_report,
)

__all__ = [
    "METRICS_SCHEMA",
    "METRICS_SCHEMA_VERSION",
    "ReportError",
    "metrics_dict",
    "write_report",
]
