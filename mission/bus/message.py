"""The swarm state message (schema 1): one aircraft's state as its neighbours need it.

Wire form: a MessagePack array in the field order below, the schema version first (a msgspec
array-like tagged struct; the tag *is* the version). See ``docs/reference/bus.md`` for the table a
third party needs. Decoding is strict: anything that is not a well-formed, finite,
self-consistent schema-1 state raises :class:`MessageRejected` carrying a :class:`DropReason`.
"""

from __future__ import annotations

import math
from typing import Literal

import msgspec

from mission.bus.drop import DropReason
from mission.bus.keys import ID_MAX, ID_MIN
from mission.bus.strict import decode_strict
from mission.errors import MessageRejected  # its home is mission.errors (one root); importable from here

SCHEMA_VERSION = 1  # fields appended since (pilot_override, nonce) are optional: still schema 1
# A schema-1 message is ~125 bytes; anything far larger is not ours and is refused before parsing.
MAX_PAYLOAD_BYTES = 256
SEQ_MAX = 2**63 - 1
NONCE_MAX = 2**63 - 1
HOPS_MAX = ID_MAX  # a path to a leader cannot visit more aircraft than exist

Role = Literal["leader", "follower"]


class StateMessage(msgspec.Struct, array_like=True, frozen=True, gc=False, tag=SCHEMA_VERSION):
    """One aircraft's state. Local frame ENU (m) about the scenario origin; angles in radians.

    ``time_s`` is the vehicle's (simulated or autopilot) time stamp of the telemetry this state
    came from, not wall time. ``gamma_rad`` is CCW from east (any finite value; receivers wrap).
    ``turn_rate_radps`` is d(gamma)/dt, positive = left. ``out_neighbour`` is the aircraft this one
    steers from (None for a leader or a follower that has none yet); ``hops`` the number of edges
    to a leader along out-neighbours (0 for a leader, None when there is no path); ``root_leader``
    the leader at the end of that path (None when there is no path). ``seq`` counts the sender's
    messages within its session ``nonce`` (a random number drawn when the sender's bus opens: a
    restart is a new nonce, so ordering restarts with it); the bus stamps both on publish.
    ``pilot_override`` (optional): someone else took the vehicle out of GUIDED and this agent is
    not steering it (docs/guides/safety.md). ``course_rad`` / ``ground_speed_mps`` (optional, appended for
    guidance in wind, docs/guides/wind.md): the course over ground (CCW from east) and the ground
    speed; ``gamma_rad`` is the course as well and ``speed_mps`` the airspeed, so a peer that
    sends neither (an older agent) is read with ``ground_speed_mps`` falling back to ``speed_mps``.
    """

    id: int
    role: Role
    time_s: float
    x_m: float
    y_m: float
    lat_deg: float
    lon_deg: float
    alt_m: float
    gamma_rad: float
    speed_mps: float
    turn_rate_radps: float
    out_neighbour: int | None
    hops: int | None
    root_leader: int | None
    seq: int = 0
    pilot_override: bool = False
    nonce: int = 0
    course_rad: float | None = None
    ground_speed_mps: float | None = None
    mode: str = ""  # the vehicle's mode by its autopilot's name ("GUIDED", "OFFBOARD"); "" unknown
    autopilot: str = ""  # "arduplane", "px4" (the agent's link profile); "" unknown


NAME_MAX = 16  # characters of the appended mode and autopilot names (the message stays < 256 bytes)

_FLOAT_FIELDS = (
    "time_s", "x_m", "y_m", "lat_deg", "lon_deg", "alt_m", "gamma_rad", "speed_mps", "turn_rate_radps",
)  # fmt: skip

_encoder = msgspec.msgpack.Encoder()
_decoder = msgspec.msgpack.Decoder(StateMessage)


def _is_id(value: object) -> bool:
    return isinstance(value, int) and ID_MIN <= value <= ID_MAX


