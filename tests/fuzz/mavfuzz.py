"""A seeded MAVLink fuzzer against a running vehicle, and the checks that it stays safe.

Used by ``tests/fuzz/test_fuzz_vehicle.py`` (bounded, in CI) and ``bench/fuzz_vehicle.py``
(>= 100 000 messages). What it sends, all from one UDP port of its own:

- random messages of any type in the dialect with random fields (NaN, Inf, extremes included);
- targeted ones for the vehicle's handlers (commands, SET_MODE, PARAM_SET, setpoints, streams);
- as MAVLink 2 unsigned, MAVLink 2 signed with a wrong key, MAVLink 1, signed with the right key
  but a stale timestamp on the controller's own stream (a replay), garbage, bit flips, cuts.

Meanwhile a signed probe station (the real key) asks for a parameter every ``PROBE_EVERY_S``
and times the answer, and watches every HEARTBEAT. With signing on, nothing the fuzzer sends
may change the mode, the arming, a parameter or the steering.
"""

import random
import socket
import statistics
import struct
import time
from dataclasses import dataclass, field

from vehicles.mavlink_io import new_codec
from vehicles.mavlink_profile import MAV_CMD_GUIDED_CHANGE_ALTITUDE, MAV_CMD_GUIDED_CHANGE_SPEED
from vehicles.mavlink_profile import mavlink as M
from vehicles.signing import key_from_passphrase, now_timestamp

