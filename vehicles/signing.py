"""MAVLink 2 signing as the spec says it, on top of pymavlink's framing.

- The secret is SHA-256 of a passphrase (MAVProxy's ``signing setup PASSPHRASE``), so MAVProxy,
  MAVSDK and our own stations join with the same passphrase file.
- Timestamps are tracked per (link id, system, component) stream and shared by every parser of
  a vehicle, so a replay from any source port (or another link) is refused as old.
- A frame's signature is checked BEFORE its timestamp is accepted: pymavlink stores the
  timestamp first, so one forged frame with a future timestamp would lock the real sender out.
"""

import hashlib
import hmac
import time
from pathlib import Path

from vehicles.errors import VehicleConfigError
from vehicles.mavlink_profile import mavlink

SIGNING_EPOCH_UNIX = 1420070400  # MAVLink 2 signing timestamps count 10 us from 2015-01-01
NEW_STREAM_WINDOW = 6_000_000  # a new stream may start at most 60 s behind our clock (10 us units)


def now_timestamp() -> int:
    """The signing clock: 10 us units since 2015-01-01 UTC."""
    return int((time.time() - SIGNING_EPOCH_UNIX) * 100_000)


def keep_on_time(codec) -> None:
    """Before packing a frame: move a signing codec's timestamp up to real time.

    pymavlink only adds 1 per signed frame from where the link started, so a sender falls
    behind the clock (a vehicle streaming 50 frames/s loses ~1 s per second): receivers then
    refuse a stream that is more than a minute old when they first see it (pymavlink does), and a
    second sender on the same (link, system, component) stream (a pre-flight check, a second
    agent) is taken for a replay or locks the first out. The signing spec wants the clock near
    real time; this keeps it there and still strictly increasing."""
    signing = codec.signing
    if signing.sign_outgoing:
        signing.timestamp = max(signing.timestamp, now_timestamp())


def key_from_passphrase(passphrase: str) -> bytes:
    """The 32-byte secret for ``passphrase`` (surrounding whitespace ignored), as MAVProxy makes it."""
    text = passphrase.strip()
    if not text:
        raise VehicleConfigError("signing passphrase must not be empty")
    return hashlib.sha256(text.encode()).digest()


def read_key_file(path: str | Path) -> bytes:
    """The secret from a passphrase file (``--signing-key FILE``); one clear error if unreadable."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise VehicleConfigError(f"signing key file {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise VehicleConfigError(f"signing key file {path}: not text (it must hold a passphrase)") from None
    return key_from_passphrase(text)


class VerifyingMAVLink(mavlink.MAVLink):
    """A pymavlink codec whose signature check verifies the signature before it moves any
    timestamp and keeps the streams' timestamps in ``signing.stream_timestamps`` (which the
    caller may share between codecs)."""

    def check_signature(self, msgbuf: bytearray, srcSystem: int, srcComponent: int) -> bool:
        sig = self.signing
        if sig.secret_key is None:
            return False
        stamp = verified_stamp(sig.secret_key, msgbuf)
        if stamp is None:
            return False
        link_id, timestamp = stamp
        stream = (link_id, srcSystem, srcComponent)
        if not stamp_is_new(sig.stream_timestamps.get(stream), timestamp, sig.timestamp):
            return False
        sig.stream_timestamps[stream] = timestamp
        sig.timestamp = max(sig.timestamp, timestamp)
        return True


def verified_stamp(key: bytes, frame) -> tuple[int, int] | None:
    """``(link id, timestamp)`` of a signed MAVLink 2 ``frame`` whose signature is right under
    ``key``; None if it is not. Nothing is judged about the timestamp here (:func:`stamp_is_new`)."""
    if len(frame) < 13:
        return None
    expected = hashlib.sha256(key + bytes(frame[:-6])).digest()[:6]
    if not hmac.compare_digest(expected, bytes(frame[-6:])):
        return None
    return frame[-13], int.from_bytes(frame[-12:-6], "little")


def stamp_is_new(last: int | None, timestamp: int, ours: int, now: int | None = None) -> bool:
    """May a stream whose last accepted timestamp is ``last`` (None: a new stream) take a frame
    stamped ``timestamp``? Only later than the last (else a replay or an old frame); a new stream
    at most ``NEW_STREAM_WINDOW`` behind the later of our own signing clock ``ours`` and real
    time ``now`` (read here if not given)."""
    if last is not None:
        return timestamp > last
    return timestamp + NEW_STREAM_WINDOW >= max(ours, now_timestamp() if now is None else now)
