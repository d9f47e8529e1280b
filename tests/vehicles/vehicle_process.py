"""Start `mission vehicle` as a real process and learn its port from the line it prints."""

import contextlib
import re
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time

from tests.conftest import CONFIG, ROOT

LINE = re.compile(r"on (udpin|tcpin):127\.0\.0\.1:(\d+)")


@contextlib.contextmanager
def vehicle_process(*args, scenario="case1.toml", vehicle_id=2, ready_timeout_s=20.0):
    """Yields ``(process, port, line)``; ends the process by its pid (SIGTERM, then SIGKILL)."""
    cmd = [
        sys.executable,
        "-m",
        "mission.cli.vehicle",
        "--scenario",
        str(CONFIG / scenario),
        "--id",
        str(vehicle_id),
        *args,
    ]
    if "--mavlink" not in args:
        cmd += ["--mavlink", "udpin:127.0.0.1:0"]
    tlog_dir = None
    if "--tlog-dir" not in args and "--no-tlog" not in args:
        tlog_dir = tempfile.mkdtemp(prefix="h-vehicle-tlog-")  # tests never write the user's state dir
        cmd += ["--tlog-dir", tlog_dir]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + ready_timeout_s
        line = ""
        while not line:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or proc.poll() is not None:
                raise AssertionError(
                    f"vehicle did not start: rc={proc.poll()} stderr={proc.stderr.read() if proc.poll() is not None else ''}"
                )
            ready, _, _ = select.select([proc.stdout], [], [], remaining)
            if ready:
                line = proc.stdout.readline()
        match = LINE.search(line)
        yield proc, int(match.group(2)) if match else None, line
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=5)
        if tlog_dir is not None:
            shutil.rmtree(tlog_dir, ignore_errors=True)
