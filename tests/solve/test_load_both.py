"""``load="both"`` on a model without gravity: the same clear error from every method.

Before, the constant-coefficient method raised while Hill silently dropped the missing load.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from rotorlab.errors import SolverError
from rotorlab.model import load_model
from rotorlab.solve import response_sweep
from rotorlab.units import RPM_TO_RAD_S

MODELS = Path(__file__).resolve().parents[2] / "analysis" / "models"


def _without_gravity(name: str, tmp_path: Path) -> Path:
    text = (MODELS / name).read_text()
    head, _, _ = text.partition("[gravity]")
    out = tmp_path / name
    out.write_text(head)
    return out


@pytest.mark.parametrize(
    ("name", "method"), [("laval2dof_rigid.toml", "constant"), ("laval2dof_aniso.toml", "hill")]
)
def test_both_without_gravity_is_an_error_for_every_method(tmp_path, name, method):
    model = load_model(_without_gravity(name, tmp_path))
    speeds = [300 * RPM_TO_RAD_S, 400 * RPM_TO_RAD_S]
    with pytest.raises(SolverError, match="no 'gravity' load"):
        response_sweep(model, speeds, load="both", method=method, flag_unstable=False)
    # the load the model has still works with the same method
    res = response_sweep(model, speeds, load="unbalance", method=method, flag_unstable=False)
    assert all(abs(x).max() > 0 for x in res.probe_orders["disk_y"].values() if x.size)
