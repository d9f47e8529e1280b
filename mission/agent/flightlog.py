"""Per-aircraft logs, flushed line by line so a killed agent loses at most a moment.

- ``<dir>/aircraft-<id>.jsonl``: JSON lines. The first line is a header
  (``{"header": {...}}``); then one ``{"t": ...}`` record per control tick (own state, command,
  saturation, neighbour) and ``{"t": ..., "event": "..."}`` lines for every 'why'.
- ``<dir>/aircraft-<id>.tlog``: MAVLink telemetry log in the usual ground-station form (8-byte
  big-endian microseconds since the Unix epoch, then the raw MAVLink packet), readable by
  pymavlink's ``mavutil.mavlink_connection(path)`` and its tools (mavlogdump.py, MAVExplorer).
"""

from __future__ import annotations

import struct
import threading
import time
from pathlib import Path

import msgspec

TICK_FIELDS = (
    "t", "wall", "x", "y", "gamma", "speed", "u", "u_cmd", "u_dem", "bank", "sat", "out", "hops", "root",
    "nbr_t", "nbr_seq", "phase", "late", "skipped",
)  # fmt: skip

_encoder = msgspec.json.Encoder()


def log_paths(log_dir: Path, aircraft_id: int) -> tuple[Path, Path]:
    return Path(log_dir) / f"aircraft-{aircraft_id}.jsonl", Path(log_dir) / f"aircraft-{aircraft_id}.tlog"


class FlightLog:
    """JSON-lines flight log of one aircraft."""

    def __init__(self, path: Path, header: dict):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "wb", buffering=0)
        self._write({"header": header})

    def _write(self, obj) -> None:
        if self._fh is not None:
            self._fh.write(_encoder.encode(obj) + b"\n")

    def tick(self, record: dict) -> None:
        self._write(record)

    def event(self, t: float, text: str, **extra) -> None:
        self._write({"t": t, "event": text, **extra})

    def close(self) -> None:
        fh, self._fh = self._fh, None
        if fh is not None:
            fh.close()


class TlogWriter:
    """Raw MAVLink packets with their wall time stamps (the ``.tlog`` format)."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "wb", buffering=0)
        self._lock = threading.Lock()  # the link's receive thread and the control loop both write
        self.count = 0

    def write(self, msg) -> None:
        """Log one pymavlink message that was received or packed for sending."""
        fh = self._fh
        if fh is None:
            return
        buf = msg.get_msgbuf()
        if not buf:
            return
        with self._lock:
            fh.write(struct.pack(">Q", int(time.time() * 1e6)) + bytes(buf))
            self.count += 1

    def close(self) -> None:
        fh, self._fh = self._fh, None
        if fh is not None:
            fh.close()


def read_flight_log(path: Path) -> tuple[dict, list[dict], list[dict]]:
    """(header, tick records, event records) of a flight log; a torn last line is skipped."""
    header, ticks, events = {}, [], []
    with open(path, "rb") as fh:
        for line in fh:
            try:
                obj = msgspec.json.decode(line)
            except msgspec.DecodeError:
                continue  # the line being written when the agent was killed
            if "header" in obj:
                header = obj["header"]
            elif "event" in obj:
                events.append(obj)
            else:
                ticks.append(obj)
    return header, ticks, events
