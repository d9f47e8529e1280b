"""MAVLink telemetry logs (``.tlog``), stamped on the vehicle's clock: the one writer for all logs.

Format as MAVProxy and pymavlink write it (``mavlogdump.py``, ``mavsummarize.py`` and
``mavutil.mavlink_connection(path)`` read it): per frame an 8-byte big-endian timestamp
(microseconds since the Unix epoch) followed by the raw frame.

The stamp is the *vehicle's* time, ``epoch + vehicle seconds``: the Unix time the flight's clock
started plus the simulated (or autopilot) time since, the same clock as the frames' own
``time_boot_ms`` and SYSTEM_TIME's ``time_unix_usec``. A flight at ``--time-scale 2`` is then
120 s long in its log, as in its ``time_boot_ms``, not the 60 s of wall time it took, and the
vehicle's and the agent's logs of one flight line up. Without a clock the wall clock is used.

Names: ``<role>-<id>-<n>.tlog`` for every log (``role`` ``vehicle``: the simulated vehicle's own,
``agent``: the agent's side of its link; ``n`` = 1, 2, ... per start), each file created
exclusively so no log is ever overwritten.
"""

from __future__ import annotations

import os
import re
import struct
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path

from vehicles.errors import VehicleConfigError

MAX_NUMBER = 99999
FLUSH_EVERY_S = 1.0
ROLES = ("vehicle", "agent")
_STAMP = struct.Struct(">Q")  # a record's prefix: microseconds since the Unix epoch
_NAME = re.compile(r"^(?P<role>[a-z]+)-(?P<id>\d+)-(?P<n>\d+)\.tlog$")


def default_dir() -> Path:
    """``$XDG_STATE_HOME/circumnav/tlogs`` (``~/.local/state/...``): logs are state, not config."""
    base = os.environ.get("XDG_STATE_HOME") or Path.home() / ".local" / "state"
    return Path(base) / "circumnav" / "tlogs"


def tlog_name(role: str, system_id: int, number: int) -> str:
    """``<role>-<id>-<n>.tlog``, the one naming scheme of every .tlog the stack writes."""
    if role not in ROLES:
        raise ValueError(f"tlog role {role!r}: expected one of {ROLES}")
    return f"{role}-{system_id}-{number}.tlog"


def parse_tlog_name(name: str) -> tuple[str, int, int] | None:
    """(role, id, n) of a name :func:`tlog_name` made, else None."""
    m = _NAME.match(name)
    return (m.group("role"), int(m.group("id")), int(m.group("n"))) if m else None


class VehicleClock:
    """The stamp source: ``epoch_s`` (Unix s when the vehicle's clock read 0) + ``vehicle_s()``.

    ``vehicle_s`` is read on every record (from any thread), so it must be cheap.
    ``epoch_s`` may be corrected later (``set_epoch``), e.g. once the vehicle says when it booted.
    """

    def __init__(self, vehicle_s: Callable[[], float], epoch_s: float | None = None):
        self.vehicle_s = vehicle_s
        self.epoch_s = time.time() - vehicle_s() if epoch_s is None else float(epoch_s)

    def set_epoch(self, epoch_s: float) -> None:
        self.epoch_s = float(epoch_s)

    def now_us(self) -> int:
        return int((self.epoch_s + self.vehicle_s()) * 1e6)


class TlogWriter:
    """Append-only .tlog at ``path`` (created exclusively), stamped by ``clock`` (wall if None).

    ``buffered``: frames collect in a 64 KiB buffer flushed once a second (the vehicle's side:
    many frames, cheap), else every record is one unbuffered ``write()`` that reaches the kernel
    at once (the agent's side: a ``kill -9`` loses nothing written). Thread-safe.
    """

    def __init__(
        self,
        path: str | Path,
        clock: VehicleClock | None = None,
        buffered: bool = True,
        before_close: Callable[[TlogWriter], None] | None = None,
    ):
        self.path = Path(path)
        self._before_close = before_close  # e.g. leave a periodic fsync before the file closes
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            raise
        except OSError as exc:
            raise VehicleConfigError(f"tlog {self.path}: {exc.strerror or exc}") from None
        self.clock = clock
        self._file = os.fdopen(fd, "wb", buffering=(1 << 16) if buffered else 0)
        self._buffered = buffered
        self._lock = threading.Lock()  # a link's receive thread and its sender both record
        self._flushed = time.monotonic()
        self.frames = 0

    @classmethod
    def numbered(
        cls, directory: str | Path, role: str, system_id: int, clock: VehicleClock | None = None, **kwargs
    ) -> TlogWriter:
        """The next free ``<role>-<id>-<n>.tlog`` in ``directory``."""
        directory = Path(directory)
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise VehicleConfigError(f"tlog directory {directory}: {exc.strerror or exc}") from None
        for number in range(1, MAX_NUMBER + 1):
            try:
                return cls(directory / tlog_name(role, system_id, number), clock, **kwargs)
            except FileExistsError:
                continue
        raise VehicleConfigError(f"tlog directory {directory}: {MAX_NUMBER} logs of {role} {system_id} already")

    def stamp_us(self) -> int:
        return self.clock.now_us() if self.clock is not None else int(time.time() * 1e6)

    def record(self, frame: bytes) -> None:
        """One raw frame."""
        self.record_many((frame,))

    def record_many(self, frames: Iterable[bytes]) -> None:
        """Frames that arrived (or left) together: one stamp, one ``write()``."""
        stamp = _STAMP.pack(self.stamp_us())
        records = [stamp + bytes(f) for f in frames if f]
        if not records:
            return
        with self._lock:
            if self._file is None:
                return
            self._file.write(b"".join(records))
            self.frames += len(records)
            if self._buffered:
                now = time.monotonic()
                if now - self._flushed >= FLUSH_EVERY_S:
                    self._file.flush()
                    self._flushed = now

    def write(self, msg) -> None:
        """One pymavlink message that was received or packed for sending."""
        self.write_many((msg,))

    def write_many(self, msgs) -> None:
        """pymavlink messages that arrived together (one datagram)."""
        self.record_many([m.get_msgbuf() for m in msgs])

    @property
    def file(self):
        """The open file object (None once closed)."""
        return self._file

    def close(self) -> None:
        if self._file is not None and self._before_close is not None:
            self._before_close(self)
        with self._lock:
            fh, self._file = self._file, None
        if fh is not None:
            fh.flush()
            os.fsync(fh.fileno())
            fh.close()
