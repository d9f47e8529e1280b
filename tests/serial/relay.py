"""A serial cable in a thread: two pseudo-terminals joined at a UART's pace, unpluggable.

Each end is a pty pair whose slave sits behind a stable symlink (``relay.path("agent")``), so
the programs under test open it like ``/dev/serial/by-id/...``. A pty ignores the baud rate,
so the relay enforces it: each direction forwards at most ``baud / 10`` bytes per second (8N1)
from a bounded queue (a radio's buffer); bytes beyond the queue are dropped and counted, as a
radio does. ``unplug(end)`` closes that pty and removes its symlink (the device node vanishes,
the program's reads fail as on a USB unplug); ``replug(end)`` makes a new pty at the same path.
``garble`` replaces every byte (what a baud mismatch looks like to the receiver).
"""

import os
import select
import threading
import time
import tty
from dataclasses import dataclass, field
from pathlib import Path

QUEUE_BYTES = 4096  # per direction, like a SiK radio's serial buffer
BURST_S = 0.02  # unused line time carried over at most this long (a loaded loop must not lose the rate)


@dataclass
class Direction:
    queue: bytearray = field(default_factory=bytearray)
    tokens: float = 0.0
    forwarded: int = 0  # bytes delivered
    dropped: int = 0  # bytes lost to a full queue or an unplugged end
    max_queue: int = 0


class PtyRelay:
    def __init__(self, directory: Path, baud: int, ends=("agent", "vehicle")):
        self.directory = Path(directory)
        self.baud = baud
        self.rate_Bps = baud / 10.0
        self.ends = tuple(ends)
        self.garble = False
        self._masters: dict[str, int | None] = {}
        self._slaves: dict[str, int | None] = {}
        self._lock = threading.Lock()
        # "agent->vehicle" and "vehicle->agent"
        a, b = self.ends
        self.directions = {(a, b): Direction(), (b, a): Direction()}
        for end in self.ends:
            self.replug(end)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="pty-relay", daemon=True)
        self._thread.start()

    def path(self, end: str) -> str:
        return str(self.directory / f"tty-{end}")

    def url(self, end: str, form: str = "serial") -> str:
        return f"serial:{self.path(end)}:{self.baud}" if form == "serial" else f"{self.path(end)},{self.baud}"

    # --- plugging -------------------------------------------------------------------------
    def unplug(self, end: str) -> None:
        with self._lock:
            os.unlink(self.path(end))
            for fds in (self._masters, self._slaves):
                fd = fds.pop(end, None)
                if fd is not None:
                    os.close(fd)

    def replug(self, end: str) -> None:
        master, slave = os.openpty()
        tty.setraw(slave)  # no echo or line editing even before the program configures it
        os.set_blocking(master, False)
        link = self.path(end) + ".new"
        os.symlink(os.ttyname(slave), link)
        with self._lock:
            os.replace(link, self.path(end))
            # The relay keeps the slave open too: a master whose slave nobody holds reads EIO.
            self._masters[end], self._slaves[end] = master, slave

    def plugged(self, end: str) -> bool:
        return end in self._masters

    # --- counting -------------------------------------------------------------------------
    def snapshot(self) -> dict[tuple[str, str], int]:
        with self._lock:
            return {key: d.forwarded for key, d in self.directions.items()}

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        with self._lock:
            for fds in (self._masters, self._slaves):
                for fd in fds.values():
                    os.close(fd)
                fds.clear()
        for end in self.ends:
            try:
                os.unlink(self.path(end))
            except FileNotFoundError:
                pass

    # --- the pump -------------------------------------------------------------------------
    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.is_set():
            with self._lock:
                masters = {fd: end for end, fd in self._masters.items()}
            try:
                ready, _, _ = select.select(list(masters), [], [], 0.002)
            except (OSError, ValueError):  # an end was unplugged under us
                continue
            now = time.monotonic()
            elapsed, last = now - last, now
            with self._lock:
                for fd in ready:
                    src = masters[fd]
                    if self._masters.get(src) != fd:
                        continue
                    try:
                        data = os.read(fd, 4096)
                    except OSError:
                        continue
                    dst = next(e for e in self.ends if e != src)
                    d = self.directions[(src, dst)]
                    if self.garble:
                        data = bytes((b * 7 + 0x5A) & 0xFF for b in data)
                    room = QUEUE_BYTES - len(d.queue)
                    d.queue += data[: max(0, room)]
                    d.dropped += max(0, len(data) - max(0, room))
                    d.max_queue = max(d.max_queue, len(d.queue))
                for (_src, dst), d in self.directions.items():
                    d.tokens = min(max(64.0, BURST_S * self.rate_Bps), d.tokens + elapsed * self.rate_Bps)
                    n = int(min(d.tokens, len(d.queue)))
                    if n <= 0:
                        continue
                    fd = self._masters.get(dst)
                    if fd is None:
                        d.dropped += n
                        del d.queue[:n]
                        d.tokens -= n
                        continue
                    try:
                        written = os.write(fd, d.queue[:n])
                    except (BlockingIOError, InterruptedError):
                        continue
                    except OSError:
                        written = n
                        d.dropped += n
                    else:
                        d.forwarded += written
                    del d.queue[:written]
                    d.tokens -= written
