"""A fast path for the few MAVLink 2 messages that go both ways at the control rate.

pymavlink parses a datagram one frame at a time in Python (prefix, header, CRC, signature,
field reordering, the message object), about 60 calls a frame. An agent reads one telemetry
datagram per control tick (ATTITUDE, GLOBAL_POSITION_INT, VFR_HUD), and on a busy machine that
code runs with cold caches: it was a quarter of the agent's CPU per tick. This decodes a
datagram made only of such frames with one ``struct`` call per field block, and gives the same
pymavlink message objects, with the same attributes, that pymavlink's ``decode`` gives (held to
it field by field by a property test).

It is all or nothing per datagram, and has no side effect until every frame of it is known
good: any frame it does not take exactly as the parser would (another message, MAVLink 1, an
unknown flag, a bad CRC, unsigned while signing is on, a bad or old signature, trailing bytes)
makes ``decode`` return None before anything moved, and the caller gives the whole datagram to
pymavlink, which accepts or counts it as it always did. The signature rules (the signature is
checked before the timestamp moves; one timestamp table per vehicle) are the ones of
:mod:`vehicles.signing`, shared, not copied.

``pack`` is the sending half: the bytes pymavlink's ``pack`` makes (trailing payload zeros
dropped, CRC, signature) and the same attributes left on the message, for the same types.
"""

from __future__ import annotations

import hashlib
import struct

from vehicles.mavlink_profile import mavlink
from vehicles.signing import now_timestamp, stamp_is_new, verified_stamp

_HEADER = 10  # MAVLink 2: magic, len, incompat, compat, seq, sysid, compid, msgid (3 bytes)
_CRC = 2
_SIGNATURE = mavlink.MAVLINK_SIGNATURE_BLOCK_LEN
_MAGIC = mavlink.PROTOCOL_MARKER_V2
_SIGNED = mavlink.MAVLINK_IFLAG_SIGNED
_HEADER_PACK = struct.Struct("<BBBBBBBHB").pack
_SIGN_STAMP = struct.Struct("<BQ").pack


def _crc(buf: bytes) -> int:
    """CRC-16/MCRF4XX of ``buf`` as pymavlink computes it (its ``x25crc``)."""
    return mavlink.x25crc(buf).crc


if getattr(mavlink, "mcrf4xx", None) is not None:  # what pymavlink's x25crc calls (fastcrc), called directly

    def _crc(buf: bytes) -> int:  # noqa: F811
        return mavlink.mcrf4xx(buf, 0xFFFF)


class _Type:
    """What decoding one message type needs, taken from pymavlink's own tables."""

    __slots__ = (
        "cls",
        "name",
        "crc_extra",
        "unpack",
        "pack",
        "size",
        "orders",
        "arrays",
        "fieldnames",
        "attrs",
        "wire",
    )

    def __init__(self, cls):
        if any(t == "char" for t in cls.fieldtypes):
            raise ValueError(f"{cls.msgname}: char fields are not on the fast path")
        self.cls = cls
        self.name = cls.msgname
        self.crc_extra = bytes([cls.crc_extra])
        self.unpack = cls.unpacker.unpack
        self.pack = cls.unpacker.pack
        # (name, array length or 0) in wire order, as pymavlink's pack() lays the fields out
        self.wire = list(zip(cls.ordered_fieldnames, cls.array_lengths))
        self.size = cls.unpacker.size
        self.orders = list(cls.orders)
        # (index in the unpacked tuple, length) per field in declaration order, None for scalars
        self.arrays = None
        if sum(cls.lengths) != len(cls.lengths):
            self.arrays = [(sum(cls.lengths[:o]), cls.lengths[o]) for o in cls.orders]
        self.fieldnames = list(cls.fieldnames)
        # The attributes pymavlink's constructor sets besides the fields (the ones decode then
        # overwrites are set below per frame), from a real instance, so a pymavlink that adds
        # one is followed.
        proto = cls(*([0] * len(cls.fieldnames)) if self.arrays is None else self._zero_args(cls))
        self.attrs = {k: v for k, v in proto.__dict__.items() if k.startswith("_")}

    @staticmethod
    def _zero_args(cls):
        return [[0] * n if n > 1 else 0 for n in (cls.lengths[o] for o in cls.orders)]

    def payload(self, msg) -> bytes:
        values: list = []
        for name, n in self.wire:
            v = getattr(msg, name)
            if n:
                values.extend(v[k] for k in range(n))
            else:
                values.append(v)
        return self.pack(*values)

    def fields(self, payload: bytes):
        t = self.unpack(payload)
        if self.arrays is None:
            return [t[o] for o in self.orders]
        return [t[i] if n == 1 else list(t[i : i + n]) for i, n in self.arrays]


