"""The MAVLink half of bench_flood (``--mavlink``): strangers flood a signed vehicle's sockets.

A signed mock vehicle serves ``udpin`` and ``tcpin`` (its own thread); a signed ground station
on UDP heartbeats at 1 Hz and counts the positions it gets. For the middle third of the run a
seeded flood comes from 512 source ports (more than the parser cap): garbage, unsigned
heartbeats, frames signed with the wrong key, unsigned RADIO_STATUS claiming the vehicle's id,
and 8 TCP clients trickling a byte each (reconnecting when dropped). Reported: the station's
positions per second before, during and after; what the vehicle kept (parsers, destinations,
TCP clients) at its worst; the bytes sent back to the flood's ports against the bytes it sent
(the reflection factor); and whether the station still commands the vehicle (signed SET_MODE).
"""

from __future__ import annotations

import random
import socket
import threading
import time

from vehicles.backend import InitialState
from vehicles.endpoint import VehicleEndpoint
from vehicles.mavlink_io import new_codec, signing_key
from vehicles.mavlink_profile import mavlink as M
from vehicles.registry import make_backend

KEY = signing_key("bench flood")
HOME = (47.397742, 8.545594, 488.0)
POOL = 512  # flood source ports


def _frame(codec, msg) -> bytes:
    buf = bytes(msg.pack(codec))
    codec.seq = (codec.seq + 1) % 256
    return buf


def _vehicle() -> VehicleEndpoint:
    initial = InitialState(HOME[0], HOME[1], HOME[2] + 100.0, HOME[2], 0.0, 20.0, 0.6, 0.6)
    return VehicleEndpoint(
        make_backend("mock", initial),
        system_id=7,
        urls=["udpin:127.0.0.1:0", "tcpin:127.0.0.1:0"],
        home=HOME,
        signing_key=KEY,
    ).start()


def _flood_frames(rng: random.Random) -> list[bytes]:
    """What the flood sends, in a seeded order."""
    unsigned, wrong, radio = new_codec(250, 190), new_codec(251, 190, signing_key("guess")), new_codec(7, 1)
    hb = M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)
    out = []
    for k in range(4096):
        kind = k % 4
        if kind == 0:
            out.append(rng.randbytes(rng.randint(1, 120)))
        elif kind == 1:
            out.append(_frame(unsigned, hb))
        elif kind == 2:
            out.append(_frame(wrong, M.MAVLink_set_mode_message(7, 1, 11)))
        else:
            out.append(_frame(radio, M.MAVLink_radio_status_message(200, 180, 100, 60, 55, 0, 0)))
    rng.shuffle(out)
    return out


def _flood(udp_target, tcp_target, rate: float, stop: threading.Event, seed: int, tally: dict) -> None:
    rng = random.Random(seed)
    frames = _flood_frames(rng)
    pool = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(POOL)]
    for sock in pool:
        sock.bind(("127.0.0.1", 0))
        sock.setblocking(False)
    tricklers: list[socket.socket] = []
    sent = n = 0
    t0 = time.perf_counter()
    while not stop.is_set():
        data = frames[n % len(frames)]
        pool[n % POOL].sendto(data, udp_target)
        sent += len(data)
        n += 1
        if n % 256 == 0:
            for sock in pool:  # what came back to the flood's addresses
                while True:
                    try:
                        tally["reflected"] += len(sock.recv(65535))
                    except OSError:
                        break
            tricklers = [s for s in tricklers if _trickle(s)]
            while len(tricklers) < 8:
                try:
                    tricklers.append(socket.create_connection(tcp_target, timeout=1.0))
                except OSError:
                    break
            time.sleep(max(0.0, n / rate - (time.perf_counter() - t0)))
    tally.update(flood_bytes=sent, flood_datagrams=n, flood_s=time.perf_counter() - t0)
    for sock in pool + tricklers:
        sock.close()


def _trickle(sock: socket.socket) -> bool:
    """Send one byte; False once the vehicle has closed the connection."""
    try:
        sock.setblocking(False)
        sock.send(b"\xfd")
        return sock.recv(65535) != b""
    except BlockingIOError:
        return True
    except OSError:
        sock.close()
        return False


def run(rate: float, seconds: float, seed: int = 23) -> dict:
    vehicle = _vehicle()
    udp_link, tcp_link = vehicle.links[0].channel, vehicle.links[1].channel
    udp_target, tcp_target = udp_link.local_address, tcp_link.local_address
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    gcs.settimeout(0.05)
    codec, parser = new_codec(255, 190, KEY), M.MAVLink(None)
    stop, tally = threading.Event(), {"reflected": 0}
    flood = threading.Thread(target=_flood, args=(udp_target, tcp_target, rate, stop, seed, tally), daemon=True)
    phases = {"before": 0, "flood": 0, "after": 0}
    worst = {"parsers": 0, "udp_destinations": 0, "tcp_clients": 0}
    third, t0, next_hb = seconds / 3, time.monotonic(), 0.0
    while (now := time.monotonic() - t0) < seconds:
        phase = "before" if now < third else "flood" if now < 2 * third else "after"
        if phase == "flood" and flood.ident is None:
            flood.start()
        if phase == "after":
            stop.set()
        if now >= next_hb:
            gcs.sendto(
                _frame(codec, M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)),
                udp_target,
            )
            next_hb += 1.0
        try:
            data = gcs.recv(65535)
        except TimeoutError:
            data = b""
        phases[phase] += sum(m.get_type() == "GLOBAL_POSITION_INT" for m in parser.parse_buffer(data) or [])
        worst["parsers"] = max(worst["parsers"], len(udp_link._parsers))
        worst["udp_destinations"] = max(worst["udp_destinations"], len(udp_link._peers.heard))
        worst["tcp_clients"] = max(worst["tcp_clients"], len(tcp_link._streams))
    flood.join(5.0)
    gcs.sendto(_frame(codec, M.MAVLink_set_mode_message(7, 1, 12)), udp_target)  # LOITER, signed
    deadline = time.monotonic() + 3.0
    while vehicle.mode_name != "LOITER" and time.monotonic() < deadline:
        time.sleep(0.01)
    commanded = vehicle.mode_name == "LOITER"
    stats = vehicle.stats()
    vehicle.stop()
    gcs.close()
    sent = max(tally.get("flood_bytes", 0), 1)
    return {
        "positions_per_s": {k: v / third for k, v in phases.items()},
        "worst": worst,
        "flood": {k: tally.get(k, 0) for k in ("flood_datagrams", "flood_bytes", "flood_s")},
        "reflected_bytes": tally["reflected"],
        "reflection_factor": tally["reflected"] / sent,
        "station_still_commands": commanded,
        "duplicate_system": stats["duplicate_system"],
        "vehicle_counters": {k: v for k, v in stats.items() if k.startswith(("link0_", "link1_tcp"))},
    }
