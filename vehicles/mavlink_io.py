"""MAVLink transports for both ends: pymavlink's URL forms over our own sockets.

pymavlink supplies only the codec (framing, CRC, signing). Sockets are ours so that every
datagram keeps its source address (duplicate-system detection, several peers on one port) and
one ``select`` can serve many links. URL forms: ``udpin:HOST:PORT`` (``udp:`` alias) listens,
``udpout:HOST:PORT`` sends to a fixed peer, ``tcpin:HOST:PORT`` accepts clients,
``tcp:HOST:PORT`` connects. Port 0 binds a free port (see ``Channel.local_address``).
Serial ports (``serial:DEVICE:BAUD``, ``DEVICE,BAUD``) live in ``vehicles.transport.serial_port``;
``parse_url`` and ``Channel(url, ...)`` dispatch to them, so callers never tell the two apart.
"""

import socket
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

from vehicles.errors import LinkUrlError
from vehicles.mavlink_profile import mavlink
from vehicles.signing import (  # noqa: F401
    SIGNING_EPOCH_UNIX,
    VerifyingMAVLink,
    keep_on_time,
    key_from_passphrase,
    now_timestamp,
)
from vehicles.transport.bounds import MAX_PARSERS, BoundedLru
from vehicles.transport.counters import Counters
from vehicles.transport.tcp_slots import TcpSlots
from vehicles.transport.udp_peers import UdpPeers

if TYPE_CHECKING:
    from vehicles.mavlink_fastpath import FastPath

PEER_TIMEOUT_S = 10.0  # a udpin peer that has sent no valid frame this long is no longer sent to
MAX_TCP_CLIENTS = 8  # tcpin: connections served at once (idle ones must not exhaust descriptors)
TCP_IDLE_EVICT_S = 10.0  # at the cap, a connection without a valid frame this long makes room for a new one
# What one read brought from a source (``Channel._decode``): nothing valid; a well-formed frame
# (CRC right, signature wrong or missing); a proven one (decoded, signed where signing is on).
NOTHING, WELL_FORMED, PROVEN = 0, 1, 2
_MAX_DATAGRAM = 65535
# Frames sent together share a datagram up to this size: under a 1500-byte Ethernet MTU with
# IP/UDP headers, so a batch is never fragmented on a companion computer's network or radio.
BATCH_BYTES = 1400


@dataclass(frozen=True)
class LinkUrl:
    kind: str  # "udpin" | "udpout" | "tcpin" | "tcp"
    host: str
    port: int

    def __str__(self) -> str:
        return f"{self.kind}:{self.host}:{self.port}"


def parse_url(url: str):
    """Parse ``kind:host:port`` (a ``LinkUrl``) or a serial form (a ``SerialUrl``); raises
    ``LinkUrlError`` naming the bad part."""
    from vehicles.transport.serial_port import looks_like_serial, parse_serial_url

    if looks_like_serial(url):
        return parse_serial_url(url)
    parts = url.strip().split(":")
    if len(parts) != 3:
        raise LinkUrlError(
            f"MAVLink URL {url!r} must look like udpin:HOST:PORT, udpout:HOST:PORT, tcpin:HOST:PORT, tcp:HOST:PORT, "
            "serial:DEVICE:BAUD or DEVICE,BAUD"
        )
    kind, host, port_text = parts
    kind = {"udp": "udpin"}.get(kind, kind)
    if kind not in ("udpin", "udpout", "tcpin", "tcp"):
        raise LinkUrlError(f"MAVLink URL {url!r}: unknown kind {parts[0]!r} (udpin, udpout, tcpin, tcp)")
    try:
        port = int(port_text)
    except ValueError:
        raise LinkUrlError(f"MAVLink URL {url!r}: port {port_text!r} is not a number") from None
    if not 0 <= port <= 65535 or (port == 0 and kind in ("udpout", "tcp")):
        raise LinkUrlError(f"MAVLink URL {url!r}: port {port} out of range")
    return LinkUrl(kind, host or "0.0.0.0", port)


def signing_key(text: str) -> bytes:
    """32-byte MAVLink 2 signing secret of a passphrase: SHA-256, as MAVProxy's ``signing setup``
    makes it (docs/reference/mavlink.md), whatever the passphrase looks like (``mission keys`` writes 64 hex digits:
    still a passphrase, so MAVProxy users with the same file get the same secret)."""
    return key_from_passphrase(text)


