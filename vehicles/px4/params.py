"""The px4 vehicle's parameter table: PX4's names and ranges, PX4's integer encoding on the wire,
and the ArduPlane-named view the endpoint's shared core reads (:data:`facts.CORE_ALIASES`).

PX4 sends and takes an INT32 parameter as its four bytes in PARAM_VALUE.param_value's float
(``src/modules/mavlink/mavlink_parameters.cpp`` ``MavlinkParametersManager::send_param`` copies
the int32 with memcpy; ``handle_message`` PARAM_SET stores the bytes as they came), where
ArduPilot casts the value to a float.
"""

import struct

from vehicles.endpoint.params import INT32, REAL32, CrossCheck, ParamSpec, ParamStore
from vehicles.mavlink_profile import mavlink

from . import facts, failsafe


def param_specs(bank_max_deg: float) -> tuple:
    """PX4's parameters our vehicle has, with PX4's ``@min``/``@max`` (MAV_SYS_ID read-only: it is
    the aircraft id). ``bank_max_deg``: not used for a range (PX4's FW_R_LIM is 35..65 whatever the
    airframe); the airframe's physical limits still clip."""
    del bank_max_deg
    return (
        ParamSpec("MAV_SYS_ID", INT32, 1, 250, read_only=True, doc="system id (the aircraft id)"),
        ParamSpec("FW_R_LIM", REAL32, 35, 65, doc="maximum roll angle setpoint (deg)"),
        ParamSpec("FW_P_LIM_MAX", REAL32, 0, 60, doc="maximum pitch angle setpoint (deg)"),
        ParamSpec("FW_P_LIM_MIN", REAL32, -60, 0, doc="minimum pitch angle setpoint (deg)"),
        ParamSpec("FW_AIRSPD_MIN", REAL32, 0.5, 100, doc="minimum airspeed (m/s)"),
        ParamSpec("FW_AIRSPD_TRIM", REAL32, 0.5, 100, doc="trim (cruise) airspeed (m/s)"),
        ParamSpec("FW_AIRSPD_MAX", REAL32, 0.5, 100, doc="maximum airspeed (m/s)"),
        ParamSpec("FW_THR_TRIM", REAL32, 0, 1, doc="trim throttle: holds FW_AIRSPD_TRIM level"),
        ParamSpec("FW_THR_MIN", REAL32, 0, 1, doc="minimum throttle"),
        ParamSpec("FW_THR_MAX", REAL32, 0, 1, doc="maximum throttle"),
        ParamSpec("FW_T_SINK_MAX", REAL32, 2, 15, doc="maximum sink rate (m/s): ours, the sink at zero thrust"),
        ParamSpec("COM_OF_LOSS_T", REAL32, 0, 60, doc="offboard lost after this long without setpoints (s)"),
        ParamSpec("COM_OBL_RC_ACT", INT32, 0, 7, doc="offboard loss: 0 Position, 1 Altitude, 2 Stab, 3 Return, 5 Hold"),
        ParamSpec("NAV_RCL_ACT", INT32, 1, 6, doc="RC loss: 1 Hold, 2 Return (3 Land, 5 Terminate, 6 Disarm)"),
        ParamSpec("NAV_DLL_ACT", INT32, 0, 6, doc="GCS link loss: 0 off, 1 Hold, 2 Return (3, 5, 6 as NAV_RCL_ACT)"),
        ParamSpec("COM_RC_LOSS_T", REAL32, 0, 35, doc="RC lost after this long without input (s)"),
        ParamSpec("COM_DL_LOSS_T", INT32, 5, 300, doc="GCS lost after this long without its heartbeat (s)"),
        ParamSpec("COM_RCL_EXCEPT", INT32, 0, 7, doc="RC loss ignored in: bit 0 Mission, 1 Hold/auto, 2 Offboard"),
        ParamSpec("COM_DLL_EXCEPT", INT32, 0, 7, doc="GCS loss ignored in: bit 0 Mission, 1 Hold/auto, 2 Offboard"),
        ParamSpec("COM_RC_IN_MODE", INT32, 0, 4, doc="RC input: 0 RC, 1 joystick, 2 both, 3 first, 4 disabled"),
        ParamSpec("COM_FAIL_ACT_T", REAL32, 0, 25, doc="Hold this long before a failsafe's action (s)"),
        ParamSpec("NAV_LOITER_RAD", REAL32, 25, 1000, doc="loiter radius (m) of Hold and Return"),
        # @max 150 in rtl_params.c is advisory (PX4's param_set does not enforce the metadata's
        # range; QGroundControl warns): our layers reach 180 m, so ours refuses only beyond 1000.
        ParamSpec("RTL_RETURN_ALT", REAL32, 0, 1000, doc="Return altitude above home (m)"),
        ParamSpec("GF_ACTION", INT32, 0, 3, doc="geofence breach: 0 none, 1 warning, 2 Hold, 3 Return"),
        ParamSpec("GF_MAX_HOR_DIST", REAL32, 0, 10000, doc="geofence: max distance from home (m), 0 off"),
        ParamSpec("GF_MAX_VER_DIST", REAL32, 0, 10000, doc="geofence: max height above home (m), 0 off"),
    )


