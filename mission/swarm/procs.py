"""Child processes of `mission swarm`: spawned (never forked after zenoh opens), each in its own
session so a terminal Ctrl-C reaches only the orchestrator, which then stops them in order.
Every child is ended by its own pid.

Each child is also registered until it is stopped, and :func:`end_leftovers` (run at interpreter
exit, so also when a KeyboardInterrupt or a failing test ends the process before ``stop``)
ends any still running, each by its own process group (its session: the child and what it
started, nothing else). A SIGKILLed orchestrator runs nothing; its children then outlive it.
"""

from __future__ import annotations

import atexit
import os
import re
import select
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from mission.errors import SwarmError


def free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Child:
    name: str
    proc: subprocess.Popen
    stderr_path: Path
    first_line: str = ""
    _stderr: object = field(default=None, repr=False)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stderr_tail(self, lines: int = 5) -> str:
        try:
            text = self.stderr_path.read_text(errors="replace").strip().splitlines()
        except OSError:
            return ""
        return " | ".join(text[-lines:])


def spawn(name: str, module: str, args: list[str], log_dir: Path, host=None, stdin=subprocess.DEVNULL) -> Child:
    """``python -m module args`` (on ``host``, a :class:`mission.hosts.Host`, if given); stderr
    appended to ``<log_dir>/<name>.stderr`` (a restarted child keeps its predecessor's lines)."""
    err_path = log_dir / f"{name}.stderr"
    err = open(err_path, "ab")
    env = dict(os.environ, PYTHONUNBUFFERED="1", JSBSIM_DEBUG="0")
    argv = [sys.executable, "-m", module, *args]
    proc = subprocess.Popen(
        argv if host is None else host.command(argv),
        stdout=subprocess.PIPE,
        stderr=err,
        stdin=stdin,
        start_new_session=True,
        env=env,
    )
    child = Child(name, proc, err_path, _stderr=err)
    _LIVE[proc.pid] = child
    return child


# Children spawned and not yet stopped, by pid (see end_leftovers).
_LIVE: dict[int, Child] = {}


def live_children() -> list[Child]:
    """The children spawned here that are still running and :func:`stop_children` has not ended.

    One that exited on its own (a killed agent a fault replaced, a child that failed) is dropped
    from the register here (its owner still holds it and closes its pipes), so the register only
    ever names running processes."""
    for pid, c in list(_LIVE.items()):
        if not c.alive():
            del _LIVE[pid]
    return list(_LIVE.values())


def end_leftovers(grace_s: float = 3.0) -> list[int]:
    """End every registered child still running: SIGTERM (and SIGCONT) to its process group, up
    to ``grace_s`` for it to go, then SIGKILL. Returns the pids that had to be ended."""
    left = [c for c in _LIVE.values() if c.alive()]
    for c in left:
        _signal_group(c.pid, signal.SIGTERM)
        _signal_group(c.pid, signal.SIGCONT)
    deadline = time.monotonic() + grace_s
    for c in left:
        try:
            c.proc.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            _signal_group(c.pid, signal.SIGKILL)
            c.proc.wait(2.0)
    _LIVE.clear()
    return [c.pid for c in left]


def _signal_group(pid: int, sig: int) -> None:
    """``sig`` to the process group ``pid`` leads (a spawned child leads its own session)."""
    try:
        os.killpg(pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


atexit.register(end_leftovers)


def wait_first_line(child: Child, timeout_s: float, pattern: str | None = None) -> re.Match | str:
    """The child's first stdout line (its readiness announcement), or SwarmError."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ready, _, _ = select.select([child.proc.stdout], [], [], 0.1)
        if ready:
            line = child.proc.stdout.readline().decode(errors="replace").strip()
            if line:
                child.first_line = line
                if pattern is None:
                    return line
                m = re.search(pattern, line)
                if m is None:
                    raise SwarmError(f"{child.name}: unexpected first line {line!r}")
                return m
        if not child.alive():
            raise SwarmError(f"{child.name} exited with code {child.proc.returncode}: {child.stderr_tail()}")
    raise SwarmError(f"{child.name} did not announce itself within {timeout_s:g} s")


def stop_children(children: list[Child], sig=signal.SIGTERM, grace_s: float = 5.0) -> None:
    """Signal each child by pid, wait up to ``grace_s`` for all, then SIGKILL the rest by pid.
    A stopped (SIGSTOP) child is continued first, or it could not act on the signal."""
    for c in children:
        if c.alive():
            try:
                os.kill(c.pid, sig)
                os.kill(c.pid, signal.SIGCONT)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + grace_s
    for c in children:
        try:
            c.proc.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            try:
                os.kill(c.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            c.proc.wait(2.0)
    for c in children:
        _LIVE.pop(c.pid, None)
        if c.proc.stdin is not None:
            c.proc.stdin.close()
        if c.proc.stdout is not None:
            c.proc.stdout.close()
        if c._stderr is not None:
            c._stderr.close()


def readiness(child: Child, n: int, pattern: str, timeout_s: float) -> list[re.Match]:
    """The ``n`` readiness lines of a child that serves ``n`` things (a vehicle process serving
    several aircraft prints one each). It prints them together once all are bound, so after the
    first the rest are already on their way (or the pipe closes): a plain readline, not select,
    which cannot see Python's read buffer."""
    out = [wait_first_line(child, timeout_s, pattern)]
    for _ in range(n - 1):
        line = child.proc.stdout.readline().decode(errors="replace").strip()
        m = re.search(pattern, line)
        if m is None:
            raise SwarmError(f"{child.name}: expected a readiness line, got {line!r}: {child.stderr_tail()}")
        out.append(m)
    return out
