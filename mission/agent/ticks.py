"""Which control tick a telemetry sample runs: the agent's rule, shared with the log reader
(``mission report`` replays it to tell a skipped tick from a missing log line). Pure.

Ticks are due on the grid k / rate. A sample at vehicle time t belongs to tick
floor(t * rate + TICK_PHASE): one within a quarter period before a tick counts for it. Telemetry
does not come on that grid: a 20 Hz stream on a 50 Hz physics step arrives 40 and 60 ms apart,
and in half the phases the two samples 40 ms apart fall into one tick's window; taking only the
first then runs every other tick (10 Hz control, a skip each time). So a sample that falls into
the window of the tick just run, at least 3/4 of a period after the sample that ran it and no
more than half a period before the next tick's grid time, runs the next tick instead; any other
sample in that window is an extra one and runs nothing. Ticks never run more than half a period
ahead of the grid, and faster telemetry still gives exactly one tick a period.
"""

from __future__ import annotations

import math
from typing import overload

TICK_PHASE = 0.25  # a sample within a quarter period before a tick counts for that tick
EARLY = 0.5  # a sample may run the next tick this many periods before its grid time at most
MIN_GAP = 0.75  # ... and only this many periods after the sample that ran the previous tick


@overload
def next_tick(previous: None, previous_t: None, t: float, rate_hz: float) -> int: ...


@overload
def next_tick(previous: int | None, previous_t: float | None, t: float, rate_hz: float) -> int | None: ...


def next_tick(previous: int | None, previous_t: float | None, t: float, rate_hz: float) -> int | None:
    """The tick a sample at vehicle time ``t`` runs, after tick ``previous`` ran on the sample
    at ``previous_t`` (None, None: the first sample); None if it runs no tick (between ticks)."""
    x = t * rate_hz + TICK_PHASE
    k = math.floor(x)
    if previous is None or previous_t is None or k > previous:  # both None, or both given
        return k
    early_enough = x - previous >= 1.0 + TICK_PHASE - EARLY
    if k == previous and early_enough and (t - previous_t) * rate_hz >= MIN_GAP:
        return previous + 1
    return None
