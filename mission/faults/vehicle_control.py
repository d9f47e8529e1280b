"""The fault channel into a `mission vehicle` process (``--control-stdin``): one line per
change, ``rc ID lost`` or ``rc ID ok``, sets aircraft ID's emulated RC receiver link (the
``set_rc_link`` hook: lost -> ArduPlane's THR_FAILSAFE/FS_SHORT_ACTN/FS_LONG_ACTN, PX4's
NAV_RCL_ACT). `mission swarm` writes them for its ``rc-loss`` fault; an operator can type them.

A line that is not one of these is said on stderr, once per line, and the vehicle flies on.
"""

from __future__ import annotations

import sys
import threading
from typing import IO

from mission.errors import MissionError

RC_LOST, RC_OK = "lost", "ok"


class ControlError(MissionError):
    """A control line is malformed or names an aircraft this process does not serve."""


def rc_line(aircraft_id: int, ok: bool) -> str:
    return f"rc {aircraft_id} {RC_OK if ok else RC_LOST}"


def parse_line(line: str, ids) -> tuple[int, bool]:
    """``"rc 3 lost"`` -> ``(3, False)``; ControlError naming the problem otherwise."""
    words = line.split()
    if len(words) != 3 or words[0] != "rc" or words[2] not in (RC_LOST, RC_OK):
        raise ControlError(f"control line {line.strip()!r}: expected 'rc ID lost' or 'rc ID ok'")
    try:
        aircraft = int(words[1])
    except ValueError:
        raise ControlError(f"control line {line.strip()!r}: aircraft id {words[1]!r} is not an integer") from None
    if aircraft not in ids:
        raise ControlError(f"control line {line.strip()!r}: this process serves aircraft {sorted(ids)} only")
    return aircraft, words[2] == RC_OK


def serve(stream: IO[str], endpoints: dict, stop: threading.Event) -> threading.Thread:
    """Read control lines from ``stream`` in a daemon thread until EOF or ``stop``; each sets
    the named endpoint's RC link (``endpoints``: id -> endpoint)."""

    def loop() -> None:
        for line in stream:
            if stop.is_set():
                return
            if not line.strip():
                continue
            try:
                aircraft, ok = parse_line(line, endpoints)
            except ControlError as e:
                print(f"mission vehicle: {e}", file=sys.stderr, flush=True)
                continue
            endpoints[aircraft].set_rc_link(ok)
            print(f"mission vehicle: system {aircraft} RC link {'ok' if ok else 'lost'}", file=sys.stderr, flush=True)

    thread = threading.Thread(target=loop, name="vehicle-control", daemon=True)
    thread.start()
    return thread
