import os
import socket
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"

# CI machines are slow and noisy: property tests check behaviour, never speed.
settings.register_profile("ci", deadline=None, max_examples=60)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="module")
def router():
    """One `mission bus` router subprocess per test module, ended by its pid."""
    from tests.bus.helpers import start_router, stop

    r = start_router()
    try:
        yield r
    finally:
        assert stop(r.proc) == 0, "mission bus did not stop cleanly on SIGTERM"


# The fast tier (`pytest -m "not slow and not integration"`) must not start processes or drive
# real sockets. So a test that does, unmarked, fails: every internet socket, process and zenoh
# session opened on the main thread while an unmarked test runs (its fixtures included) is
# noted, and the test errors at teardown naming them. Other threads are not watched: a thread
# left by an earlier test could be blamed on the next one.
_unmarked = {"on": False, "seen": []}


def _note(what: str) -> None:
    if _unmarked["on"] and threading.current_thread() is threading.main_thread():
        _unmarked["seen"].append(what)


def _watch_io() -> None:
    socket_init, popen_init = socket.socket.__init__, subprocess.Popen.__init__

    def watched_socket(self, family=-1, type=-1, proto=-1, fileno=None):
        socket_init(self, family, type, proto, fileno)
        if fileno is None and self.family in (socket.AF_INET, socket.AF_INET6):
            _note(f"an internet socket ({socket.SocketKind(self.type).name})")

    def watched_popen(self, args, *rest, **kwargs):
        _note(f"a process {args if isinstance(args, str) else ' '.join(map(str, args))[:120]!r}")
        popen_init(self, args, *rest, **kwargs)

    socket.socket.__init__ = watched_socket
    subprocess.Popen.__init__ = watched_popen
    try:
        import zenoh
    except ImportError:
        return
    zenoh_open = zenoh.open

    def watched_open(*args, **kwargs):
        _note("a zenoh session")
        return zenoh_open(*args, **kwargs)

    zenoh.open = watched_open


_watch_io()


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item, nextitem):
    _unmarked["on"] = item.get_closest_marker("integration") is None
    _unmarked["seen"] = []
    try:
        return (yield)
    finally:
        _unmarked["on"] = False


@pytest.hookimpl(trylast=True)
def pytest_runtest_teardown(item):
    seen = list(dict.fromkeys(_unmarked["seen"]))
    _unmarked["seen"] = []
    if seen:
        pytest.fail(
            f"{item.nodeid} opened {'; '.join(seen[:3])}{' ...' if len(seen) > 3 else ''}: "
            "mark it @pytest.mark.integration (or the module: pytestmark = pytest.mark.integration)",
            pytrace=False,
        )


def pytest_sessionfinish(session, exitstatus):
    """Ctrl-C or a failing test never leaves a swarm running: any child the swarm launcher still
    has registered is ended now by its process group (mission/swarm/procs.py ``end_leftovers``,
    which also runs at exit), and said."""
    from mission.swarm.procs import end_leftovers

    left = end_leftovers()
    if left:
        print(f"\ntests/conftest.py: ended {len(left)} swarm children left running: pids {left}", file=sys.stderr)
