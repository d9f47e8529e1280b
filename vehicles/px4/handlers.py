"""The messages and commands a px4 vehicle acts on, as PX4 answers them (one handler each, the
shape of :mod:`vehicles.endpoint.messages` and :mod:`vehicles.endpoint.commands`).

Sources (``PX4/PX4-Autopilot``): ``src/modules/commander/Commander.cpp``
``Commander::handle_command`` (DO_SET_MODE with param2 the main mode and param3 the sub mode;
a transition that is not available: TEMPORARILY_REJECTED; a command it does not know:
UNSUPPORTED, which is what ArduPilot's 43000-43002 get) and ``Commander::disarm`` ("Disarming
denied: not landed"); ``src/modules/mavlink/mavlink_receiver.cpp``
``handle_message_set_mode`` (SET_MODE's custom_mode split into main and sub, then the same
DO_SET_MODE) and ``handle_message_set_attitude_target``.
"""

import math

from vehicles.endpoint import commands as ap_commands
from vehicles.endpoint import messages as ap_messages
from vehicles.endpoint.commands import ACCEPTED, DENIED, Reply, VehicleCommand
from vehicles.mavlink_profile import FORCE_DISARM_MAGIC
from vehicles.mavlink_profile import mavlink as M

from . import facts

REJECTED = Reply(M.MAV_RESULT_TEMPORARILY_REJECTED)


def arm_disarm(v, link, cmd: VehicleCommand) -> Reply:
    """Commander ``arm``: a mode whose requirements fail cannot be armed in (OFFBOARD without a
    fresh offboard signal: the "mode_req_offboard_signal" requirement). ``disarm``: not landed
    (ours always fly) and not forced with 21196: denied."""
    p1, p2 = cmd.params[0], _or_zero(cmd.params[1])
    if p1 == 1.0:
        if not v.armed and not v.mode_available(v.px4_mode):
            v.statustext(M.MAV_SEVERITY_CRITICAL, "Arming denied: offboard signal lost")
            return REJECTED
        v.set_armed(True)
        return ACCEPTED
    if p1 == 0.0:
        if v.armed and p2 != FORCE_DISARM_MAGIC:
            v.statustext(M.MAV_SEVERITY_CRITICAL, "Disarming denied: not landed")
            return REJECTED
        v.set_armed(False)
        return ACCEPTED
    return ap_commands.UNSUPPORTED


def do_set_mode(v, link, cmd: VehicleCommand) -> Reply:
    """param1 base mode (with CUSTOM_MODE_ENABLED), param2 main mode, param3 sub mode."""
    base, main, sub = cmd.params[0], cmd.params[1], _or_zero(cmd.params[2])
    if not all(math.isfinite(x) and x == int(x) and 0 <= x < 256 for x in (base, main, sub)):
        return DENIED
    if not int(base) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return DENIED
    return _switch(v, facts.custom_mode(int(main), int(sub)))


def _or_zero(value: float) -> float:
    """A NaN parameter is "unused" to PX4 (MAVSDK sends NaN in the parameters a command does not use)."""
    return 0.0 if math.isnan(value) else value


def _switch(v, custom: int) -> Reply:
    name = facts.MODE_NAMES.get(custom)
    if name is None or not v.mode_available(custom):
        shown = name.title() if name else f"mode {facts.split_custom_mode(custom)}"
        v.statustext(M.MAV_SEVERITY_CRITICAL, f"Switching to {shown} is currently not available")
        return REJECTED
    v.enter_px4_mode(custom)
    return ACCEPTED


def return_to_launch(v, link, cmd: VehicleCommand) -> Reply:
    return _switch(v, facts.MODES["AUTO.RTL"])


REPOSITION_CHANGE_MODE = 1  # MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, the one bit Commander takes


def do_reposition(v, link, cmd: VehicleCommand) -> Reply:
    """``Commander::handle_command`` VEHICLE_CMD_DO_REPOSITION: param2 must be exactly the
    CHANGE_MODE flag (without it, or with other bits: UNSUPPORTED), then Hold (AUTO.LOITER;
    TEMPORARILY_REJECTED if it cannot run). ``navigator_main.cpp`` (armed only): Hold loiters about
    param5/param6 (NaN: where it is) at param7 taken as AMSL whatever the frame (NaN: its
    altitude), at NAV_LOITER_RAD, clockwise (a reposition sets no radius or direction); a point
    the geofence refuses: "Reposition is outside geofence", Hold where it is."""
    flags = cmd.params[1]
    if not math.isfinite(flags) or int(flags) != REPOSITION_CHANGE_MODE:
        return ap_commands.UNSUPPORTED
    reply = _switch(v, facts.MODES["AUTO.LOITER"])
    if reply is ACCEPTED and v.armed:
        v.hold_at(cmd.x * 1e-7, cmd.y * 1e-7, cmd.z)
    return reply