PROBE_SYSTEM, PROBE_COMPONENT = 245, 190
FUZZ_SYSTEM = 251
PROBE_EVERY_S = 0.05
WRONG_KEY = key_from_passphrase("not the key")
COMMANDS = (
    M.MAV_CMD_COMPONENT_ARM_DISARM,
    M.MAV_CMD_DO_SET_MODE,
    M.MAV_CMD_SET_MESSAGE_INTERVAL,
    M.MAV_CMD_GET_MESSAGE_INTERVAL,
    M.MAV_CMD_REQUEST_MESSAGE,
    M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
    MAV_CMD_GUIDED_CHANGE_SPEED,
    MAV_CMD_GUIDED_CHANGE_ALTITUDE,
    M.MAV_CMD_DO_CHANGE_SPEED,
    M.MAV_CMD_NAV_LOITER_UNLIM,
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH,
    M.MAV_CMD_DO_SET_SERVO,
)
PARAMS = (b"CN_ROLL_LFT_DEG", b"AIRSPEED_MIN", b"AIRSPEED_CRUISE", b"FENCE_ENABLE", b"SR0_POSITION", b"FS_LONG_ACTN")
INT_RANGES = {
    "int8_t": (-(2**7), 2**7 - 1),
    "uint8_t": (0, 2**8 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "uint16_t": (0, 2**16 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "uint32_t": (0, 2**32 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
    "uint64_t": (0, 2**64 - 1),
}
ENCODINGS = ("v2", "v2", "v1", "wrong_key", "stale", "garbage", "flip", "cut")


class Generator:
    """Seeded frames for one vehicle; ``frame()`` returns ``(encoding, bytes)``."""

    def __init__(self, seed: int, vehicle_id: int, key: bytes | None):
        self.rng = random.Random(seed)
        self.vehicle_id = vehicle_id
        self.types = sorted(M.mavlink_map.values(), key=lambda c: c.msgname)
        self.plain = new_codec(FUZZ_SYSTEM, 1)
        self.v1 = M.MAVLink(None, srcSystem=FUZZ_SYSTEM, srcComponent=1)
        self.v1.WIRE_PROTOCOL_VERSION = "1.0"
        self.wrong = new_codec(FUZZ_SYSTEM, 1, WRONG_KEY)
        # Signed with the real key, as the probe, but an hour in the past: what a recorded frame
        # of the controller's own stream looks like when it is replayed later.
        self.stale = new_codec(PROBE_SYSTEM, PROBE_COMPONENT, key) if key is not None else None
        if self.stale is not None:
            self.stale.signing.timestamp = now_timestamp() - 360_000_000

    # --- field values -------------------------------------------------------------------
    def number(self, kind: str):
        r = self.rng
        if kind in ("float", "double"):
            return r.choice((0.0, 1.0, -1.0, 15.0, 1e30, -1e30, 3.4e38, float("nan"), float("inf"), float("-inf"))) if r.random() < 0.5 else r.uniform(-1e4, 1e4)  # fmt: skip
        lo, hi = INT_RANGES.get(kind, (0, 255))
        return r.choice((lo, hi, 0, 1, r.randint(lo, hi)))

    def random_message(self):
        cls = self.rng.choice(self.types)
        values = []
        for name, kind in zip(cls.fieldnames, cls.fieldtypes):
            n = cls.array_lengths[cls.ordered_fieldnames.index(name)]
            if kind == "char":
                values.append(bytes(self.rng.randrange(256) for _ in range(max(n, 1))))
            elif n:
                values.append([self.number(kind) for _ in range(n)])
            elif name == "target_system":
                values.append(self.rng.choice((self.vehicle_id, self.vehicle_id, 0, 255)))
            else:
                values.append(self.number(kind))
        return cls(*values)

    def targeted_message(self):
        r, v = self.rng, self.vehicle_id
        pick = r.randrange(6)
        if pick == 0:
            p = [self.number("float") for _ in range(7)]
            return M.MAVLink_command_long_message(v, 1, r.choice(COMMANDS), 0, *p)
        if pick == 1:
            return M.MAVLink_set_mode_message(
                v, r.choice((1, 0, 129, 255)), r.choice((0, 1, 5, 10, 11, 12, 15, 7, 2**32 - 1))
            )
        if pick == 2:
            return M.MAVLink_param_set_message(v, 1, r.choice(PARAMS), self.number("float"), r.choice((9, 2, 6)))
        if pick == 3:
            q = [self.number("float") for _ in range(4)] if r.random() < 0.5 else [0.96, 0.26, 0.0, 0.0]
            mask = r.choice((0, 0xFF, 0b10000111, 0b10001011, 0b01000011, r.randrange(256)))
            rates = [self.number("float") for _ in range(4)]
            return M.MAVLink_set_attitude_target_message(0, v, 1, mask, q, *rates)
        if pick == 4:
            return M.MAVLink_request_data_stream_message(
                v, 1, r.randrange(256), r.choice((0, 1, 50, 65535)), r.randrange(2)
            )
        return M.MAVLink_command_int_message(
            v, 1, r.randrange(256), r.choice(COMMANDS), 0, 0, *[self.number("float") for _ in range(4)],
            self.number("int32_t"), self.number("int32_t"), self.number("float"),
        )  # fmt: skip

    # --- frames -------------------------------------------------------------------------
    def _pack(self, codec, msg, **kw) -> bytes:
        buf = bytes(msg.pack(codec, **kw))
        codec.seq = (codec.seq + 1) % 256
        return buf

    def frame(self) -> tuple[str, bytes]:
        r = self.rng
        encoding = r.choice(ENCODINGS)
        if encoding == "stale" and self.stale is None:
            encoding = "v2"
        if encoding == "garbage":
            return encoding, bytes(r.randrange(256) for _ in range(r.randrange(1, 300)))
        for _ in range(20):
            msg = self.targeted_message() if r.random() < 0.6 else self.random_message()
            try:
                if encoding == "v1":
                    if msg.id > 255:
                        continue
                    buf = self._pack(self.v1, msg, force_mavlink1=True)
                elif encoding == "wrong_key":
                    buf = self._pack(self.wrong, msg)
                elif encoding == "stale":
                    buf = self._pack(self.stale, msg)
                    self.stale.signing.timestamp -= 2  # pack added one: keep it in the past
                else:
                    buf = self._pack(self.plain, msg)
            except (struct.error, TypeError, ValueError, OverflowError, AttributeError, IndexError):
                continue
            if encoding == "flip":
                b = bytearray(buf)
                for _ in range(r.randint(1, 4)):
                    b[r.randrange(len(b))] ^= 1 << r.randrange(8)
                buf = bytes(b)
            elif encoding == "cut":
                buf = buf[: r.randrange(1, len(buf))]
            if r.random() < 0.1:  # sometimes two frames in one datagram
                buf += self._pack(self.plain, M.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
            return encoding, buf
        return "garbage", b"\xfd\x09"


@dataclass
class Report:
    sent: int = 0
    by_encoding: dict = field(default_factory=dict)
    probes: int = 0
    probe_answered: int = 0
    probe_latency_s: list = field(default_factory=list)
    heartbeats: int = 0
    max_heartbeat_gap_s: float = 0.0
    modes_seen: set = field(default_factory=set)
    armed_seen: bool = False
    statustexts: list = field(default_factory=list)

    @property
    def probe_p50_s(self) -> float:
        return statistics.median(self.probe_latency_s) if self.probe_latency_s else float("inf")

    @property
    def probe_max_s(self) -> float:
        return max(self.probe_latency_s) if self.probe_latency_s else float("inf")

    def within(self, limit_s: float) -> float:
        """Fraction of probes answered within ``limit_s``."""
        return sum(t <= limit_s for t in self.probe_latency_s) / max(1, self.probes)

    def summary(self) -> str:
        enc = ", ".join(f"{k} {v}" for k, v in sorted(self.by_encoding.items()))
        return (
            f"{self.sent} messages ({enc}); probes {self.probe_answered}/{self.probes} answered, "
            f"p50 {self.probe_p50_s * 1e3:.1f} ms, max {self.probe_max_s * 1e3:.1f} ms, "
            f"{self.within(0.1):.1%} within 0.1 s; {self.heartbeats} heartbeats, max gap {self.max_heartbeat_gap_s:.2f} s; "
            f"modes seen {sorted(self.modes_seen)}, armed seen {self.armed_seen}"
        )


class Probe:
    """The legitimate (signed) station: param reads with latency, every heartbeat watched."""

    def __init__(self, port: int, vehicle_id: int, key: bytes | None):
        self.vehicle_id = vehicle_id
        self.target = ("127.0.0.1", port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.codec = new_codec(PROBE_SYSTEM, PROBE_COMPONENT, key)
        self.parser = M.MAVLink(None)
        self.parser.robust_parsing = True
        self.pending: dict[int, float] = {}  # param index asked -> when
        self.last_hb: float | None = None

    def send(self, msg) -> None:
        buf = bytes(msg.pack(self.codec))
        self.codec.seq = (self.codec.seq + 1) % 256
        self.sock.sendto(buf, self.target)

    def ask(self, report: Report) -> None:
        """Read a parameter by index (a new index each time, so each answer names its question)."""
        index = report.probes % 16
        self.pending[index] = time.monotonic()
        report.probes += 1
        self.send(M.MAVLink_param_request_read_message(self.vehicle_id, 1, b"", index))

    def drain(self, report: Report) -> None:
        while True:
            try:
                data = self.sock.recv(65535)
            except (BlockingIOError, InterruptedError):
                return
            now = time.monotonic()
            for msg in self.parser.parse_buffer(data) or []:
                kind = msg.get_type()
                if kind == "HEARTBEAT" and msg.get_srcSystem() == self.vehicle_id:
                    report.heartbeats += 1
                    if self.last_hb is not None:
                        report.max_heartbeat_gap_s = max(report.max_heartbeat_gap_s, now - self.last_hb)
                    self.last_hb = now
                    report.modes_seen.add(msg.custom_mode)
                    report.armed_seen |= bool(msg.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
                elif kind == "PARAM_VALUE" and msg.param_index in self.pending:
                    report.probe_answered += 1
                    report.probe_latency_s.append(now - self.pending.pop(msg.param_index))
                elif kind == "STATUSTEXT":
                    report.statustexts.append(msg.text)

    def params(self, timeout_s: float = 5.0) -> dict[str, float]:
        """Every parameter (PARAM_REQUEST_LIST) as the vehicle reports it."""
        self.send(M.MAVLink_param_request_list_message(self.vehicle_id, 1))
        out, total = {}, None
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and (total is None or len(out) < total):
            try:
                data = self.sock.recv(65535)
            except (BlockingIOError, InterruptedError):
                time.sleep(0.005)
                continue
            for msg in self.parser.parse_buffer(data) or []:
                if msg.get_type() == "PARAM_VALUE":
                    out[msg.param_id] = msg.param_value
                    total = msg.param_count
        return out

    def close(self) -> None:
        self.sock.close()


def campaign(port: int, vehicle_id: int, key: bytes | None, n: int, seed: int, rate_hz: float = 3000.0,
             time_limit_s: float = 600.0) -> Report:  # fmt: skip
    """Send ``n`` fuzz frames at about ``rate_hz`` (bounded by ``time_limit_s``), probing meanwhile."""
    gen = Generator(seed, vehicle_id, key)
    fuzz = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    fuzz.bind(("127.0.0.1", 0))
    probe = Probe(port, vehicle_id, key)
    report = Report()
    try:
        probe.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
        start = time.monotonic()
        next_probe = start
        batch = max(1, int(rate_hz / 200))
        while report.sent < n and time.monotonic() - start < time_limit_s:
            for _ in range(min(batch, n - report.sent)):
                encoding, data = gen.frame()
                try:
                    fuzz.sendto(data, ("127.0.0.1", port))
                except OSError:
                    pass
                report.sent += 1
                report.by_encoding[encoding] = report.by_encoding.get(encoding, 0) + 1
            now = time.monotonic()
            if now >= next_probe:
                probe.ask(report)
                next_probe = now + PROBE_EVERY_S
            probe.drain(report)
            lag = start + report.sent / rate_hz - time.monotonic()
            if lag > 0:
                time.sleep(lag)
        end = time.monotonic() + 0.5
        while time.monotonic() < end:  # the last answers
            probe.drain(report)
            time.sleep(0.01)
    finally:
        fuzz.close()
        probe.close()
    return report
