"""Log writes that never take an aircraft down (docs/guides/safety.md#logs-and-a-full-disk).

A full disk (ENOSPC), a failing one (EIO), a quota or a read-only remount is a reason to lose log
records, never to stop flying. :class:`GuardedWriter` writes whole records to a file and:

- finishes short writes (``write()`` may take part of a record: the rest is written after it);
- on an ``OSError`` says so once (a warning naming the file and the error), counts every record
  it then drops, and tries again after a pause that doubles from ``RETRY_FIRST_S`` to
  ``RETRY_MAX_S`` (bounded: a dead disk costs one failed ``write()`` per half minute, not one per
  record); the first write that succeeds again ends the outage (``on_recovered`` is told how
  many records were dropped, so the log itself can say so);
- after a record was cut in the middle, a line-oriented log (``lines=True``) starts the next
  one on a fresh line, so only that one line is torn.

Thread-safe: a link's receive thread and its sender may share one writer.
"""

from __future__ import annotations

import logging
import os
import threading
import time
from collections.abc import Callable

RETRY_FIRST_S = 1.0
RETRY_MAX_S = 30.0

_log = logging.getLogger("circumnav.logs")


class GuardedWriter:
    """Whole records to ``fh`` (a binary file object); :meth:`write` returns whether it was kept."""

    def __init__(
        self,
        fh,
        path,
        lines: bool = False,
        on_recovered: Callable[[int, str], None] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.fh = fh
        self.path = path
        self.lines = lines
        self.on_recovered = on_recovered  # (records dropped in the outage, why): may write() itself
        self.clock = clock
        self.written = 0  # records kept
        self.dropped = 0  # records lost, over the file's life
        self.first_error: str | None = None  # why the first outage began ("No space left on device")
        self._outage_dropped = 0
        self._retry_at: float | None = None  # None: not failing
        self._delay = RETRY_FIRST_S
        self._torn = False  # the last record was cut: a line-oriented log starts a fresh line
        self._said = False
        self._lock = threading.RLock()  # re-entrant: on_recovered writes its own record

    @property
    def failing(self) -> bool:
        return self._retry_at is not None

    def write(self, record: bytes, force: bool = False) -> bool:
        """Write ``record`` whole, or drop it (counted). ``force``: try even during the pause
        (the file's last record, at close)."""
        with self._lock:
            if self.fh is None:
                return False
            if self._retry_at is not None and not force and self.clock() < self._retry_at:
                self._drop()
                return False
            data = (b"\n" + record) if (self._torn and self.lines) else record
            try:
                self._write_all(data)
            except OSError as exc:
                self._fail(exc)
                self._drop()
                return False
            except ValueError:  # closed under us (the file is being shut): nothing to write to
                self._drop()
                return False
            self._torn = False
            self.written += 1
            if self._retry_at is not None:
                self._recover()
            return True

    def _write_all(self, data: bytes) -> None:
        view = memoryview(data)
        done = 0
        while done < len(view):
            try:
                n = self.fh.write(view[done:])
            except OSError:
                self._torn = self._torn or done > 0
                raise
            if not n:  # no progress (None on a non-blocking file, 0 at a hard limit): a failure
                self._torn = self._torn or done > 0
                raise OSError(28, "write made no progress")
            done += n

    def _drop(self) -> None:
        self.dropped += 1
        self._outage_dropped += 1

    def _fail(self, exc: OSError) -> None:
        why = exc.strerror or str(exc)
        if self._retry_at is None:
            self._delay = RETRY_FIRST_S
        else:
            self._delay = min(RETRY_MAX_S, self._delay * 2)
        self._retry_at = self.clock() + self._delay
        if self.first_error is None:
            self.first_error = why
        if not self._said:
            self._said = True
            _log.warning(
                "log %s: write failed (%s): flying on, dropping log records and retrying every %g-%g s",
                self.path,
                why,
                RETRY_FIRST_S,
                RETRY_MAX_S,
            )

    def _recover(self) -> None:
        lost, self._outage_dropped = self._outage_dropped, 0
        self._retry_at, self._delay = None, RETRY_FIRST_S
        _log.warning("log %s: writable again after dropping %d records", self.path, lost)
        if self.on_recovered is not None and lost:
            self.on_recovered(lost, self.first_error or "write failed")

    def flush(self) -> bool:
        """Flush a buffered file's buffer, guarded like a write."""
        with self._lock:
            if self.fh is None:
                return False
            try:
                self.fh.flush()
            except OSError as exc:
                self._fail(exc)
                return False
            except ValueError:
                return False
            return True

    def sync(self) -> bool:
        """fsync, guarded like a write (a failing disk is counted, not raised)."""
        with self._lock:
            if self.fh is None:
                return False
            try:
                self.fh.flush()
                os.fsync(self.fh.fileno())
            except OSError as exc:
                self._fail(exc)
                return False
            except ValueError:
                return False
            return True

    def close(self) -> None:
        """Sync and close the file; errors are counted and said, never raised."""
        with self._lock:
            fh, self.fh = self.fh, None
        if fh is None:
            return
        try:
            fh.flush()
            os.fsync(fh.fileno())
        except (OSError, ValueError) as exc:
            if isinstance(exc, OSError):
                self._fail(exc)
        try:
            fh.close()
        except OSError as exc:  # a buffered file's last flush
            self._fail(exc)
        if self.dropped:
            _log.error("log %s: incomplete, %d records dropped (%s)", self.path, self.dropped, self.first_error)
