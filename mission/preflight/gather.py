"""Fill ``VehicleFacts`` over MAVLink and ``BusFacts`` over zenoh. Bounded in time, read-only:
nothing here changes a parameter, a mode or the arming state.

MAVLink: our own ``Channel`` on the vehicle URL (any form, serial included) with a short loop:
heartbeats out at 1 Hz (a vehicle on ``udpin`` learns our address from them), then
REQUEST_MESSAGE for AUTOPILOT_VERSION, HOME_POSITION and GPS_RAW_INT, PARAM_REQUEST_READ for
the parameters the checks use (all at once, resent once: missing ones never answer), and a
last unsigned REQUEST_MESSAGE to see whether the autopilot obeys unsigned commands. Frames
are decoded accepting unsigned ones (so "signing off" can be seen and said), but a frame signed
with another key is refused and counted.
"""

import select
import time
from typing import Any

from mission.preflight.checks import WANTED_PARAMS
from mission.preflight.facts import BusFacts, VehicleFacts
from vehicles.mavlink_io import Channel, new_codec
from vehicles.mavlink_profile import AUTOPILOT_COMPONENT, COMPANION_COMPONENT, mavlink
from vehicles.signing import keep_on_time

M = mavlink
ANSWER_S = 1.5  # per round of requests (resent once); a 57600 radio answers well within it
PROBE_S = 1.0  # how long an unsigned command may go unanswered before we call it ignored
QUIET_S = 0.3  # no new answer for this long: the rest are not coming this round


class _Session:
    def __init__(self, url: str, source_system: int, key: bytes | None):
        self.codec = new_codec(source_system, COMPANION_COMPONENT, key, allow_unsigned=lambda *_: True)
        self.unsigned = new_codec(source_system, COMPANION_COMPONENT)
        self.channel = Channel(url, self.codec)
        self.url = url
        self.target: int | None = None
        self.heartbeats: dict[int, Any] = {}  # autopilot system -> last HEARTBEAT (pymavlink messages)
        self.latest: dict[str, Any] = {}  # message type -> last from the target
        self.acks: dict[int, Any] = {}
        self.params: dict[str, float] = {}
        self.frames = 0
        self.signed_frames = 0
        self._next_heartbeat = 0.0
        self._last_answer = time.monotonic()

    def quiet_for(self, seconds: float) -> bool:
        return time.monotonic() - self._last_answer >= seconds

    def pump(self, seconds: float, until=lambda: False) -> bool:
        """Receive for up to ``seconds`` (wall), heartbeating; True as soon as ``until()`` holds."""
        deadline = time.monotonic() + seconds
        while True:
            now = time.monotonic()
            if now >= self._next_heartbeat:
                self.send(
                    M.MAVLink_heartbeat_message(
                        M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE, 3
                    )
                )
                self._next_heartbeat = now + 1.0
            if until():
                return True
            if now >= deadline:
                return False
            socks = self.channel.sockets()
            wait = min(0.05, deadline - now, max(0.0, self._next_heartbeat - now))
            if not socks:  # a serial device gone for the moment: it is looked for again next pass
                time.sleep(wait)
                continue
            ready = select.select(socks, [], [], wait)[0]
            for sock in ready:
                for msg, _peer in self.channel.receive(sock):
                    self._on(msg)

    def _on(self, msg) -> None:
        if msg.get_srcComponent() != AUTOPILOT_COMPONENT:
            return
        src = msg.get_srcSystem()
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.autopilot == M.MAV_AUTOPILOT_INVALID:
                return
            self.heartbeats[src] = msg
        if src != self.target:
            return
        self.frames += 1
        self.signed_frames += bool(msg._header.incompat_flags & M.MAVLINK_IFLAG_SIGNED)
        self.latest[kind] = msg
        if kind in ("PARAM_VALUE", "COMMAND_ACK", "AUTOPILOT_VERSION", "HOME_POSITION"):
            self._last_answer = time.monotonic()
        if kind == "COMMAND_ACK":
            self.acks[msg.command] = msg
        elif kind == "PARAM_VALUE":
            name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode("ascii", "replace")
            self.params[name.split("\0", 1)[0]] = float(msg.param_value)

    def send(self, msg, codec=None) -> None:
        codec = codec or self.codec
        keep_on_time(codec)  # its frames share the agent's signing stream: keep them on real time
        buf = msg.pack(codec)
        codec.seq = (codec.seq + 1) % 256
        self.channel.send_bytes(buf)

    def request(self, msgid: int, codec=None) -> None:
        self.send(
            M.MAVLink_command_long_message(
                self.target, AUTOPILOT_COMPONENT, M.MAV_CMD_REQUEST_MESSAGE, 0, msgid, 0, 0, 0, 0, 0, 0
            ),
            codec,
        )

    def close(self) -> None:
        self.channel.close()


