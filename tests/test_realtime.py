"""--rt-priority: SCHED_FIFO for a whole process (mission.realtime), granted or refused clearly."""

import os
import shutil
import subprocess
import sys
import textwrap

import pytest

from mission.errors import MissionError
from mission.realtime import check_priority, require_permitted, run_realtime
from tests.conftest import CONFIG


def _permitted(priority: int = 5) -> bool:
    try:
        require_permitted(priority)
    except MissionError:
        return False
    return True


def _unprivileged() -> list[str] | None:
    """A command prefix under which SCHED_FIFO is refused, or None if none can be made here."""
    if not _permitted():
        return []  # refused already
    if os.geteuid() == 0 and shutil.which("setpriv"):
        return ["setpriv", "--bounding-set", "-sys_nice", "--inh-caps", "-sys_nice"]
    return None


needs_rt = pytest.mark.skipif(not _permitted(), reason="SCHED_FIFO not permitted on this machine")


@pytest.mark.parametrize("priority", [0, -1, 100])
def test_a_priority_outside_1_to_99_is_refused_with_the_range(priority):
    with pytest.raises(MissionError, match=r"--rt-priority must be in \[1, 99\]"):
        check_priority(priority)


def test_a_refusal_by_the_system_says_what_is_missing(monkeypatch):
    def refuse(*_):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    with pytest.raises(MissionError, match=r"not permitted.*CAP_SYS_NICE.*ulimit -r"):
        run_realtime(20)


def test_the_permission_probe_leaves_this_process_as_it_was():
    before = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority
    _permitted(20)
    assert (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority) == before


@pytest.mark.integration
@needs_rt
def test_every_thread_before_and_after_the_call_runs_fifo_at_the_priority():
    # In a child process: this test process must stay on the normal scheduler.
    code = textwrap.dedent(
        """
        import os, threading
        from mission.realtime import run_realtime, scheduling_of
        release = threading.Event()
        early = threading.Thread(target=release.wait, daemon=True)
        early.start()
        run_realtime(7)
        late = []
        t = threading.Thread(target=lambda: late.append(scheduling_of()))
        t.start(); t.join()
        every = set()
        for tid in os.listdir("/proc/self/task"):
            try:
                every.add(scheduling_of(int(tid)))
            except ProcessLookupError:
                pass  # a thread that had just ended (t, joined, may still be listed)
        release.set(); early.join()
        print(sorted(every), late)
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "[('fifo', 7)] [('fifo', 7)]"


@pytest.mark.integration
@pytest.mark.parametrize(
    "command",
    [
        ["vehicle", "--scenario", str(CONFIG / "case1.toml"), "--id", "1"],
        ["swarm", "--duration", "5"],
    ],
)
def test_where_it_is_not_permitted_the_command_says_so_and_starts_nothing(command, tmp_path):
    prefix = _unprivileged()
    if prefix is None:
        pytest.skip("no way to drop CAP_SYS_NICE here")
    extra = ["--log-dir", str(tmp_path / "logs")] if command[0] == "swarm" else ["--no-tlog"]
    res = subprocess.run(
        [*prefix, sys.executable, "-m", "mission.cli", *command, *extra, "--rt-priority", "5"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2, res.stderr
    assert "SCHED_FIFO not permitted" in res.stderr and "Traceback" not in res.stderr
    assert "listens" not in res.stdout and "on 127.0.0.1" not in res.stdout  # no endpoint came up
    assert not (tmp_path / "logs").exists() or not any((tmp_path / "logs").iterdir())


@pytest.mark.integration
def test_swarm_refuses_99_since_its_vehicles_go_above_the_agents():
    res = subprocess.run(
        [sys.executable, "-m", "mission.cli", "swarm", "--rt-priority", "99", "--duration", "1"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2 and "--rt-priority must be in [1, 98]" in res.stderr
