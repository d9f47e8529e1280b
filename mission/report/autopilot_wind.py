"""The autopilot's own wind estimate, read back from an agent's ``.tlog`` (the frames it heard):
ArduPilot's WIND (168) or PX4's WIND_COV (231), on the vehicle's clock.

The log is walked frame by frame by the lengths in the MAVLink headers and only the few frames
needed are decoded (SYSTEM_TIME for the clock, the wind messages), so a long flight's log is read
in a fraction of a second; a torn or foreign byte ends the walk at the last whole frame.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np

SYSTEM_TIME, WIND, WIND_COV = 2, 168, 231
_STAMP = struct.Struct(">Q")  # a record's prefix: microseconds since the Unix epoch (vehicles.tlog)
_PAYLOADS = {
    SYSTEM_TIME: struct.Struct("<QI"),  # time_unix_usec, time_boot_ms
    WIND: struct.Struct("<fff"),  # direction (from, deg), speed, speed_z
    WIND_COV: struct.Struct("<Qff"),  # time_usec, wind_x (north), wind_y (east)
}


def _frames(data: bytes):
    """(stamp_s, msgid, payload) of each whole frame in a tlog's bytes."""
    i, n = 0, len(data)
    while i + 8 + 8 <= n:
        stamp = _STAMP.unpack_from(data, i)[0] * 1e-6
        j = i + 8
        magic, length = data[j], data[j + 1]
        if magic == 0xFD:  # MAVLink 2: 10-byte header, 24-bit id, optional 13-byte signature
            header, msgid = 10, data[j + 7] | data[j + 8] << 8 | data[j + 9] << 16
            size = header + length + 2 + (13 if data[j + 2] & 1 else 0)
        elif magic == 0xFE:  # MAVLink 1
            header, msgid = 6, data[j + 5]
            size = header + length + 2
        else:
            return
        if j + size > n:
            return
        yield stamp, msgid, data[j + header : j + header + length]
        i = j + size


def _decode(msgid: int, payload: bytes) -> tuple:
    fmt = _PAYLOADS[msgid]
    return fmt.unpack(payload[: fmt.size].ljust(fmt.size, b"\0"))  # MAVLink 2 trims trailing zeros


def wind_samples(path: Path) -> np.ndarray:
    """``(K, 3)``: vehicle seconds, wind north, wind east (m/s, where it blows TO) of every wind
    message in the tlog at ``path``; empty when there are none (or no SYSTEM_TIME to date them)."""
    epoch, pending = None, []
    for stamp, msgid, payload in _frames(Path(path).read_bytes()):
        if msgid not in _PAYLOADS:
            continue
        values = _decode(msgid, payload)
        if msgid == SYSTEM_TIME:
            if values[0] > 0 and epoch is None:
                epoch = values[0] * 1e-6 - values[1] * 1e-3  # the vehicle's boot, Unix time
            continue
        if msgid == WIND:
            direction, speed = math.radians(values[0]), values[1]  # where it comes FROM
            north, east = -speed * math.cos(direction), -speed * math.sin(direction)
        else:
            north, east = values[1], values[2]
        pending.append((stamp, north, east))
    if epoch is None:
        return np.empty((0, 3))
    rows = [(stamp - epoch, north, east) for stamp, north, east in pending]
    return np.array(rows, dtype=float).reshape(-1, 3)


def estimated_wind(paths, t_from: float, t_to: float) -> dict | None:
    """The mean of the autopilot's estimates between vehicle times ``t_from`` and ``t_to`` over
    the tlogs ``paths``: ``{"speed", "from_deg", "samples"}``, or None when it sent none."""
    found = [s for p in paths if Path(p).is_file() for s in [wind_samples(p)] if s.size]
    if not found:
        return None
    s = np.concatenate(found)
    s = s[(s[:, 0] >= t_from) & (s[:, 0] <= t_to)]
    if s.shape[0] == 0:
        return None
    north, east = float(np.mean(s[:, 1])), float(np.mean(s[:, 2]))
    return {
        "speed": round(math.hypot(north, east), 2),
        "from_deg": round(math.degrees(math.atan2(-east, -north)) % 360.0, 1),
        "samples": int(s.shape[0]),
    }
