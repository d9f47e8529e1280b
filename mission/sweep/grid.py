"""Gain grid specs ``A:B:N`` (N values from A to B inclusive, evenly spaced)."""

import math

import numpy as np

from mission.errors import MissionError

MAX_POINTS = 200  # per axis: a 200 x 200 grid is already 40 000 cells times the scenes


class SweepError(MissionError):
    """A sweep was asked for something it cannot do (bad grid spec, nothing left to fly)."""


def parse_grid(text: str, name: str) -> np.ndarray:
    """``"A:B:N"`` -> the N gains ``linspace(A, B, N)`` (1/s). ``name`` is the flag, for messages.

    Gains must be finite and > 0 (the follower law needs C1 > 0 to lock headings), A <= B,
    and N = 1 only with A == B.
    """
    parts = text.split(":")
    if len(parts) != 3:
        raise SweepError(f"{name} {text!r}: expected A:B:N (from A to B in N steps), e.g. 0.2:3:15")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise SweepError(f"{name} {text!r}: A and B must be numbers") from None
    try:
        n = int(parts[2])
    except ValueError:
        raise SweepError(f"{name} {text!r}: N must be a whole number of grid points") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise SweepError(f"{name} {text!r}: A and B must be finite")
    if lo <= 0:
        raise SweepError(f"{name} {text!r}: gains must be > 0")
    if hi < lo:
        raise SweepError(f"{name} {text!r}: B must be >= A")
    if not 1 <= n <= MAX_POINTS:
        raise SweepError(f"{name} {text!r}: N must be between 1 and {MAX_POINTS}")
    if n == 1 and hi != lo:
        raise SweepError(f"{name} {text!r}: N = 1 needs A == B")
    if n > 1 and hi == lo:
        raise SweepError(f"{name} {text!r}: N > 1 needs B > A")
    return np.linspace(lo, hi, n)
