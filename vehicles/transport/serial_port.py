"""MAVLink over a serial port (pyserial): a UART to the autopilot, a USB serial device, a radio.

URL forms: ``serial:DEVICE:BAUD`` and pymavlink/MAVProxy's ``DEVICE,BAUD``
(``/dev/ttyUSB0,57600``; a bare ``DEVICE`` takes pymavlink's 115200). ``SerialChannel`` is a ``Channel`` (same ``sockets`` / ``receive`` /
``send`` seam), so both ends serve a serial link from the same ``select`` loop as their sockets.

A device that disappears (USB unplugged, pty closed) is reported once on the
``circumnav.serial`` logger, counted, and reopened by path from the loop (``sockets()`` tries
every ``REOPEN_PERIOD_S``) when it comes back; nobody restarts. Meanwhile ``recovering`` is
True, so the agent's link does not declare the vehicle lost for a missing heartbeat. A device missing at start, or
not a serial port, or locked by another program, is refused with one line (``LinkUrlError``);
the lock is advisory (pyserial's ``exclusive``): programs that do not lock, MAVProxy among them,
are not detected, so run one program per port (or a router such as mavlink-router in front).
Bytes that never decode (a baud mismatch) are reported once with the likely cause.
"""

import logging
import os
import threading
import time
from dataclasses import dataclass

import serial

from vehicles.mavlink_io import Channel, LinkUrlError

log = logging.getLogger("circumnav.serial")

# The rates ArduPilot's SERIALn_BAUD offers (AP_SerialManager), plus the usual UART ones.
STANDARD_BAUDS = (
    1200,
    2400,
    4800,
    9600,
    19200,
    38400,
    57600,
    100000,
    111100,
    115200,
    230400,
    256000,
    460800,
    500000,
    921600,
    1000000,
    1500000,
    2000000,
    3000000,
)
REOPEN_PERIOD_S = 0.2  # how often a lost device is looked for (keeps "back within 2 s" easy)
TX_BUFFER_BYTES = 8192  # frames queued while the UART is full; beyond it whole frames are dropped
_READ_CHUNK = 4096
RECOVERY_GRACE_S = 5.0  # after a reopen, how long silence still counts as "coming back"
NO_FRAME_HINT_BYTES = 1024  # this many bytes without one good frame: say "wrong baud?"


@dataclass(frozen=True)
class SerialUrl:
    device: str
    baud: int
    kind: str = "serial"

    def __str__(self) -> str:
        return f"serial:{self.device}:{self.baud}"


DEFAULT_BAUD = 115200  # pymavlink's, for a bare device path


def looks_like_serial(url: str) -> bool:
    """True for the serial forms: ``serial:...``, or a device path (``/dev/ttyAMA0[,BAUD]``)."""
    text = url.strip()
    return text.startswith(("serial:", "/", "./"))


def parse_serial_url(url: str) -> SerialUrl:
    """``serial:DEVICE:BAUD``, ``DEVICE,BAUD`` or a bare ``DEVICE`` (pymavlink's 115200 baud);
    raises ``LinkUrlError`` naming the bad part."""
    text = url.strip()
    if text.startswith("serial:"):
        device, sep, baud_text = text[len("serial:") :].rpartition(":")  # by-path names contain ':'
    elif "," in text:
        device, sep, baud_text = text.rpartition(",")
    else:
        device, sep, baud_text = text, ",", str(DEFAULT_BAUD)
    if not sep or not device:
        raise LinkUrlError(f"serial URL {url!r} must look like serial:DEVICE:BAUD or DEVICE,BAUD (/dev/ttyUSB0,57600)")
    try:
        baud = int(baud_text)
    except ValueError:
        raise LinkUrlError(f"serial URL {url!r}: baud {baud_text!r} is not a number") from None
    if baud not in STANDARD_BAUDS:
        raise LinkUrlError(
            f"serial URL {url!r}: {baud} is not a standard baud rate (ArduPilot SERIALn_BAUD offers e.g. "
            "57600, 115200, 460800, 921600)"
        )
    return SerialUrl(device, baud)


def _open_port(url: SerialUrl) -> serial.Serial:
    """Open and configure (raw 8N1, non-blocking, exclusive) or raise ``LinkUrlError``."""
    try:
        return serial.Serial(url.device, url.baud, timeout=0, write_timeout=0, exclusive=True)
    except serial.SerialException as exc:
        reason = str(exc)
        errno = getattr(exc, "errno", None)
        if errno == 2:
            reason = "no such device"
        elif errno == 13:
            reason = "permission denied (add the user to the 'dialout' group)"
        elif errno == 11:
            reason = "in use by another program that locked it (a second agent or vehicle on this port?)"
        elif "Inappropriate ioctl" in reason:
            reason = "not a serial port"
        raise LinkUrlError(f"cannot open serial device {url.device} at {url.baud} baud: {reason}") from None
    except (ValueError, OSError) as exc:
        raise LinkUrlError(f"cannot open serial device {url.device} at {url.baud} baud: {exc}") from None