# command -> (handler, indices of param1..4 that must be finite; a NaN elsewhere means "unused"):
# every other command, 43000-43002 included, is UNSUPPORTED (Commander::handle_command's default).
COMMANDS = {
    M.MAV_CMD_COMPONENT_ARM_DISARM: (arm_disarm, (0,)),
    M.MAV_CMD_DO_SET_MODE: (do_set_mode, (0, 1)),
    M.MAV_CMD_SET_MESSAGE_INTERVAL: (ap_commands.set_message_interval, (0, 1)),
    M.MAV_CMD_GET_MESSAGE_INTERVAL: (ap_commands.get_message_interval, (0,)),
    M.MAV_CMD_REQUEST_MESSAGE: (ap_commands.request_message, (0,)),
    M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: (ap_commands.request_autopilot_capabilities, ()),
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH: (return_to_launch, ()),
    M.MAV_CMD_DO_REPOSITION: (do_reposition, ()),
}


def run(v, link, cmd: VehicleCommand) -> Reply:
    entry = COMMANDS.get(cmd.command)
    if entry is None:
        return ap_commands.UNSUPPORTED
    handler, reads = entry
    if not all(math.isfinite(cmd.params[i]) for i in reads):
        return DENIED
    return handler(v, link, cmd)


def _command(v, link, msg, cmd: VehicleCommand) -> None:
    reply = run(v, link, cmd)
    if reply.result not in (M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_IN_PROGRESS):
        v.counters["commands_refused"] += 1
    link.channel.send(
        M.MAVLink_command_ack_message(cmd.command, reply.result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
    )
    if reply.followup is not None:
        link.channel.send(reply.followup)


def command_long(v, link, msg, peer) -> None:
    _command(v, link, msg, VehicleCommand.from_long(msg))


def command_int(v, link, msg, peer) -> None:
    _command(v, link, msg, VehicleCommand.from_int(msg))


def set_mode(v, link, msg, peer) -> None:
    """mavlink_receiver.cpp ``handle_message_set_mode``: a DO_SET_MODE with the custom mode's main
    and sub mode (acknowledged as that command)."""
    main, sub = facts.split_custom_mode(msg.custom_mode)
    cmd = VehicleCommand(M.MAV_CMD_DO_SET_MODE, (float(msg.base_mode), float(main), float(sub), 0.0), 0, 0, 0, 0, 0)
    _command(v, link, msg, cmd)


def set_attitude_target(v, link, msg, peer) -> None:
    v.offboard_setpoint((msg.get_srcSystem(), msg.get_srcComponent()), msg.type_mask, msg.q, msg.thrust)


def param_set(v, link, msg, peer) -> None:
    """PARAM_SET with PX4's encoding (an INT32 in param_value's bytes); refused values answered
    with the unchanged PARAM_VALUE and a STATUSTEXT saying why (ours)."""
    name = ap_messages.param_name(msg.param_id)
    if name not in v.params:
        return
    reason = v.params.set(name, v.params.from_wire(name, msg.param_value))
    if reason is not None:
        v.counters["params_refused"] += 1
        v.statustext(M.MAV_SEVERITY_WARNING, reason)
        link.channel.send(v.params.value_message(name))
        return
    v.apply_param(name)
    v.broadcast(v.params.value_message(name))


def heartbeat(v, link, msg, peer) -> None:
    v.heartbeat_from(msg.type)


HANDLERS = {
    "HEARTBEAT": heartbeat,
    "COMMAND_LONG": command_long,
    "COMMAND_INT": command_int,
    "SET_MODE": set_mode,
    "SET_ATTITUDE_TARGET": set_attitude_target,
    "PARAM_REQUEST_LIST": ap_messages.param_request_list,
    "PARAM_REQUEST_READ": ap_messages.param_request_read,
    "PARAM_SET": param_set,
    "MISSION_REQUEST_LIST": ap_messages.mission_request_list,
    "TIMESYNC": ap_messages.timesync,
}
