"""The messages a vehicle acts on, one handler each: ``handler(v, link, msg, peer)`` with ``v`` the
endpoint (commands go on to the command table, :mod:`.commands`). Each reads only fields it
checks; what a handler decides goes through the endpoint's public methods.
"""

import math

from vehicles.arduplane import CN_ROLL_LEFT, CN_ROLL_RIGHT
from vehicles.mavlink_profile import DATA_STREAMS
from vehicles.mavlink_profile import mavlink as M

from . import commands, modes

# ArduPlane/GCS_MAVLink_Plane.cpp handle_set_attitude_target: the mask is inverted, then
# "attitude used or the axis's rate not ignored" forces that axis from q. Bits of the inverted mask:
_ROLL_BIT, _PITCH_BIT, _ATTITUDE_BIT = 0b00000001, 0b00000010, 0b10000000


def forced_axes(type_mask: int) -> tuple[bool, bool]:
    """``(roll forced, pitch forced)`` by a SET_ATTITUDE_TARGET ``type_mask``: mask 198 (attitude,
    pitch/yaw rate and throttle ignored) forces the roll only; 71 (attitude used) forces roll,
    pitch and yaw; 195 (roll and pitch rate, throttle and attitude ignored) forces neither:
    ArduPlane never reads the body rates themselves."""
    inverted = (type_mask ^ 0xFF) & 0b10000111
    return bool(inverted & (_ROLL_BIT | _ATTITUDE_BIT)), bool(inverted & (_PITCH_BIT | _ATTITUDE_BIT))


def set_attitude_target(v, link, msg, peer) -> None:
    """SET_ATTITUDE_TARGET -> the forced roll and pitch for :meth:`VehicleEndpoint.steer`."""
    roll_forced, pitch_forced = forced_axes(msg.type_mask)
    angles = euler_from_quaternion(msg.q) if roll_forced or pitch_forced else (0.0, 0.0)
    valid = angles is not None
    roll: float | None = None
    pitch: float | None = None
    if angles is not None:
        roll, pitch = angles
    v.steer(
        (msg.get_srcSystem(), msg.get_srcComponent()),
        roll if roll_forced else None,
        pitch if pitch_forced else None,
        valid,
    )


def heartbeat(v, link, msg, peer) -> None:
    v.gcs_heartbeat(msg.get_srcSystem())


def _command(v, link, msg, cmd: commands.VehicleCommand) -> None:
    reply = commands.run(v, link, cmd)
    if reply.result in (M.MAV_RESULT_DENIED, M.MAV_RESULT_FAILED):
        v.counters["commands_refused"] += 1
    link.channel.send(
        M.MAVLink_command_ack_message(cmd.command, reply.result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
    )
    if reply.followup is not None:
        link.channel.send(reply.followup)


def command_long(v, link, msg, peer) -> None:
    _command(v, link, msg, commands.VehicleCommand.from_long(msg))


def command_int(v, link, msg, peer) -> None:
    _command(v, link, msg, commands.VehicleCommand.from_int(msg))


def set_mode(v, link, msg, peer) -> None:
    result = modes.set_mode_result(msg.base_mode, msg.custom_mode)
    if result == M.MAV_RESULT_ACCEPTED:
        v.enter_mode(msg.custom_mode)
    # ArduPilot acks SET_MODE (a message, not a command) with command = its message id.
    link.channel.send(
        M.MAVLink_command_ack_message(
            M.MAVLINK_MSG_ID_SET_MODE, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
        )
    )


def request_data_stream(v, link, msg, peer) -> None:
    streams = (
        DATA_STREAMS
        if msg.req_stream_id == M.MAV_DATA_STREAM_ALL
        else {k: g for k, g in DATA_STREAMS.items() if k == msg.req_stream_id}
    )
    rate = min(msg.req_message_rate, v.params.specs[f"SR{link.index}_POSITION"].maximum) if msg.start_stop else 0
    for _stream, (suffix, ids) in streams.items():
        v.params.force(f"SR{link.index}_{suffix}", float(rate))
        for msgid in ids:
            v.set_stream_interval(link, msgid, 1.0 / rate if rate > 0 else 0.0)


def param_request_list(v, link, msg, peer) -> None:
    for name in v.params.order:
        link.channel.send(v.params.value_message(name))


def param_request_read(v, link, msg, peer) -> None:
    if msg.param_index >= 0:
        if msg.param_index < len(v.params.order):
            link.channel.send(v.params.value_message(v.params.order[msg.param_index]))
        return
    name = param_name(msg.param_id)
    if name in v.params:
        link.channel.send(v.params.value_message(name))


def param_set(v, link, msg, peer) -> None:
    name = param_name(msg.param_id)
    if name not in v.params:
        return  # ArduPilot ignores unknown names
    reason = v.params.set(name, float(msg.param_value))
    if reason is not None:
        v.counters["params_refused"] += 1
        v.statustext(M.MAV_SEVERITY_WARNING, reason)
        link.channel.send(v.params.value_message(name))
        return
    apply_param(v, name)
    v.broadcast(v.params.value_message(name))


def apply_param(v, name: str) -> None:
    value = v.params[name]
    if name in ("ROLL_LIMIT_DEG", CN_ROLL_LEFT, CN_ROLL_RIGHT):
        v.apply_bank_limits()
    elif name == "AIRSPEED_CRUISE":
        v.backend.command_airspeed(value)
    elif name.startswith(("RTL_", "FENCE_")) and v.mode == modes.RTL:
        v.start_mode(modes.RTL)  # fly the new RTL circle and altitude now
    elif name.startswith("SR"):
        index, suffix = name[2:].split("_", 1)
        link = v.links[int(index)]
        for _stream, (group, ids) in DATA_STREAMS.items():
            if group == suffix:
                for msgid in ids:
                    v.set_stream_interval(link, msgid, 1.0 / value if value > 0 else 0.0)


def mission_request_list(v, link, msg, peer) -> None:
    link.channel.send(M.MAVLink_mission_count_message(msg.get_srcSystem(), msg.get_srcComponent(), 0, msg.mission_type))


def timesync(v, link, msg, peer) -> None:
    if msg.tc1 == 0:
        link.channel.send(M.MAVLink_timesync_message(int(v.sim_s * 1e9), msg.ts1))


HANDLERS = {
    "HEARTBEAT": heartbeat,
    "COMMAND_LONG": command_long,
    "COMMAND_INT": command_int,
    "SET_MODE": set_mode,
    "SET_ATTITUDE_TARGET": set_attitude_target,
    "REQUEST_DATA_STREAM": request_data_stream,
    "PARAM_REQUEST_LIST": param_request_list,
    "PARAM_REQUEST_READ": param_request_read,
    "PARAM_SET": param_set,
    "MISSION_REQUEST_LIST": mission_request_list,
    "TIMESYNC": timesync,
}


def euler_from_quaternion(q) -> tuple[float, float] | None:
    """``(roll, pitch)`` (rad) of a unit quaternion ``(w, x, y, z)``; None if q is not one (ours:
    ArduPlane takes any q; a non-unit one is no attitude, so it is dropped and counted)."""
    w, x, y, z = q
    norm2 = w * w + x * x + y * y + z * z
    if not math.isfinite(norm2) or abs(norm2 - 1.0) > 0.05:
        return None
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return roll, pitch


def roll_from_quaternion(q) -> float | None:
    """Roll (rad) of a unit quaternion ``(w, x, y, z)``; None if q is not one."""
    angles = euler_from_quaternion(q)
    return None if angles is None else angles[0]


def param_name(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return raw.split("\0", 1)[0].strip()
