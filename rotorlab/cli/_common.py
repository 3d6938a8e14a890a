"""Argument helpers shared by subcommands (speed ranges, output options)."""

from __future__ import annotations

import argparse

import numpy as np


def parse_grid(text: str, *, example: str = "0:0.5:0.05") -> np.ndarray:
    """Parse ``START:STOP:STEP`` (STOP inclusive) or a comma list ``a,b,c`` of numbers.

    Raises
    ------
    argparse.ArgumentTypeError
        On malformed text, non-positive step, or STOP < START.
    """
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3 or parts[2] <= 0 or parts[1] < parts[0]:
                raise ValueError
            start, stop, step = parts
            n = int(np.floor((stop - start) / step + 1e-9)) + 1
            return start + step * np.arange(n)
        return np.array([float(p) for p in text.split(",")])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected START:STOP:STEP with STEP > 0 (e.g. {example}) or a comma list"
        ) from None


def parse_rpm_range(text: str) -> np.ndarray:
    """Parse ``START:STOP:STEP`` (rpm, STOP inclusive) or a comma list ``a,b,c``; speeds >= 0.

    Raises
    ------
    argparse.ArgumentTypeError
        On malformed text, non-positive step, STOP < START or a negative speed.
    """
    try:
        values = parse_grid(text, example="0:1500:10")
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(
            f"--rpm {text!r}: need START:STOP:STEP in rpm with 0 <= START <= STOP and STEP > 0 "
            "(e.g. 0:1500:10) or a comma list"
        ) from None
    if np.any(values < 0):
        raise argparse.ArgumentTypeError(f"--rpm {text!r}: speeds must be >= 0 rpm")
    return values