def gather_vehicle(
    url: str, vehicle_id: int, key: bytes | None = None, heartbeat_timeout_s: float = 10.0
) -> VehicleFacts:
    """Talk to the autopilot at ``url`` (it is expected to be system ``vehicle_id``; another single
    autopilot is inspected all the same so every line can be reported). Raises ``LinkUrlError``
    for a URL or device that cannot be opened; everything else ends up in the facts."""
    s = _Session(url, vehicle_id, key)
    try:
        s.pump(heartbeat_timeout_s, lambda: vehicle_id in s.heartbeats or len(s.heartbeats) > 0)
        if vehicle_id not in s.heartbeats and s.heartbeats:
            s.pump(1.2, lambda: vehicle_id in s.heartbeats)  # a second autopilot, or ours a beat late
        if not s.heartbeats:
            note = s.channel.diagnosis() or f"nothing heard in {heartbeat_timeout_s:g} s"
            if s.channel.counters.bad_signature:
                note = f"{s.channel.counters.bad_signature} frames failed the signature check: wrong key?"
            return VehicleFacts(url=str(url), key_given=key is not None, note=note)
        s.target = vehicle_id if vehicle_id in s.heartbeats else min(s.heartbeats)
        heartbeat = s.heartbeats[s.target]

        wanted_messages = {
            M.MAVLINK_MSG_ID_AUTOPILOT_VERSION: "AUTOPILOT_VERSION",
            M.MAVLINK_MSG_ID_HOME_POSITION: "HOME_POSITION",
            M.MAVLINK_MSG_ID_GPS_RAW_INT: "GPS_RAW_INT",
        }
        for _round in range(2):
            for msgid, name in wanted_messages.items():
                if name not in s.latest:
                    s.request(msgid)
            s._last_answer = time.monotonic()
            for name in WANTED_PARAMS:
                if name not in s.params:
                    s.send(M.MAVLink_param_request_read_message(s.target, AUTOPILOT_COMPONENT, name.encode(), -1))
            # Names the autopilot does not have never answer: stop once answers have paused.
            s.pump(
                ANSWER_S,
                lambda: (
                    all(n in s.latest for n in wanted_messages.values())
                    and (all(n in s.params for n in WANTED_PARAMS) or s.quiet_for(QUIET_S))
                ),
            )
        if "HOME_POSITION" not in s.latest:  # older firmware: the dedicated command
            s.send(
                M.MAVLink_command_long_message(
                    s.target, AUTOPILOT_COMPONENT, M.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0
                )
            )
            s.pump(ANSWER_S, lambda: "HOME_POSITION" in s.latest)

        # Does it obey an unsigned command? (With signing on, ArduPilot drops it silently.)
        answered = None
        if "AUTOPILOT_VERSION" in s.latest or key is None:
            s.acks.pop(M.MAV_CMD_REQUEST_MESSAGE, None)
            s.request(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, codec=s.unsigned)
            answered = s.pump(PROBE_S, lambda: M.MAV_CMD_REQUEST_MESSAGE in s.acks)

        version = s.latest.get("AUTOPILOT_VERSION")
        gps = s.latest.get("GPS_RAW_INT")
        home = s.latest.get("HOME_POSITION")
        note = ""
        if s.channel.counters.bad_signature and not s.params:
            note = "its frames fail our key's signature check: wrong --signing-key?"
        elif not s.params and key is None and s.signed_frames:
            note = "the autopilot signs and ignores unsigned requests: give --signing-key FILE"
        return VehicleFacts(
            url=str(url),
            system_id=s.target,
            other_systems=tuple(sorted(set(s.heartbeats) - {s.target})),
            mav_type=heartbeat.type,
            autopilot=heartbeat.autopilot,
            flight_sw_version=None if version is None else int(version.flight_sw_version),
            params=dict(s.params),
            params_asked=WANTED_PARAMS,
            gps_fix_type=None if gps is None else int(gps.fix_type),
            gps_satellites=None if gps is None or gps.satellites_visible == 255 else int(gps.satellites_visible),
            home=None if home is None else (home.latitude * 1e-7, home.longitude * 1e-7, home.altitude * 1e-3),
            frames_signed=s.frames > 0 and s.signed_frames == s.frames,
            unsigned_command_answered=answered,
            bad_signatures=s.channel.counters.bad_signature,
            key_given=key is not None,
            note=note,
        )
    finally:
        s.close()


def gather_bus(config, vehicle_id: int, settle_s: float = 0.7) -> BusFacts:
    """Join the bus as an observer (no liveliness token of our own) and see who is present.

    ``settle_s`` bounds the wait for presence history; it ends at once if ``vehicle_id`` shows up."""
    from mission.bus import SwarmBus
    from mission.errors import BusError

    where = f"{', '.join(config.connect) or 'the configured endpoint'} (swarm {config.swarm!r})"
    try:
        with SwarmBus(config, own_id=None, listen_all=False) as bus:
            bus.wait_until(lambda b: vehicle_id in b.alive_ids(), settle_s)
            return BusFacts(where, True, alive_ids=bus.alive_ids())
    except BusError as exc:
        return BusFacts(where, False, error=str(exc))