class SerialChannel(Channel):
    """One serial MAVLink link. The peer address of everything it receives is ``(device, baud)``.

    Thread-safe between one reader (the loop calling ``sockets``/``receive``) and senders.
    """

    def __init__(self, url, codec, *, connect_timeout_s: float = 5.0):
        self._lock = threading.Lock()
        self._tx = bytearray()
        self._port: serial.Serial | None = None
        self._lost_at: float | None = None
        self._reopened_at: float | None = None
        self._next_reopen = 0.0
        self._closed = False
        # The base sets the shared state (counters, parsers, recorder ...) and calls _open.
        super().__init__(url if isinstance(url, SerialUrl) else parse_serial_url(url), codec)
        self._peer = (self.url.device, self.url.baud)
        self._reset_decoding()

    def _open(self, connect_timeout_s: float) -> None:
        self._port = _open_port(self.url)

    # --- what the loops see ---------------------------------------------------------------
    @property
    def local_address(self) -> tuple[str, int]:
        return self._peer

    def describe(self) -> str:
        return str(self.url)

    def sockets(self) -> list:
        """The open port (select()able), after a reopen attempt if the device was lost."""
        with self._lock:
            if self._port is None and not self._closed and time.monotonic() >= self._next_reopen:
                self._try_reopen()
            if self._port is not None and self._tx:
                self._flush()
            return [self._port] if self._port is not None else []

    def has_peers(self) -> bool:
        return self._port is not None

    @property
    def recovering(self) -> bool:
        if self._port is None:
            return not self._closed
        # Back, but the autopilot's next heartbeat may be a second away: give it a few.
        reopened = self._reopened_at
        return reopened is not None and time.monotonic() - reopened < RECOVERY_GRACE_S

    def diagnosis(self) -> str | None:
        if self._port is None:
            return f"serial device {self.url.device} is gone (unplugged?); waiting for it to come back"
        if self._bytes_in >= NO_FRAME_HINT_BYTES and self._frames_in == 0:
            return (
                f"{self._bytes_in} bytes on {self.url.device} but no MAVLink frame: wrong baud rate "
                f"({self.url.baud}?) or not a MAVLink port (SERIALn_PROTOCOL = 2)"
            )
        return None

    def receive(self, sock) -> list[tuple[object, tuple]]:
        with self._lock:
            port = self._port
            if port is None or sock is not port:
                return []
            try:
                data = port.read(_READ_CHUNK)
            except (serial.SerialException, OSError) as exc:
                self._lose(exc)
                return []
        out: list[tuple[object, tuple]] = []
        if data:
            self._bytes_in += len(data)
            self._decode(data, self._peer, out, datagram=False)
            self._frames_in += len(out)
            if self._frames_in == 0 and self._bytes_in >= NO_FRAME_HINT_BYTES and not self._hinted:
                self._hinted = True
                self.counters.count("no_frames")
                log.warning("%s: %s", self.url, self.diagnosis())
        return out

    # --- send -----------------------------------------------------------------------------
    def send_frames(self, frames: list[bytes], peer: tuple | None = None) -> None:
        # Frame by frame: a full UART drops whole frames (below), never a joined batch at once.
        for frame in frames:
            self.send_bytes(frame, peer)

    def send_bytes(self, buf: bytes, peer: tuple | None = None) -> None:
        with self._lock:
            if self._port is None:
                self.counters.count("send_dropped")
                return
            if len(self._tx) + len(buf) > TX_BUFFER_BYTES:
                # The UART is full (link narrower than the traffic): drop whole frames, never halves.
                self.counters.count("send_dropped")
                return
            self.counters.sent += 1
            self._tx += buf
            self._flush()

    def _flush(self) -> None:
        # os.write on pyserial's non-blocking fd: pyserial's own write() with write_timeout=0
        # spins forever on EAGAIN (pyserial 3.5), which a full UART gives.
        try:
            written = os.write(self._port.fileno(), self._tx)
        except (BlockingIOError, InterruptedError):
            return
        except OSError as exc:
            self._lose(exc)
            return
        del self._tx[:written]

    # --- lose and find the device -------------------------------------------------------------
    def _lose(self, exc: Exception) -> None:
        port, self._port = self._port, None
        self._tx.clear()
        self._lost_at = time.monotonic()
        self._next_reopen = self._lost_at + REOPEN_PERIOD_S
        self.counters.count("device_lost")
        try:
            port.close()
        except (serial.SerialException, OSError):
            pass
        log.warning("%s: serial device lost (%s); reopening it when it comes back", self.url, exc)

    def _try_reopen(self) -> None:
        self._next_reopen = time.monotonic() + REOPEN_PERIOD_S
        try:
            self._port = _open_port(self.url)
        except LinkUrlError:
            return
        self._reset_decoding()
        self._reopened_at = time.monotonic()
        self.counters.count("device_reopened")
        away = time.monotonic() - (self._lost_at or time.monotonic())
        log.warning("%s: serial device back after %.1f s", self.url, away)

    def _reset_decoding(self) -> None:
        self._parsers.clear()  # a frame cut by the unplug must not swallow the first new one
        self._bytes_in = 0
        self._frames_in = 0
        self._hinted = False

    def close(self) -> None:
        with self._lock:
            self._closed = True
            port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except (serial.SerialException, OSError):
                pass
