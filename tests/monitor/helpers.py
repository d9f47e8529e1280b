"""`mission monitor` as a real process for the tests: started, read, ended by its pid."""

from __future__ import annotations

import json
import re
import subprocess
import urllib.request
from dataclasses import dataclass

from tests.bus.helpers import python_cmd, read_line, spawn


@dataclass
class Monitor:
    proc: subprocess.Popen
    url: str  # http://127.0.0.1:PORT/

    def get(self, path: str) -> tuple[int, str, bytes]:
        """(status, content type, body) of a GET on the monitor (no exception for 4xx)."""
        try:
            with urllib.request.urlopen(self.url + path.lstrip("/"), timeout=10) as r:
                return r.status, r.headers.get_content_type(), r.read()
        except urllib.error.HTTPError as e:
            return e.code, e.headers.get_content_type(), e.read()

    def state(self) -> dict:
        status, _, body = self.get("api/state")
        assert status == 200
        return json.loads(body)


def start_monitor(*args: str, timeout_s: float = 30.0) -> Monitor:
    """`python -m mission.cli.monitor --port 0 ARGS`, ready when it prints its URL."""
    open_bus = [] if "--zenoh-config" in args else ["--insecure"]  # a test's plain router
    proc = spawn(python_cmd("mission.cli.monitor", "--port", "0", *open_bus, *args))
    line = read_line(proc.stdout, timeout_s) or ""
    m = re.search(r"(http://\S+/)", line)
    if m is None:
        proc.kill()
        raise RuntimeError(f"mission monitor did not announce its URL: {line!r} {proc.stderr.read()!r}")
    return Monitor(proc, m.group(1))