class FastPath:
    """Decodes whole datagrams of the message ids ``msgids`` (names or ids) for one parser."""

    def __init__(self, msgids):
        self._types: dict[int, _Type] = {}
        for m in msgids:
            msgid = m if isinstance(m, int) else getattr(mavlink, f"MAVLINK_MSG_ID_{m}")
            self._types[msgid] = _Type(mavlink.mavlink_map[msgid])
        self._by_class = {kind.cls: (msgid, kind) for msgid, kind in self._types.items()}
        self.taken = 0  # datagrams decoded here
        self.passed = 0  # datagrams handed back to pymavlink

    def decode(self, data: bytes, parser) -> list | None:
        """The messages of the datagram ``data``, as ``parser`` (a ``VerifyingMAVLink`` with an
        empty buffer) would give them, updating its signing state as it would; or None, with
        nothing changed, when this is not a datagram for the fast path."""
        frames = self._frames(data, parser.signing.secret_key is not None)
        if frames is None or (parser.signing.secret_key is not None and not self._signatures_ok(data, frames, parser)):
            self.passed += 1
            return None
        self.taken += 1
        return [self._message(data, *frame) for frame in frames]

    def pack(self, msg, codec) -> bytes | None:
        """The frame pymavlink's ``msg.pack(codec)`` makes, made here (and ``msg`` left as that
        leaves it, its signing clock moved the same); None for a type not on the fast path."""
        found = self._by_class.get(type(msg))
        if found is None:
            return None
        msgid, kind = found
        payload = kind.payload(msg)
        payload = payload.rstrip(b"\0") or payload[:1]  # MAVLink 2 drops trailing zeros, keeps one byte
        signing = codec.signing
        flags = _SIGNED if signing.sign_outgoing else 0
        frame = _HEADER_PACK(
            _MAGIC, len(payload), flags, 0, codec.seq, codec.srcSystem, codec.srcComponent, msgid & 0xFFFF, msgid >> 16
        )
        frame += payload
        crc = _crc(frame[1:] + kind.crc_extra)
        frame += crc.to_bytes(2, "little")
        if flags:
            frame += _SIGN_STAMP(signing.link_id, signing.timestamp)[:7]
            frame += hashlib.sha256(signing.secret_key + frame).digest()[:6]
            signing.timestamp += 1
        msg._payload = payload
        msg._header = mavlink.MAVLink_header(
            msgid, flags, 0, len(payload), codec.seq, codec.srcSystem, codec.srcComponent
        )
        msg._msgbuf = bytearray(frame)
        msg._crc = crc
        return frame

    def _frames(self, data: bytes, signed: bool):
        """(start, end, length, type) of every frame, if all are ours and their CRCs right."""
        frames = []
        i, n = 0, len(data)
        want_flags = _SIGNED if signed else 0
        sig_len = _SIGNATURE if signed else 0
        while i < n:
            if n - i < _HEADER + _CRC or data[i] != _MAGIC or data[i + 2] != want_flags:
                return None
            length = data[i + 1]
            end = i + _HEADER + length + _CRC + sig_len
            kind = self._types.get(data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16)
            if kind is None or end > n:
                return None
            crc_at = end - sig_len - _CRC
            crc = data[crc_at] | data[crc_at + 1] << 8
            if crc != _crc(data[i + 1 : crc_at] + kind.crc_extra) and not mavlink.MAVLINK_IGNORE_CRC:
                return None
            frames.append((i, end, length, kind))
            i = end
        return frames or None

    @staticmethod
    def _signatures_ok(data: bytes, frames, parser) -> bool:
        """Every frame's signature and timestamp good, judged in order as the parser would judge
        them; only then are the streams' timestamps moved (all of them, as the parser would)."""
        sig = parser.signing
        key = sig.secret_key
        seen: dict = {}
        ours = sig.timestamp
        now = None
        for start, end, _length, _kind in frames:
            stamp = verified_stamp(key, data[start:end])
            if stamp is None:
                return False
            link_id, timestamp = stamp
            stream = (link_id, data[start + 5], data[start + 6])
            last = seen.get(stream, sig.stream_timestamps.get(stream))
            if last is None and now is None:
                now = now_timestamp()
            if not stamp_is_new(last, timestamp, ours, now):
                return False
            seen[stream] = timestamp
            ours = max(ours, timestamp)
        sig.stream_timestamps.update(seen)
        sig.timestamp = ours
        return True

    @staticmethod
    def _message(data: bytes, start: int, end: int, length: int, kind: _Type):
        signed = data[start + 2] & _SIGNED
        sig_len = _SIGNATURE if signed else 0
        payload = data[start + _HEADER : start + _HEADER + length]
        if length < kind.size:
            payload += bytes(kind.size - length)  # MAVLink 2 drops the payload's trailing zeros
        elif length > kind.size:
            payload = payload[: kind.size]
        msg = kind.cls.__new__(kind.cls)
        d = msg.__dict__
        d.update(kind.attrs)
        d.update(zip(kind.fieldnames, kind.fields(payload)))
        msgbuf = bytearray(data[start:end])  # pymavlink's messages hold a bytearray
        d["_signed"] = bool(signed)
        if signed:
            d["_link_id"] = msgbuf[-_SIGNATURE]
        d["_msgbuf"] = msgbuf
        d["_payload"] = msgbuf[6 : -(_CRC + sig_len)]  # [6:] as pymavlink's decode has it
        crc_at = end - start - sig_len - _CRC
        d["_crc"] = msgbuf[crc_at] | msgbuf[crc_at + 1] << 8
        d["_header"] = mavlink.MAVLink_header(
            data[start + 7] | data[start + 8] << 8 | data[start + 9] << 16,
            data[start + 2],
            data[start + 3],
            length,
            data[start + 4],
            data[start + 5],
            data[start + 6],
        )
        return msg
