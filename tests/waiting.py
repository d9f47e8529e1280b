"""One way for a test to wait: poll a condition until it holds, never sleep-and-hope."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")


def wait_for(
    predicate: Callable[[], T],
    timeout_s: float,
    what: str | Callable[[], str] = "the condition",
    period_s: float = 0.01,
) -> T:
    """Call ``predicate()`` every ``period_s`` until it returns something truthy, and return that.

    After ``timeout_s`` an AssertionError says what was awaited: ``what``, a text or a callable
    giving one at that moment (say, the state that was seen instead).
    """
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            text = what() if callable(what) else what
            raise AssertionError(f"timed out after {timeout_s:g} s waiting for {text}")
        time.sleep(period_s)
