import subprocess
import sys

import numpy as np
import pytest

from rotorlab.cli import main
from rotorlab.cli._common import parse_rpm_range


def test_help_exits_cleanly(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "rotorlab" in capsys.readouterr().out


def test_rpm_range_inclusive():
    np.testing.assert_allclose(parse_rpm_range("0:100:25"), [0, 25, 50, 75, 100])
    np.testing.assert_allclose(parse_rpm_range("10,20"), [10, 20])


@pytest.mark.parametrize("bad", ["0:100", "100:0:10", "0:100:-1", "a:b:c"])
def test_rpm_range_errors(bad):
    import argparse

    with pytest.raises(argparse.ArgumentTypeError, match="rpm"):
        parse_rpm_range(bad)


def test_import_is_light():
    code = (
        "import sys, rotorlab, rotorlab.cli, rotorlab.model; "
        "bad=[m for m in ('matplotlib','pandas','rerun') if m in sys.modules]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_parse_grid_allows_negative_values_and_names_the_expectation():
    import argparse

    from rotorlab.cli._common import parse_grid

    np.testing.assert_allclose(parse_grid("-0.5:0.5:0.5"), [-0.5, 0.0, 0.5])
    with pytest.raises(argparse.ArgumentTypeError, match="STEP > 0"):
        parse_grid("0:1:0")
    with pytest.raises(argparse.ArgumentTypeError, match="rpm"):
        parse_rpm_range("-10:100:10")  # START < 0 is not a speed