def validate(msg: StateMessage) -> StateMessage:
    """Return ``msg`` if finite, in range and self-consistent; raise MessageRejected otherwise."""
    # Every sample of every peer comes through here (~1000/s at N = 50), so the common case (a
    # good message) is one expression of comparisons: the rules of check_fully() for a valid
    # message, stricter where that is cheaper (``type(x) is int``). Anything it does not pass
    # goes to check_fully() (also a wrong type), which decides and says why. A finite sum means every term is finite
    # (a NaN or an infinity makes the sum NaN or infinite; an overflow only sends it the long way).
    try:
        ident, out, root, hops = msg.id, msg.out_neighbour, msg.root_leader, msg.hops
        if (
            math.isfinite(
                msg.time_s + msg.x_m + msg.y_m + msg.lat_deg + msg.lon_deg + msg.alt_m + msg.gamma_rad + msg.speed_mps
                + msg.turn_rate_radps
            )
            and type(ident) is int and ID_MIN <= ident <= ID_MAX
            and -90.0 <= msg.lat_deg <= 90.0 and -180.0 <= msg.lon_deg <= 180.0
            and msg.speed_mps >= 0.0 and msg.time_s >= 0.0
            and type(msg.seq) is int and 0 <= msg.seq <= SEQ_MAX
            and type(msg.nonce) is int and 0 <= msg.nonce <= NONCE_MAX
            and (msg.ground_speed_mps is None or 0.0 <= msg.ground_speed_mps < math.inf)
            and (msg.course_rad is None or math.isfinite(msg.course_rad))
            and type(msg.mode) is str and len(msg.mode) <= NAME_MAX
            and type(msg.autopilot) is str and len(msg.autopilot) <= NAME_MAX
            and (
                (hops == 0 and root == ident and out is None)
                if msg.role == "leader"
                else (
                    (hops is None and root is None and (out is None or (type(out) is int and ID_MIN <= out <= ID_MAX and out != ident)))
                    or (
                        type(hops) is int and 1 <= hops <= HOPS_MAX
                        and type(root) is int and ID_MIN <= root <= ID_MAX and root != ident
                        and type(out) is int and ID_MIN <= out <= ID_MAX and out != ident
                    )
                )
            )
        ):  # fmt: skip
            return msg
    except TypeError:
        pass  # a value of the wrong type: check_fully() raises what the rules say
    return check_fully(msg)


def check_fully(msg: StateMessage) -> StateMessage:
    """:func:`validate`, rule by rule: returns ``msg`` or raises MessageRejected with the first rule broken."""
    for name in _FLOAT_FIELDS:
        if not math.isfinite(getattr(msg, name)):
            raise MessageRejected(DropReason.NON_FINITE, f"{name} is {getattr(msg, name)!r}")

    def bad(detail: str) -> MessageRejected:
        return MessageRejected(DropReason.INVALID, f"aircraft {msg.id!r}: {detail}")

    for name in ("course_rad", "ground_speed_mps"):
        value = getattr(msg, name)
        if value is not None and not (isinstance(value, float | int) and math.isfinite(value)):
            raise MessageRejected(DropReason.NON_FINITE, f"{name} is {value!r}")
    if msg.ground_speed_mps is not None and msg.ground_speed_mps < 0.0:
        raise bad("ground_speed_mps must be >= 0")
    if not _is_id(msg.id):
        raise bad(f"id must be in {ID_MIN}..{ID_MAX}")
    if not -90.0 <= msg.lat_deg <= 90.0 or not -180.0 <= msg.lon_deg <= 180.0:
        raise bad(f"lat/lon ({msg.lat_deg}, {msg.lon_deg}) out of range")
    if msg.speed_mps < 0.0 or msg.time_s < 0.0:
        raise bad("speed_mps and time_s must be >= 0")
    if not 0 <= msg.seq <= SEQ_MAX:
        raise bad(f"seq {msg.seq} outside 0..2**63-1")
    if not 0 <= msg.nonce <= NONCE_MAX:
        raise bad(f"nonce {msg.nonce} outside 0..2**63-1")
    if len(msg.mode) > NAME_MAX or len(msg.autopilot) > NAME_MAX:
        raise bad(f"mode/autopilot names longer than {NAME_MAX} characters")
    if msg.out_neighbour is not None and (not _is_id(msg.out_neighbour) or msg.out_neighbour == msg.id):
        raise bad(f"out_neighbour {msg.out_neighbour} must be another aircraft id or None")
    if msg.root_leader is not None and not _is_id(msg.root_leader):
        raise bad(f"root_leader {msg.root_leader} must be an aircraft id or None")
    if msg.hops is not None and not 0 <= msg.hops <= HOPS_MAX:
        raise bad(f"hops {msg.hops} outside 0..{HOPS_MAX}")
    if msg.role == "leader":
        if msg.hops != 0 or msg.root_leader != msg.id or msg.out_neighbour is not None:
            raise bad("a leader is a sink: hops 0, root_leader its own id, no out_neighbour")
    else:
        if msg.hops == 0 or msg.root_leader == msg.id:
            raise bad("a follower cannot be its own leader (hops 0 / root_leader == id)")
        if (msg.hops is None) != (msg.root_leader is None):
            raise bad("hops and root_leader must both be set (path to a leader) or both None")
        if msg.hops is not None and msg.out_neighbour is None:
            raise bad("a follower with a path to a leader must name its out_neighbour")
    return msg


def encode(msg: StateMessage) -> bytes:
    """MessagePack bytes of a valid ``msg``; raises MessageRejected if ``msg`` would be refused."""
    return _encoder.encode(validate(msg))


def decode(payload: bytes) -> StateMessage:
    """The StateMessage in ``payload``; raises MessageRejected (never anything else) if refused."""
    return decode_strict(payload, _decoder, max_bytes=MAX_PAYLOAD_BYTES, version=SCHEMA_VERSION, validate=validate)
