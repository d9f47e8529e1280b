"""The messages a vehicle acts on, one handler each: ``handler(v, link, msg, peer)`` with ``v`` the
endpoint (commands go on to the command table, :mod:`.commands`). Each reads only fields it
checks; what a handler decides goes through the endpoint's public methods.
"""

import math

from vehicles.mavlink_profile import (
    ATT_IGNORE_ATTITUDE,
    ATT_IGNORE_ROLL_RATE,
    ATT_IGNORE_YAW_RATE,
    DATA_STREAMS,
)
from vehicles.mavlink_profile import mavlink as M

from . import commands, modes


def set_attitude_target(v, link, msg, peer) -> None:
    """SET_ATTITUDE_TARGET -> a bank or a turn-rate demand for :meth:`VehicleEndpoint.steer`."""
    mask = msg.type_mask
    roll = roll_from_quaternion(msg.q)
    if not mask & ATT_IGNORE_ATTITUDE or (not mask & ATT_IGNORE_ROLL_RATE and roll is not None):
        # Full attitude (PX4 form) or ArduPlane's roll-only form: the bank is q's roll.
        demand = ("bank", roll) if roll is not None else None
    elif not mask & ATT_IGNORE_YAW_RATE:
        demand = ("yaw_rate", msg.body_yaw_rate) if math.isfinite(msg.body_yaw_rate) else None
    else:
        demand = None  # nothing it could fly
    v.steer((msg.get_srcSystem(), msg.get_srcComponent()), demand)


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
    if name in ("ROLL_LIM_LFT_DEG", "ROLL_LIM_RGT_DEG"):
        v.backend.set_bank_limits(
            math.radians(v.params["ROLL_LIM_LFT_DEG"]), math.radians(v.params["ROLL_LIM_RGT_DEG"])
        )
    elif name == "AIRSPEED_CRUISE":
        v.backend.command_airspeed(value)
    elif name.startswith(("RTL_", "FENCE_")) and v.mode == modes.RTL:
        v.enter_mode(modes.RTL)  # fly the new RTL circle and altitude now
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


def roll_from_quaternion(q) -> float | None:
    """Roll (rad) of a unit quaternion ``(w, x, y, z)``; None if q is not one."""
    w, x, y, z = q
    norm2 = w * w + x * x + y * y + z * z
    if not math.isfinite(norm2) or abs(norm2 - 1.0) > 0.05:
        return None
    return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


def param_name(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return raw.split("\0", 1)[0].strip()