def new_codec(
    system_id: int,
    component_id: int,
    key: bytes | None = None,
    link_id: int = 0,
    allow_unsigned=None,
    stream_timestamps: dict | None = None,
):
    """A pymavlink MAVLink 2 codec; with ``key`` it signs everything it sends and rejects
    unsigned input unless ``allow_unsigned(codec, msgid)`` says otherwise. Signatures are
    checked by :class:`vehicles.signing.VerifyingMAVLink`; ``stream_timestamps`` (a dict shared
    by every codec of one vehicle) makes a replay on any port or link look old."""
    codec = VerifyingMAVLink(None, srcSystem=system_id, srcComponent=component_id)
    codec.robust_parsing = True
    if key is not None:
        codec.signing.secret_key = key
        codec.signing.sign_outgoing = True
        codec.signing.link_id = link_id
        codec.signing.timestamp = now_timestamp()
        codec.signing.allow_unsigned_callback = allow_unsigned
        if stream_timestamps is not None:
            codec.signing.stream_timestamps = stream_timestamps
    return codec


class Channel:
    """One MAVLink link (a URL): its socket(s), its peers, its codec and its counters.

    ``receive`` returns decoded messages as ``(message, peer_address)``; bad frames are
    counted, never raised. ``send`` packs once and writes to every live peer.
    A serial URL gives a ``SerialChannel`` (same interface).

    What a stranger can make it keep is bounded (``vehicles.transport.bounds``): a ``udpin``
    source is sent to only after a proven frame (signed, where signing is on), so a spoofed or
    garbage datagram is never answered; parsers and destinations are LRU tables; a ``tcpin``
    client that sends no valid frame within ``TCP_FIRST_FRAME_S`` loses its slot.
    """

    def __new__(cls, url, *args, **kwargs):
        if cls is Channel:
            parsed = parse_url(url) if isinstance(url, str) else url
            if parsed.kind == "serial":
                from vehicles.transport.serial_port import SerialChannel

                return super().__new__(SerialChannel)
        return super().__new__(cls)

    recorder = None  # optional: an object whose .record(frame) gets every frame received or sent
    # optional: a vehicles.mavlink_fastpath.FastPath for the datagrams a control loop reads every
    # tick; whatever it does not take goes to pymavlink as before
    fast_path: "FastPath | None" = None

    def __init__(self, url: str | LinkUrl, codec, *, connect_timeout_s: float = 5.0):
        self.url = parse_url(url) if isinstance(url, str) else url
        self.codec = codec
        self.counters = Counters()
        self._peers = UdpPeers(PEER_TIMEOUT_S)  # udpin: the telemetry destinations
        self._streams: dict[socket.socket, tuple] = {}  # tcp connection -> peer address
        self._parsers = BoundedLru(MAX_PARSERS)  # source address -> its parser
        self._listener: socket.socket | None = None
        self._udp: socket.socket | None = None
        self._slots = TcpSlots(TCP_IDLE_EVICT_S)  # which tcpin clients keep their slot
        try:
            self._open(connect_timeout_s)
        except OSError as exc:
            raise LinkUrlError(f"cannot open MAVLink endpoint {self.url}: {exc.strerror or exc}") from exc

    def _open(self, connect_timeout_s: float) -> None:
        u = self.url
        if u.kind == "udpin":
            self._udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self._udp.bind((u.host, u.port))
        elif u.kind == "udpout":
            self._udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self._udp.bind(("0.0.0.0" if u.host not in ("127.0.0.1", "localhost") else "127.0.0.1", 0))
            self._fixed_peer = (socket.gethostbyname(u.host), u.port)
        elif u.kind == "tcpin":
            self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self._listener.bind((u.host, u.port))
            self._listener.listen(4)
            self._listener.setblocking(False)
        else:  # tcp client
            conn = socket.create_connection((u.host, u.port), timeout=connect_timeout_s)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            conn.setblocking(False)
            self._streams[conn] = conn.getpeername()
        if self._udp is not None:
            self._udp.setblocking(False)

    # --- introspection --------------------------------------------------------------------
    @property
    def local_address(self) -> tuple[str, int]:
        sock = self._udp or self._listener or next(iter(self._streams))
        return sock.getsockname()[:2]

    def describe(self) -> str:
        host, port = self.local_address
        if self.url.kind == "udpin":
            return f"udpin:{host}:{port}"
        if self.url.kind == "tcpin":
            return f"tcpin:{host}:{port}"
        return f"{self.url} (from {host}:{port})"

    def sockets(self) -> list[socket.socket]:
        if self._slots.awaiting:  # the loop asks for its sockets every turn: reclaim slots here
            self._reap_frameless(time.monotonic())
        out = list(self._streams)
        if self._udp is not None:
            out.append(self._udp)
        if self._listener is not None:
            out.append(self._listener)
        return out

    @property
    def recovering(self) -> bool:
        """True while the link waits for its device to come back (a serial port unplugged, or just
        reopened and not yet heard from); sockets never are."""
        return False

    def diagnosis(self) -> str | None:
        """Why nothing useful arrives, if this channel can tell (serial: unplugged, wrong baud)."""
        return None

    def has_peers(self) -> bool:
        if self.url.kind == "udpout" or self._streams:
            return True
        return self._peers.any_live(time.monotonic())

    # --- receive --------------------------------------------------------------------------
    def _parser(self, peer):
        parser = self._parsers.recent(peer)
        if parser is None:
            sig = self.codec.signing
            parser = VerifyingMAVLink(None, self.codec.srcSystem, self.codec.srcComponent)
            parser.robust_parsing = True
            if sig.secret_key is not None:
                parser.signing.secret_key = sig.secret_key
                parser.signing.timestamp = sig.timestamp
                parser.signing.allow_unsigned_callback = sig.allow_unsigned_callback
                # One timestamp table for every peer: a frame replayed from a new port is old.
                parser.signing.stream_timestamps = sig.stream_timestamps
            self._parsers.touch(peer, parser)  # the least recent source's parser goes beyond the cap
        return parser

    def receive(self, sock: socket.socket) -> list[tuple[object, tuple]]:
        """Read what is waiting on ``sock`` (one of ``sockets()``) without blocking."""
        if sock is self._listener:
            self._accept(sock)
            return []
        out: list[tuple[object, tuple]] = []
        if sock is self._udp:
            learn = self.url.kind == "udpin"
            for _ in range(256):  # bounded drain
                try:
                    data, peer = sock.recvfrom(_MAX_DATAGRAM)
                except (BlockingIOError, InterruptedError):
                    break
                except ConnectionRefusedError:  # ICMP from a udpout peer not listening yet
                    break
                # Only a proven frame makes its source a destination: a source address is free
                # to forge, and answering it would reflect telemetry at whoever it names.
                verdict = self._decode(data, peer, out, datagram=True)
                if verdict == PROVEN and learn:
                    self._peers.proven(peer, time.monotonic())
                elif verdict == WELL_FORMED and learn:
                    self._peers.unproven(peer)
            return out
        peer = self._streams.get(sock)
        try:
            data = sock.recv(_MAX_DATAGRAM)
        except (BlockingIOError, InterruptedError):
            return out
        except OSError:
            data = b""
        if not data:
            self._close_stream(sock)
            return out
        verdict = self._decode(data, peer, out, datagram=False)
        if verdict != NOTHING:  # bytes alone (a trickle) keep no slot: only valid frames do
            self._slots.framed(sock, verdict == PROVEN, time.monotonic())
        return out

    def _accept(self, listener: socket.socket) -> None:
        try:
            conn, peer = listener.accept()
        except (BlockingIOError, InterruptedError):
            return
        if len(self._streams) >= MAX_TCP_CLIENTS and not self._make_room():
            conn.close()  # full of live clients: refuse (accepting keeps the backlog from filling)
            self.counters.count("tcp_refused")
            return
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        conn.setblocking(False)
        self._streams[conn] = peer
        self._slots.accepted(conn, time.monotonic())

    def _decode(self, data: bytes, peer, out: list, datagram: bool) -> int:
        """Decode ``data`` from ``peer`` into ``out``; the best of what it held: ``NOTHING``,
        ``WELL_FORMED`` or ``PROVEN``."""
        parser = self._parser(peer)
        if datagram and self.fast_path is not None:
            fast = self.fast_path.decode(data, parser)  # None: not all ours, nothing changed
            if fast is not None:
                self.counters.received += len(fast)
                for msg in fast:
                    if self.recorder is not None:
                        self.recorder.record(bytes(msg.get_msgbuf()))
                    out.append((msg, peer))
                return PROVEN if fast else NOTHING  # the fast path takes signed frames only, where signing is on
        verdict = NOTHING
        signing_on = parser.signing.secret_key is not None
        messages = parser.parse_buffer(data) or []
        if datagram and parser.buf_len() > 0:
            # A datagram is a unit: a frame cut short must not swallow the next datagram.
            parser.buf = bytearray()
            parser.buf_index = 0
            parser.expected_length = mavlink.HEADER_LEN_V1 + 2
            self.counters.garbage += 1
        for msg in messages:
            if isinstance(msg, mavlink.MAVLink_bad_data):
                reason = getattr(msg, "reason", "")
                if "CRC" in reason:
                    self.counters.bad_crc += 1
                elif "signature" in reason:
                    self.counters.bad_signature += 1
                    verdict = max(verdict, WELL_FORMED)  # pymavlink checks the CRC before the signature
                else:
                    self.counters.garbage += 1
                continue
            if isinstance(msg, mavlink.MAVLink_unknown):
                self.counters.count("unknown_message")
                continue
            self.counters.received += 1
            # An unsigned frame a signed link lets through (RADIO_STATUS) proves nothing.
            verdict = PROVEN if not signing_on or msg._signed else max(verdict, WELL_FORMED)
            if self.recorder is not None:
                self.recorder.record(bytes(msg.get_msgbuf()))
            out.append((msg, peer))
        return verdict

    def _reap_frameless(self, now: float) -> None:
        """Close tcpin clients that have sent no valid frame within ``TCP_FIRST_FRAME_S``."""
        for sock in self._slots.frameless(now):
            self._close_stream(sock)
            self.counters.count("tcp_no_frame")

    def _make_room(self) -> bool:
        """At the cap, close the tcpin client that should give way to a newcomer, if one should."""
        now = time.monotonic()
        self._reap_frameless(now)
        if len(self._streams) < MAX_TCP_CLIENTS:
            return True
        victim = self._slots.give_way(now, self.codec.signing.secret_key is not None)
        if victim is None:
            return False
        self._close_stream(victim[0])
        self.counters.count(victim[1])
        return True

    def _close_stream(self, sock) -> None:
        self._slots.forget(sock)
        peer = self._streams.pop(sock, None)
        if peer is not None:
            self._parsers.pop(peer, None)
        try:
            sock.close()
        except OSError:
            pass

    # --- send -----------------------------------------------------------------------------
    def send(self, message, peer: tuple | None = None) -> None:
        """Pack ``message`` and send it to ``peer`` or to every live peer of this link."""
        if not self.has_peers():
            return
        buf = self._pack(message)
        self.send_bytes(buf, peer)
        if self._peers.owed and peer is None:
            self._answer_owed([message], [buf])

    def send_many(self, messages, peer: tuple | None = None) -> None:
        """Pack ``messages`` in order and write them together: on UDP one datagram of up to
        ``BATCH_BYTES`` per peer instead of one per frame, on TCP one write. Receivers parse a
        datagram as a byte stream (pymavlink, MAVProxy, QGroundControl; ArduPilot's own UDP
        ports send several frames per datagram too), so what arrives is the same frames; what
        is saved is a system call and a receiver wake-up per frame: the telemetry due at one
        instant (position, attitude, status) was most of a shared vehicle process's CPU."""
        if not messages or not self.has_peers():
            return
        frames = [self._pack(m) for m in messages]
        self.send_frames(frames, peer)
        if self._peers.owed and peer is None:
            self._answer_owed(messages, frames)

    def _answer_owed(self, messages, frames: list[bytes]) -> None:
        """Send the HEARTBEAT among ``frames`` to each source owed one (``UdpPeers``)."""
        frame = next((f for m, f in zip(messages, frames) if m.get_type() == "HEARTBEAT"), None)
        if frame is None:
            return
        for peer in self._peers.take_owed(time.monotonic()):
            self.counters.count("heartbeat_only")
            self._write(frame, peer)

    def send_frames(self, frames: list[bytes], peer: tuple | None = None) -> None:
        """Write packed ``frames`` in order, joined up to ``BATCH_BYTES`` per write."""
        self.counters.sent += len(frames)
        batch = b""
        for frame in frames:
            if batch and len(batch) + len(frame) > BATCH_BYTES:
                self._write(batch, peer)
                batch = b""
            batch += frame
        if batch:
            self._write(batch, peer)

    def _pack(self, message) -> bytes:
        keep_on_time(self.codec)
        buf = self.fast_path.pack(message, self.codec) if self.fast_path is not None else None
        if buf is None:
            buf = bytes(message.pack(self.codec))
        self.codec.seq = (self.codec.seq + 1) % 256
        if self.recorder is not None:
            self.recorder.record(buf)
        return buf

    def send_bytes(self, buf: bytes, peer: tuple | None = None) -> None:
        self.counters.sent += 1
        self._write(buf, peer)

    def _write(self, buf: bytes, peer: tuple | None) -> None:
        if self._udp is not None:
            if self.url.kind == "udpout":
                targets = [self._fixed_peer]
            elif peer is not None:
                targets = [peer]
            else:
                targets = self._peers.live(time.monotonic())
            for target in targets:
                try:
                    self._udp.sendto(buf, target)
                except (BlockingIOError, ConnectionRefusedError, InterruptedError):
                    self.counters.count("send_dropped")
                except OSError:
                    self.counters.count("send_error")
            return
        for conn, addr in list(self._streams.items()):
            if peer is not None and addr != peer:
                continue
            try:
                conn.sendall(buf)
            except (BlockingIOError, InterruptedError):
                self.counters.count("send_dropped")
            except OSError:
                self._close_stream(conn)

    def close(self) -> None:
        for conn in list(self._streams):
            self._close_stream(conn)
        for sock in (self._udp, self._listener):
            if sock is not None:
                sock.close()
        self._udp = self._listener = None
