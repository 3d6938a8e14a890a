"""Render a correlation report (report.html) to a PNG in headless Chromium.

    python analysis/screenshot_report.py REPORT_DIR_OR_HTML [--out shot.png]
        [--window-size 1400,4000] [--chromium /usr/bin/chromium] [--timeout 120]

This is the browser check of the report: the page must render in a real browser
from its own file alone (figures embedded, no network). Chromium runs headless,
sandbox off (CI containers run as root), with a throw-away profile and every
background network feature disabled. The script checks that Chromium wrote a PNG of
the requested size that is not one flat colour, prints its path and size, and exits
non-zero with a one-line reason otherwise.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

DEFAULT_CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


def find_chromium(path: str | None = None) -> str | None:
    """The Chromium executable: ``path`` if given and present, else /usr/bin/chromium or PATH."""
    for cand in (
        path,
        DEFAULT_CHROMIUM,
        shutil.which("chromium"),
        shutil.which("chromium-browser"),
    ):
        if cand and Path(cand).is_file():
            return str(cand)
    return None


def screenshot(
    html: str | Path,
    out: str | Path,
    *,
    window_size: tuple[int, int] = (1400, 4000),
    chromium: str | None = None,
    timeout_s: float = 120.0,
) -> Path:
    """Screenshot ``html`` (a report.html or its folder) into the PNG ``out``.

    Raises
    ------
    FileNotFoundError
        No report.html, or no Chromium executable.
    RuntimeError
        Chromium failed, timed out, or wrote no (or a blank) PNG.
    """
    html = Path(html)
    if html.is_dir():
        html = html / "report.html"
    if not html.is_file():
        raise FileNotFoundError(f"{html}: no such report file")
    exe = find_chromium(chromium)
    if exe is None:
        raise FileNotFoundError(
            f"no Chromium executable ({chromium or DEFAULT_CHROMIUM}); install the Debian "
            "package 'chromium'"
        )
    out = Path(out).absolute()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp_out = out.with_name(f".{out.name}.tmp.png")
    with tempfile.TemporaryDirectory(prefix="rotorlab-chromium-") as profile:
        cmd = [
            exe,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--screenshot={tmp_out}",
            f"--window-size={window_size[0]},{window_size[1]}",
            html.absolute().as_uri(),
        ]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
        except subprocess.TimeoutExpired:
            tmp_out.unlink(missing_ok=True)
            raise RuntimeError(f"chromium did not finish within {timeout_s:.0f} s") from None
    if proc.returncode != 0 or not tmp_out.is_file():
        tail = (proc.stderr or "").strip().splitlines()[-3:]
        tmp_out.unlink(missing_ok=True)
        raise RuntimeError(f"chromium exited {proc.returncode} without a screenshot: {tail}")
    _check_png(tmp_out, window_size)
    tmp_out.replace(out)
    return out


def _check_png(path: Path, window_size: tuple[int, int]) -> None:
    """The PNG has the window's size and is not one flat colour (page rendered)."""
    from matplotlib.image import imread

    img = imread(path)
    h, w = img.shape[:2]
    if (w, h) != tuple(window_size):
        raise RuntimeError(f"{path}: screenshot is {w}x{h}, expected {window_size}")
    if float(img[..., :3].std()) < 1e-3:
        path.unlink(missing_ok=True)
        raise RuntimeError(f"{path}: screenshot is blank (one colour)")


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--window-size {text!r}: expected W,H e.g. 1400,4000"
        ) from None
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"--window-size {text!r}: W and H must be > 0")
    return w, h


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("report", help="report folder or its report.html")
    p.add_argument("--out", default=None, help="PNG to write (default: REPORT_DIR/screenshot.png)")
    p.add_argument("--window-size", type=_size, default=(1400, 4000), metavar="W,H")
    p.add_argument(
        "--chromium", default=None, help=f"Chromium executable (default {DEFAULT_CHROMIUM})"
    )
    p.add_argument("--timeout", type=float, default=120.0, metavar="S")
    args = p.parse_args(argv)
    src = Path(args.report)
    out = args.out or ((src if src.is_dir() else src.parent) / "screenshot.png")
    try:
        path = screenshot(
            src, out, window_size=args.window_size, chromium=args.chromium, timeout_s=args.timeout
        )
    except (FileNotFoundError, RuntimeError) as exc:
        print(f"screenshot_report: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path} ({args.window_size[0]}x{args.window_size[1]} px)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
