"""A bare MAVLink station for safety tests: its own UDP socket and codec, raw frames in and out.

Unlike ``MavlinkVehicleLink`` it sends exactly the frame it is told to (any field, signed or
not, MAVLink 1 or 2) and reads every frame the vehicle sends back, signed or not.
"""

import socket

from tests.waiting import wait_for
from vehicles.mavlink_io import new_codec
from vehicles.mavlink_profile import mavlink as M


class RawStation:
    def __init__(self, port: int, system_id=250, component_id=190, key=None, link_id=0):
        self.target = ("127.0.0.1", port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.codec = new_codec(system_id, component_id, key, link_id=link_id)
        self.parser = M.MAVLink(None)  # no key: reads signed frames without checking them
        self.parser.robust_parsing = True

    def frame(self, msg) -> bytes:
        buf = bytes(msg.pack(self.codec))
        self.codec.seq = (self.codec.seq + 1) % 256
        return buf

    def send(self, msg) -> bytes:
        buf = self.frame(msg)
        self.sock.sendto(buf, self.target)
        return buf

    def send_bytes(self, data: bytes) -> None:
        self.sock.sendto(data, self.target)

    def wait_for(self, predicate, timeout_s=3.0):
        """The first message from the vehicle with ``predicate(msg)`` true; AssertionError on timeout."""
        # Each poll blocks up to the socket's timeout for one datagram, so no sleep between polls.
        found = wait_for(lambda: self._matching(predicate), timeout_s, "such a message from the vehicle", period_s=0.0)
        return found[0]

    def _matching(self, predicate) -> tuple | None:
        """(message,) for the first message of the next datagram with ``predicate`` true, else None."""
        try:
            data, _ = self.sock.recvfrom(65535)
        except TimeoutError:
            return None
        for msg in self.parser.parse_buffer(data) or []:
            if not isinstance(msg, M.MAVLink_bad_data) and predicate(msg):
                return (msg,)
        return None

    def hello(self):
        """Announce ourselves (the vehicle sends to peers it has heard) and wait for a heartbeat."""
        self.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
        return self.wait_for(lambda m: m.get_type() == "HEARTBEAT")

    def command(self, command, *params, target=7, timeout_s=3.0):
        p = (list(params) + [0.0] * 7)[:7]
        self.send(M.MAVLink_command_long_message(target, 1, command, 0, *p))
        return self.wait_for(lambda m: m.get_type() == "COMMAND_ACK" and m.command == command, timeout_s).result

    def close(self):
        self.sock.close()
