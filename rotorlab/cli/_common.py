"""Argument helpers shared by subcommands (speed ranges, output options)."""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

#: Default largest number of speeds in an ``--rpm`` grid (``--max-speeds`` overrides it).
#: A Hill sweep costs ~0.01-1 s per speed and keeps every speed's eigenvalues (and, for the
#: Campbell diagram, its mode shapes): 10 000 speeds of a 50-DOF model are ~1 GB.
MAX_SPEEDS = 10_000

#: Options whose value may start with ``-`` followed by a digit (a negative number).
NUMERIC_OPTIONS = (
    "--rpm",
    "--mu-s",
    "--mu-b",
    "--speed-ratio",
    "--stiffness-ratio",
    "--damping",
    "--slow-roll",
    "--rpm-tol",
    "--max-frequency",
    "--growth-threshold",
)


def join_negative_values(argv: list[str]) -> list[str]:
    """``--rpm -100:1500:10`` -> ``--rpm=-100:1500:10`` for :data:`NUMERIC_OPTIONS`.

    argparse takes a value starting with ``-`` (other than a plain negative number) for
    an option and answers "expected one argument"; joined, the value reaches the
    option's own validation, which says what is wrong with it.
    """
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else ""
        if (
            a in NUMERIC_OPTIONS
            and len(nxt) > 1
            and nxt[0] == "-"
            and (nxt[1].isdigit() or nxt[1] == ".")
        ):
            out.append(f"{a}={nxt}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _grid_count(start: float, stop: float, step: float) -> int:
    return int(np.floor((stop - start) / step + 1e-9)) + 1


def parse_grid(
    text: str, *, example: str = "0:0.5:0.05", max_points: int | None = 1_000_000
) -> np.ndarray:
    """Parse ``START:STOP:STEP`` (STOP inclusive) or a comma list ``a,b,c`` of numbers.

    Raises
    ------
    argparse.ArgumentTypeError
        On malformed text, non-positive step, STOP < START, or more than ``max_points``
        values (checked before allocating).
    """
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3 or not np.all(np.isfinite(parts)):
                raise ValueError
            start, stop, step = parts
            if step <= 0 or stop < start:
                raise ValueError
            n = _grid_count(start, stop, step)
            if max_points is not None and n > max_points:
                raise argparse.ArgumentTypeError(
                    f"{text!r} has {n:,} values, more than {max_points:,}; use a larger STEP"
                )
            return start + step * np.arange(n)
        return np.array([float(p) for p in text.split(",")])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected START:STOP:STEP with STEP > 0 (e.g. {example}) or a comma list"
        ) from None


@dataclass(frozen=True)
class RpmGrid:
    """A validated ``--rpm`` grid, not yet allocated: ``n`` speeds [rpm]."""

    text: str
    n: int
    start: float
    stop: float
    step: float | None = None
    values: tuple[float, ...] | None = None

    def __repr__(self) -> str:
        return f"RpmGrid({self.text!r}, n={self.n})"

    def to_array(self, *, max_speeds: int | None = MAX_SPEEDS) -> np.ndarray:
        """The speeds [rpm]; refuses more than ``max_speeds`` before allocating.

        Raises
        ------
        argparse.ArgumentTypeError
            When the grid has more than ``max_speeds`` speeds.
        """
        if max_speeds is not None and self.n > max_speeds:
            raise argparse.ArgumentTypeError(
                f"--rpm {self.text!r} gives {self.n:,} speeds, more than the limit of "
                f"{max_speeds:,}: use a larger STEP, or raise the limit with --max-speeds N"
            )
        if self.values is not None:
            return np.array(self.values)
        return self.start + self.step * np.arange(self.n)


def rpm_grid(text: str) -> RpmGrid:
    """``--rpm``: ``START:STOP:STEP`` (rpm, STOP inclusive) or an increasing comma list, >= 0.

    Raises
    ------
    argparse.ArgumentTypeError
        On malformed text, non-positive step, STOP < START, a negative or non-finite
        speed, or a comma list that does not increase; the message names ``--rpm``.
    """
    head = f"--rpm {text!r}"
    usage = "START:STOP:STEP in rpm with 0 <= START <= STOP and STEP > 0 (e.g. 0:1500:10) or an increasing comma list (e.g. 300,600,900)"
    try:
        parts = [float(p) for p in text.split(":" if ":" in text else ",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{head}: not numbers; expected {usage}") from None
    if not np.all(np.isfinite(parts)):
        raise argparse.ArgumentTypeError(f"{head}: speeds must be finite; expected {usage}")
    if ":" in text:
        if len(parts) != 3:
            raise argparse.ArgumentTypeError(f"{head}: expected {usage}")
        start, stop, step = parts
        if start < 0:
            raise argparse.ArgumentTypeError(
                f"{head}: START is {start:g} rpm, but speeds are >= 0 rpm (the sense of "
                "rotation is part of the model); expected " + usage
            )
        if step <= 0:
            raise argparse.ArgumentTypeError(f"{head}: STEP must be > 0 rpm; expected {usage}")
        if stop < start:
            raise argparse.ArgumentTypeError(
                f"{head}: STOP {stop:g} rpm is below START {start:g} rpm; expected {usage}"
            )
        return RpmGrid(text, _grid_count(start, stop, step), start, stop, step)
    neg = [v for v in parts if v < 0]
    if neg:
        raise argparse.ArgumentTypeError(
            f"{head}: {neg[0]:g} rpm is negative, but speeds are >= 0 rpm; expected {usage}"
        )
    for a, b in zip(parts, parts[1:], strict=False):
        if b <= a:
            raise argparse.ArgumentTypeError(
                f"{head}: {b:g} rpm follows {a:g} rpm; list the speeds in increasing order, "
                "each once"
            )
    return RpmGrid(text, len(parts), parts[0], parts[-1], values=tuple(parts))


def parse_rpm_range(text: str, *, max_speeds: int | None = MAX_SPEEDS) -> np.ndarray:
    """Parse ``START:STOP:STEP`` (rpm, STOP inclusive) or a comma list ``a,b,c``; speeds >= 0.

    Raises
    ------
    argparse.ArgumentTypeError
        On malformed text, non-positive step, STOP < START, a negative speed, a comma
        list that does not increase, or more than ``max_speeds`` speeds.
    """
    return rpm_grid(text).to_array(max_speeds=max_speeds)


def max_speeds_arg(text: str) -> int:
    """``--max-speeds``: a positive integer."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"--max-speeds {text!r}: expected an integer >= 1")
    return n


def check_output_path(path: str, option: str) -> None:
    """Refuse an output path whose folder does not exist (nothing is created silently).

    Raises
    ------
    RotorlabError
        Naming the option, the path and the missing folder.
    """
    from pathlib import Path

    from rotorlab.errors import RotorlabError

    parent = Path(path).expanduser().parent
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise RotorlabError(
            f"the output folder {str(parent)!r} {what}; create it first or choose another path",
            path=path,
            key=option,
        )


def range_decimals(lo: float, hi: float) -> int:
    """Decimals that show a range's width ``hi - lo`` with two significant digits (>= 1 or 2).

    ``391.81428-391.81483`` rpm instead of ``391.81-391.81``.
    """
    import math

    width = hi - lo
    if not width > 0:
        return 2
    return min(9, max(2, 1 - math.floor(math.log10(width))))
