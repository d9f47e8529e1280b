"""The MAVLink parameter protocol, and the parameters the agent reads from its vehicle.

Every parameter the agent reads before flying (its bank limits, who steers the vehicle) is read
here, through :meth:`Parameters.get`.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

from mission.errors import LinkTimeout
from vehicles.mavlink_profile import AUTOPILOT_COMPONENT, mavlink

if TYPE_CHECKING:
    from mission.link.connection import MavlinkConnection

M = mavlink
PARAM_RESEND_S = 0.3  # parameter protocol: ask again for a PARAM_VALUE after this long
LIST_RETRIES = 3  # PARAM_REQUEST_READ rounds (by index) for values a PARAM_REQUEST_LIST lost
# The vehicle's bank limit parameters, the first it has wins: (names, scale to degrees).
BANK_LIMIT_PARAMS: tuple[tuple[tuple[str, ...], float], ...] = (
    (("CN_ROLL_LFT_DEG", "CN_ROLL_RGT_DEG"), 1.0),  # our extension (a damaged airframe's): per side
    (("ROLL_LIMIT_DEG",), 1.0),  # ArduPlane 4.5+: one symmetric limit
    (("LIM_ROLL_CD",), 0.01),  # ArduPlane before 4.5, centidegrees
    (("FW_R_LIM",), 1.0),  # PX4 fixed-wing: one symmetric limit (deg)
)


def _param_name(param_id) -> str:
    return param_id.split("\0", 1)[0] if isinstance(param_id, str) else param_id.decode().split("\0", 1)[0]


class Parameters:
    """Reads and writes of the vehicle's parameters over ``io`` (PARAM_VALUEs taken in under ``io.cond``)."""

    def __init__(self, io: MavlinkConnection):
        self._io = io
        self._values: dict[str, float] = {}
        self._indices: set[int] = set()  # PARAM_VALUE.param_index of the values in ``_values``
        self._count: int | None = None  # PARAM_VALUE.param_count: how many the vehicle has
        self._known: dict[str, float] | None = None  # the whole list, read once (:meth:`known`)
        io.on("PARAM_VALUE", self._on_value)

    def _on_value(self, msg) -> None:
        self._values[_param_name(msg.param_id)] = float(msg.param_value)
        self._indices.add(msg.param_index)
        self._count = msg.param_count

    # --- the protocol ------------------------------------------------------------------------
    def get(self, name: str, timeout_s: float = 3.0) -> float:
        """PARAM_REQUEST_READ, asked again every ``PARAM_RESEND_S`` until a PARAM_VALUE or the
        timeout (as ground stations do: one lost frame must not read as "no such parameter")."""
        io = self._io
        with io.cond:
            self._values.pop(name, None)
        deadline = time.monotonic() + timeout_s
        while True:
            io.send(M.MAVLink_param_request_read_message(io.system_id, AUTOPILOT_COMPONENT, name.encode(), -1))
            wait = min(PARAM_RESEND_S, deadline - time.monotonic())
            found = io.wait_for(lambda: name in self._values and (self._values[name],), max(0.0, wait))
            if found:
                return found[0]
            if time.monotonic() >= deadline:
                raise LinkTimeout(f"system {io.system_id}: no PARAM_VALUE for {name} within {timeout_s:g} s")

    def set(self, name: str, value: float, timeout_s: float = 3.0) -> float:
        """PARAM_SET; returns the value the vehicle reports back (it may refuse and keep the old)."""
        io = self._io
        with io.cond:
            self._values.pop(name, None)
        io.send(
            M.MAVLink_param_set_message(
                io.system_id, AUTOPILOT_COMPONENT, name.encode(), float(value), M.MAV_PARAM_TYPE_REAL32
            )
        )
        found = io.wait_for(lambda: name in self._values and (self._values[name],), timeout_s)
        if not found:
            raise LinkTimeout(f"system {io.system_id}: no PARAM_VALUE for {name} within {timeout_s:g} s")
        return found[0]

    def list(self, timeout_s: float = 5.0) -> dict[str, float]:
        """Every parameter (PARAM_REQUEST_LIST), once as many arrived as the vehicle says it has;
        values the link lost are asked for again by index (PARAM_REQUEST_READ), as ground
        stations do, up to ``LIST_RETRIES`` rounds within ``timeout_s``."""
        io = self._io
        with io.cond:
            self._values.clear()
            self._indices.clear()
            self._count = None
        deadline = time.monotonic() + timeout_s
        io.send(M.MAVLink_param_request_list_message(io.system_id, AUTOPILOT_COMPONENT))
        rounds = LIST_RETRIES + 1
        for round_ in range(rounds):
            wait = (deadline - time.monotonic()) / (rounds - round_)
            found = io.wait_for(self._complete, max(0.0, wait))
            if found:
                return found[0]
            with io.cond:
                missing: list[int] = [] if self._count is None else sorted(set(range(self._count)) - self._indices)
            if self._count is None:
                io.send(M.MAVLink_param_request_list_message(io.system_id, AUTOPILOT_COMPONENT))
            for index in missing:
                io.send(M.MAVLink_param_request_read_message(io.system_id, AUTOPILOT_COMPONENT, b"", index))
        raise LinkTimeout(f"system {io.system_id}: parameter list incomplete after {timeout_s:g} s")

    def _complete(self):
        if self._count is not None and len(self._indices) >= self._count:
            return (dict(self._values),)
        return None

    def known(self, timeout_s: float = 15.0) -> dict[str, float]:
        """The vehicle's parameters, read in one PARAM_REQUEST_LIST the first time they are needed:
        which parameters exist is then known at once, with no wait per name a vehicle lacks (an
        autopilot ignores reads of parameters it does not have)."""
        if self._known is None:
            self._known = self.list(timeout_s)
        return self._known

    # --- what the agent reads ----------------------------------------------------------------
    def bank_limits_deg(self, timeout_s: float = 15.0) -> tuple[tuple[float, float], str] | None:
        """The vehicle's own bank limits ``((left, right) degrees, parameter names)``, or None:
        the first of ``BANK_LIMIT_PARAMS`` the vehicle has (from :meth:`known`, one request).
        A real ArduPlane has one symmetric ``ROLL_LIMIT_DEG``: asymmetric limits are then the
        agent's own to keep (the scenario's, tightened by this one)."""
        values = self.known(timeout_s)
        for names, scale in BANK_LIMIT_PARAMS:
            if not all(n in values for n in names):
                continue
            limits = [values[n] * scale for n in names]
            if all(math.isfinite(v) and 0.0 < v < 90.0 for v in limits):
                left, right = limits if len(limits) == 2 else limits * 2
                return (float(left), float(right)), "/".join(names)
        return None

    def steering_owner(self, timeout_s: float = 1.0) -> int | None:
        """Who steers the vehicle now, from our extension's read-only ``CN_STEER_OWNER``:
        ``sysid*256 + compid`` of the controller whose setpoints it follows, 0 for nobody (an
        owner silent for the 3 s setpoint timeout no longer owns). None when the vehicle has no
        such parameter (a real ArduPlane: known from the one list, no wait): then ownership
        cannot be checked from here."""
        if "CN_STEER_OWNER" not in self.known():
            return None
        try:
            code = self.get("CN_STEER_OWNER", timeout_s)
        except LinkTimeout:
            return None
        return int(code) if math.isfinite(code) and code >= 0 else None
