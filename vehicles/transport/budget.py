"""Link budget: the bytes per second a MAVLink traffic mix needs against what a serial link
carries, and the stream rates the agent asks for when the link is narrow.

Frame sizes are MAVLink 2 upper bounds (header 10 + full payload with extensions + CRC 2, + 13
with signing); MAVLink 2 trims trailing zero bytes, so real frames are never larger. A UART
sends 10 bits per byte (8N1), so it carries ``baud / 10`` bytes per second each way.
"""

from dataclasses import dataclass

from vehicles.mavlink_profile import DEFAULT_STREAM_HZ, mavlink

M = mavlink
HEADER_BYTES = 10
CRC_BYTES = 2
SIGNATURE_BYTES = 13
BITS_PER_BYTE = 10  # start + 8 data + stop
HEADROOM = 0.5  # share of the link streams may use: the rest for commands, parameters, STATUSTEXT, and a radio's own overhead (SiK ECC halves its throughput)
ESSENTIAL = (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_ATTITUDE)  # the control loop's inputs
SLOW_STEPS_HZ = (2.0, 1.0, 0.5)  # what optional streams are slowed to, in turn, on a narrow link


def frame_bytes(msgid: int, signed: bool = True) -> int:
    """Largest MAVLink 2 frame of message ``msgid`` on the wire (bytes)."""
    payload = M.mavlink_map[msgid].unpacker.size
    return HEADER_BYTES + payload + CRC_BYTES + (SIGNATURE_BYTES if signed else 0)


def capacity_bytes_per_s(baud: int) -> float:
    return baud / BITS_PER_BYTE


@dataclass(frozen=True)
class Budget:
    """Bytes per second each way for one agent <-> autopilot link."""

    downlink_Bps: float  # autopilot -> agent: telemetry streams and heartbeat
    uplink_Bps: float  # agent -> autopilot: setpoints and heartbeat
    capacity_Bps: float | None  # None: not a serial link (unknown)

    @property
    def worst_share(self) -> float | None:
        if self.capacity_Bps is None:
            return None
        return max(self.downlink_Bps, self.uplink_Bps) / self.capacity_Bps

    def describe(self) -> str:
        text = f"link budget: {self.downlink_Bps:.0f} B/s from the autopilot, {self.uplink_Bps:.0f} B/s to it"
        share = self.worst_share
        if self.capacity_Bps is not None and share is not None:
            text += f" of {self.capacity_Bps:.0f} B/s ({100 * share:.0f}% of the busier direction)"
        return text


def budget(streams_hz: dict[int, float], setpoint_hz: float, baud: int | None, signed: bool = True) -> Budget:
    """Bytes/s of ``streams_hz`` (msgid -> Hz) plus 1 Hz heartbeats down, ``setpoint_hz``
    SET_ATTITUDE_TARGETs and a 1 Hz heartbeat up."""
    heartbeat = frame_bytes(M.MAVLINK_MSG_ID_HEARTBEAT, signed)
    down = heartbeat + sum(hz * frame_bytes(m, signed) for m, hz in streams_hz.items() if hz > 0)
    up = heartbeat + setpoint_hz * frame_bytes(M.MAVLINK_MSG_ID_SET_ATTITUDE_TARGET, signed)
    return Budget(down, up, capacity_bytes_per_s(baud) if baud else None)


def plan_streams(
    control_hz: float, baud: int | None, signed: bool = True, fixed: dict[int, float] | None = None
) -> dict[int, float]:
    """Stream rates (msgid -> Hz) the agent should request: the control loop's inputs at the
    control rate, ``fixed`` ones as given, every other stream of the vehicle at its default rate,
    slowed step by step (never switched off) until the downlink fits ``HEADROOM`` of a ``baud`` link."""
    fixed = dict(fixed or {})
    keep = set(ESSENTIAL) | set(fixed)
    rates = {m: (control_hz if m in ESSENTIAL else fixed.get(m, hz)) for m, hz in DEFAULT_STREAM_HZ.items()}
    rates.update(fixed)
    if not baud:
        return rates
    limit = HEADROOM * capacity_bytes_per_s(baud)
    for slow in SLOW_STEPS_HZ:
        if budget(rates, control_hz, baud, signed).downlink_Bps <= limit:
            break
        rates = {m: (hz if m in keep else min(hz, slow)) for m, hz in rates.items()}
    return rates


def agent_stream_rates(
    url: str, control_hz: float, signed: bool, fixed: dict[int, float] | None = None
) -> tuple[dict[int, float], Budget | None]:
    """What `mission start` asks its autopilot for: the control loop's inputs at the control rate
    and the ``fixed`` rates; on a serial link (known baud) every other stream too, by
    ``plan_streams``, and the budget to print (None elsewhere: a UDP radio's width is unknown)."""
    from vehicles.mavlink_io import parse_url

    fixed = dict(fixed or {})
    parsed = parse_url(url)
    if parsed.kind != "serial":
        return {**{m: control_hz for m in ESSENTIAL}, **fixed}, None
    rates = plan_streams(control_hz, parsed.baud, signed, fixed)
    return rates, budget(rates, control_hz, parsed.baud, signed)
