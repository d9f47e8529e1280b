"""A ground station's ear on one vehicle: after an agent-side fault, what did the autopilot do?

It joins the vehicle's MAVLink port as one more station (a udpin vehicle serves several), sends
a GCS heartbeat once a second, and records every STATUSTEXT with the vehicle time of the last
stamped message before it (``time_boot_ms``: the same clock as the agents' logs). It never
commands anything. On a signed vehicle it signs with the swarm's key: a signed vehicle sends
nothing but heartbeats to a station it cannot prove (vehicles/transport/udp_peers.py).
"""

from __future__ import annotations

import socket
import threading
import time

from vehicles.mavlink_profile import mavlink as M
from vehicles.signing import keep_on_time, now_timestamp

GCS_SYSTEM_ID = 254
WATCH_LINK_ID = 7  # its own signing stream, apart from the agent's and a ground station's


class StatusWatch:
    def __init__(self, vehicle_host: str, vehicle_port: int, bind_host: str = "0.0.0.0", key: bytes | None = None):
        self.target = (vehicle_host, vehicle_port)
        self.key = key  # MAVLink 2 signing secret of a signed vehicle, else None
        self.bind_host = bind_host
        self.texts: list[tuple[float, str]] = []  # (vehicle time s, text)
        self.last_time_s: float | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> StatusWatch:
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind((self.bind_host, 0))
        self._sock.settimeout(0.2)
        self._codec = M.MAVLink(None, srcSystem=GCS_SYSTEM_ID, srcComponent=M.MAV_COMP_ID_MISSIONPLANNER)
        if self.key is not None:
            signing = self._codec.signing
            signing.secret_key, signing.sign_outgoing = self.key, True
            signing.link_id, signing.timestamp = WATCH_LINK_ID, now_timestamp()
        self._thread = threading.Thread(target=self._run, name="status-watch", daemon=True)
        self._thread.start()
        return self

    def _heartbeat(self) -> None:
        hb = M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE, 3)
        keep_on_time(self._codec)
        try:
            self._sock.sendto(hb.pack(self._codec), self.target)
        except OSError:
            pass  # vehicle gone: nothing to hear

    def _run(self) -> None:
        parser = M.MAVLink(None)
        parser.robust_parsing = True
        next_hb = 0.0
        while not self._stop.is_set():
            if time.monotonic() >= next_hb:
                self._heartbeat()
                next_hb = time.monotonic() + 1.0
            try:
                data, _ = self._sock.recvfrom(65535)
            except (TimeoutError, OSError):
                continue
            try:
                msgs = parser.parse_buffer(data) or []
            except M.MAVError:
                continue
            for msg in msgs:
                boot_ms = getattr(msg, "time_boot_ms", None)
                if boot_ms is not None:
                    self.last_time_s = boot_ms * 1e-3
                elif msg.get_type() == "STATUSTEXT" and self.last_time_s is not None:
                    self.texts.append((self.last_time_s, msg.text.rstrip("\x00")))

    def first(self, contains: str, after_s: float = -1.0) -> float | None:
        """Vehicle time of the first STATUSTEXT containing ``contains`` after ``after_s``."""
        for t, text in list(self.texts):
            if t > after_s and contains in text:
                return t
        return None

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        self._sock.close()
