"""Shared test helpers: valid messages, free ports, a `mission bus` router subprocess."""

from __future__ import annotations

import os
import queue
import signal
import socket
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path

from mission.bus import StateMessage

REPO = Path(__file__).resolve().parents[2]


def leader(aircraft_id: int = 1, **changes) -> StateMessage:
    fields = dict(
        id=aircraft_id, role="leader", time_s=12.5, x_m=20.0, y_m=-3.25, lat_deg=47.397742, lon_deg=8.545594,
        alt_m=588.0, gamma_rad=1.25, speed_mps=28.0, turn_rate_radps=1.4, out_neighbour=None, hops=0,
        root_leader=aircraft_id, seq=1,
    )  # fmt: skip
    fields.update(changes)
    return StateMessage(**fields)


def follower(aircraft_id: int = 2, out: int = 1, hops: int = 1, root: int = 1, **changes) -> StateMessage:
    return leader(aircraft_id, role="follower", out_neighbour=out, hops=hops, root_leader=root, **changes)


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def python_cmd(module: str, *args: str) -> list[str]:
    return [sys.executable, "-m", module, *args]


def spawn(cmd: list[str]) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def read_line(stream, timeout_s: float) -> str | None:
    """First line of ``stream`` within ``timeout_s`` (None on timeout or EOF)."""
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=lambda: lines.put(stream.readline()), daemon=True).start()
    try:
        return lines.get(timeout=timeout_s) or None
    except queue.Empty:
        return None


def stop(proc: subprocess.Popen, sig: int = signal.SIGTERM, timeout_s: float = 10.0) -> int:
    """Signal ``proc`` by its pid and reap it; SIGKILL if it does not end in time."""
    if proc.poll() is None:
        os.kill(proc.pid, sig)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout_s)
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()
    return proc.returncode


@dataclass
class Router:
    proc: subprocess.Popen
    endpoint: str
    banner: str


def start_router(
    attempts: int = 5, timeout_s: float = 20.0, scheme: str = "tcp", zenoh_config: Path | None = None
) -> Router:
    """`python -m mission.cli.bus` on a free loopback port, ready when it prints its line.
    ``scheme`` tls with ``zenoh_config`` (a router config from mission.bus.secure) for a secure one."""
    extra = [] if zenoh_config is None else ["--zenoh-config", str(zenoh_config)]
    for _ in range(attempts):
        endpoint = f"{scheme}/127.0.0.1:{free_port()}"
        proc = spawn(python_cmd("mission.cli.bus", "--listen", endpoint, *extra))
        banner = read_line(proc.stdout, timeout_s)
        if banner and "listening on" in banner:
            return Router(proc, endpoint, banner.strip())
        stop(proc)  # most likely the port was taken between free_port() and bind: try another
    raise RuntimeError("mission bus did not start")