CROSS_CHECKS = (
    CrossCheck(
        ("FW_AIRSPD_MIN", "FW_AIRSPD_TRIM", "FW_AIRSPD_MAX"),
        lambda v: v["FW_AIRSPD_MIN"] <= v["FW_AIRSPD_TRIM"] <= v["FW_AIRSPD_MAX"],
        "FW_AIRSPD_TRIM outside FW_AIRSPD_MIN..MAX",
    ),
    CrossCheck(
        ("FW_THR_MIN", "FW_THR_TRIM", "FW_THR_MAX"),
        lambda v: v["FW_THR_MIN"] <= v["FW_THR_TRIM"] <= v["FW_THR_MAX"],
        "FW_THR_TRIM outside FW_THR_MIN..MAX",
    ),
    # Land (4), Terminate (6) and Disarm (7) are PX4 actions our airborne-only vehicle cannot fly.
    CrossCheck(
        ("COM_OBL_RC_ACT",),
        lambda v: int(v["COM_OBL_RC_ACT"]) in facts.OBL_FALLBACK,
        "COM_OBL_RC_ACT 4, 6, 7 not emulated",
    ),
    CrossCheck(
        ("NAV_RCL_ACT", "NAV_DLL_ACT"),
        lambda v: int(v["NAV_RCL_ACT"]) in failsafe.FLOWN and int(v["NAV_DLL_ACT"]) in (0, *failsafe.FLOWN),
        "NAV_RCL_ACT/NAV_DLL_ACT 3, 5, 6 (Land, Terminate, Disarm) not emulated",
    ),
)


def initial_values(system_id: int, physical_deg: tuple[float, float], cruise_mps: float, airspeeds) -> dict:
    lo, hi = airspeeds
    return {
        **facts.DEFAULTS,
        "MAV_SYS_ID": float(system_id),
        "FW_R_LIM": float(min(65.0, max(35.0, max(physical_deg)))),
        "FW_AIRSPD_MIN": float(lo),
        "FW_AIRSPD_TRIM": float(cruise_mps),
        "FW_AIRSPD_MAX": float(hi),
    }


def float_bits_of_int(value: int) -> float:
    """The float whose four bytes are the int32 ``value`` (PX4's PARAM_VALUE encoding)."""
    return struct.unpack("<f", struct.pack("<i", int(value)))[0]


def int_of_float_bits(value: float) -> int:
    """The int32 carried in ``value``'s four bytes."""
    return struct.unpack("<i", struct.pack("<f", float(value)))[0]


class Px4ParamStore(ParamStore):
    """PX4's parameters; reads by an ArduPlane name the shared core uses are answered in PX4's
    (``__contains__`` knows PX4's names only, so the core's ``CN_*`` extensions are absent)."""

    def __init__(self, specs, values):
        super().__init__(specs, values, CROSS_CHECKS)

    def __getitem__(self, name: str) -> float:
        alias = facts.CORE_ALIASES.get(name)
        if alias is None:
            return self.values[name]
        return self.values[alias] if isinstance(alias, str) else float(alias)

    def wire_value(self, name: str) -> float:
        """param_value as PX4 sends it: INT32 bytewise, REAL32 as it is."""
        value = self.values[name]
        return float_bits_of_int(int(value)) if self.specs[name].type == INT32 else value

    def from_wire(self, name: str, param_value: float) -> float:
        """The value a PARAM_SET's param_value stands for."""
        return float(int_of_float_bits(param_value)) if self.specs[name].type == INT32 else float(param_value)

    def value_message(self, name: str):
        spec = self.specs[name]
        return mavlink.MAVLink_param_value_message(
            name.encode(), self.wire_value(name), spec.type, len(self.order), self.index(name)
        )
