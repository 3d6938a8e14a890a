"""rotorlab.correlate: measured vs predicted order tracks, resonances and unstable ranges.

``rotorlab.correlate.correlate(model=..., recording=... | test_log=... | track=...)``
returns a :class:`~rotorlab.correlate.result.CorrelationResult`; the package itself is
callable, so ``rotorlab.correlate(...)`` does the same. See docs/correlation.md.
"""

from __future__ import annotations

import sys
import types
from typing import Any

from rotorlab._lazy import lazy_attributes

# ``predict`` is both a submodule and its function: import the function eagerly, otherwise
# the first ``import rotorlab.correlate.predict`` would bind the *module* to this name
from rotorlab.correlate.predict import predict as predict  # noqa: E402

_LAZY: dict[str, str] = {
    "correlate": "rotorlab.correlate.core:correlate",
    "Prediction": "rotorlab.correlate.predict:Prediction",
    "CorrelationInputError": "rotorlab.correlate.predict_inputs:CorrelationInputError",
    "load_test_log": "rotorlab.correlate.testlog:load_test_log",
    "TestLog": "rotorlab.correlate.testlog:TestLog",
    "TestLogError": "rotorlab.correlate.testlog:TestLogError",
    "CorrelationResult": "rotorlab.correlate.result:CorrelationResult",
    "Thresholds": "rotorlab.correlate.rules:Thresholds",
    "update_model": "rotorlab.correlate.update:update_model",
    "correlate_many": "rotorlab.correlate.campaign:correlate_many",
    "CorrelationCampaign": "rotorlab.correlate.campaign:CorrelationCampaign",
}

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())


class _CallableModule(types.ModuleType):
    """``rotorlab.correlate(...)`` is ``rotorlab.correlate.correlate(...)``."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        from rotorlab.correlate.core import correlate

        return correlate(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
