"""The vehicle's own telemetry log: a MAVLink .tlog of every frame it received and sent.

Format as MAVProxy and pymavlink write it (``mavlogdump.py`` reads it): per frame an 8-byte
big-endian timestamp (microseconds since the Unix epoch) followed by the raw frame. Each start
makes a new numbered file, created exclusively, so no log is ever overwritten.
"""

import os
import struct
import time
from pathlib import Path

from vehicles.errors import VehicleConfigError

MAX_NUMBER = 99999
FLUSH_EVERY_S = 1.0


def default_dir() -> Path:
    """``$XDG_STATE_HOME/circumnav/tlogs`` (``~/.local/state/...``): logs are state, not config."""
    base = os.environ.get("XDG_STATE_HOME") or Path.home() / ".local" / "state"
    return Path(base) / "circumnav" / "tlogs"


class TlogWriter:
    """Append-only .tlog writer; ``record(frame)`` is cheap (buffered), flushed once a second."""

    def __init__(self, directory: str | Path, stem: str):
        directory = Path(directory)
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise VehicleConfigError(f"tlog directory {directory}: {exc.strerror or exc}") from None
        for number in range(1, MAX_NUMBER + 1):
            path = directory / f"{stem}-{number:04d}.tlog"
            try:
                fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                continue
            except OSError as exc:
                raise VehicleConfigError(f"tlog {path}: {exc.strerror or exc}") from None
            break
        else:
            raise VehicleConfigError(f"tlog directory {directory}: {MAX_NUMBER} logs of {stem} already")
        self.path = path
        self._file = os.fdopen(fd, "wb", buffering=1 << 16)
        self._flushed = time.monotonic()
        self.frames = 0

    def record(self, frame: bytes) -> None:
        if self._file is None:
            return
        self._file.write(struct.pack(">Q", int(time.time() * 1e6)))
        self._file.write(frame)
        self.frames += 1
        now = time.monotonic()
        if now - self._flushed >= FLUSH_EVERY_S:
            self._file.flush()
            self._flushed = now

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
