"""Run a command-line child (`python -m mission.cli swarm ...`) so that nothing it started
outlives the test: on a KeyboardInterrupt (Ctrl-C in pytest), a timeout or any other exception
the child gets SIGINT, as a terminal Ctrl-C would give it, and time to stop its own children
(`mission swarm` stops its routers, vehicles and agents on SIGINT); only then SIGKILL.

``subprocess.run`` kills its child after a quarter second on Ctrl-C, and a SIGKILLed
`mission swarm` leaves its children (each in its own session) running: that is what this avoids.
"""

from __future__ import annotations

import os
import signal
import subprocess

GRACE_S = 60.0  # a swarm stops agents, vehicles, routers in turn, up to 5 s each, on a loaded machine


def run_cli(
    cmd: list[str], timeout: float, grace_s: float = GRACE_S, on_start=None, **popen
) -> subprocess.CompletedProcess:
    """``subprocess.run(cmd, timeout=...)`` with the child in its own session, ended by SIGINT
    and a grace period on any exception; ``on_start(proc)`` is called once it runs."""
    text = popen.pop("text", False)
    if popen.pop("capture_output", False):
        popen.setdefault("stdout", subprocess.PIPE)
        popen.setdefault("stderr", subprocess.PIPE)
    proc = subprocess.Popen(cmd, start_new_session=True, text=text, **popen)
    try:
        if on_start is not None:
            on_start(proc)
        out, err = proc.communicate(timeout=timeout)
    except BaseException:
        end_gracefully(proc, grace_s)
        raise
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def end_gracefully(proc: subprocess.Popen, grace_s: float = GRACE_S) -> None:
    """SIGINT, up to ``grace_s`` to exit, then SIGKILL to its process group."""
    if proc.poll() is None:
        try:
            os.kill(proc.pid, signal.SIGINT)
            proc.communicate(timeout=grace_s)
        except subprocess.TimeoutExpired:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.communicate(timeout=5.0)


def children_of(pid: int) -> set[int]:
    """The pids whose parent is ``pid`` now (from /proc)."""
    out = set()
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.add(int(entry))
    return out


def alive(pid: int) -> bool:
    """Is ``pid`` a running process (a zombie is not)?"""
    try:
        with open(f"/proc/{pid}/stat") as f:
            state = f.read().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"
