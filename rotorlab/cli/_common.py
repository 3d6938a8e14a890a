"""Argument helpers shared by subcommands (speed ranges, output options)."""

from __future__ import annotations

import argparse

import numpy as np


def parse_rpm_range(text: str) -> np.ndarray:
    """Parse ``START:STOP:STEP`` (rpm, STOP inclusive) or a comma list ``a,b,c``.

    Raises
    ------
    argparse.ArgumentTypeError
        On malformed text, non-positive step, or STOP < START.
    """
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if step <= 0 or stop < start or start < 0:
                raise argparse.ArgumentTypeError(
                    f"--rpm {text!r}: need 0 <= START <= STOP and STEP > 0 (rpm)"
                )
            n = int(np.floor((stop - start) / step + 1e-9)) + 1
            return start + step * np.arange(n)
        values = np.array([float(p) for p in text.split(",")])
        if np.any(values < 0):
            raise argparse.ArgumentTypeError(f"--rpm {text!r}: speeds must be >= 0 rpm")
        return values
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--rpm {text!r}: expected START:STOP:STEP in rpm (e.g. 0:1500:10) or a comma list"
        ) from None
