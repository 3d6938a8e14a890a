"""The report renders in a real browser: headless Chromium screenshots report.html
(analysis/screenshot_report.py, the same script CI runs) and the image shows the page."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rotorlab.report import write_report

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = Path("/usr/bin/chromium")

pytestmark = [
    pytest.mark.skipif(
        not CHROMIUM.is_file(),
        reason="/usr/bin/chromium not installed (Debian package 'chromium'; .ci/run installs "
        "it when apt-get is available)",
    ),
    pytest.mark.slow,  # a browser start: 5-15 s
]


@pytest.mark.slow  # 14 s on a loaded 2-core machine
def test_report_renders_in_headless_chromium(tmp_path, make_result):
    from matplotlib.image import imread

    rep = write_report(make_result(), tmp_path / "rep")
    shot = tmp_path / "shot.png"
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "analysis" / "screenshot_report.py"),
            str(rep),
            "--out",
            str(shot),
            "--window-size",
            "1400,4000",
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0, proc.stderr
    img = imread(shot)[..., :3]
    assert img.shape[:2] == (4000, 1400)
    # The page is rendered: the top band (title, verdict) has dark text pixels, and the
    # predicted curves' matplotlib red (214, 39, 40), which only the embedded figures use
    # (the page's own red is #a30000), appears: 4544 such pixels measured in a
    # 1400x4000 shot; a page whose images did not load has none.
    top = img[:300]
    assert (top.mean(axis=2) < 0.3).mean() > 0.002
    red = np.abs(img - np.array([214, 39, 40]) / 255.0).max(axis=2) < 0.1
    assert red.sum() > 500, "no figure pixels: embedded images not rendered"
    assert np.unique((img[::7, ::7] * 255).astype(np.uint8).reshape(-1, 3), axis=0).shape[0] > 50
