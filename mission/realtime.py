"""Real-time scheduling (Linux SCHED_FIFO) for a process that flies, as autopilots on Linux run.

ArduPilot's Linux HAL runs its main loop under SCHED_FIFO (priority 12; timers 15, UARTs 14),
and PX4's POSIX build its work queues. Under the fair scheduler a control loop that shares its
cores is time-sliced with everything else that woke at the same moment: at 50 aircraft on 2 cores
every agent wakes on the same physics step of its vehicle, and its 0.3 ms tick was stretched to
15-40 ms at p99 by the others (bench_swarm, 2026-12-17). Under SCHED_FIFO a tick, once it runs,
runs to its end unless something of a higher priority wakes (2.4-5 ms p99, the same hours).

The policy is set for every thread of the process at the call (the zenoh session's, the link's
receive thread, the log's fsync thread: they all serve the control loop and must not wait behind
it), and threads started later inherit it (Linux's default). So it can be taken late, once the
start-up is over: `mission start` takes it once armed, just before its control loop.

A SCHED_FIFO thread runs until it blocks: every loop of ours blocks in a select with a timeout.
If one ever did not, the kernel's real-time throttling (``/proc/sys/kernel/sched_rt_runtime_us``,
95% of each second by default) still leaves the rest of the machine some time. It is also why the
agents' start-up runs on the normal scheduler: 50 agents starting under SCHED_FIFO (imports, the
formation exchange's 2 ms polling) used that budget up, and the kernel then stopped every
real-time thread for 0.2-0.3 s in the swarm's first second of flight ("RT throttling activated";
gone with the throttling off, which we do not ask of anyone). Memory is not
locked (ArduPilot also calls ``mlockall``): Python allocates as it runs, and a page fault on a
machine that does not swap costs microseconds.
"""

from __future__ import annotations

import os
import threading

from mission.errors import MissionError

MIN_PRIORITY = 1
MAX_PRIORITY = 99  # sched_get_priority_max(SCHED_FIFO) on Linux


def check_priority(priority: int, option: str = "--rt-priority", highest: int = MAX_PRIORITY) -> int:
    """``priority`` if it is a SCHED_FIFO priority in [1, ``highest``], else a MissionError."""
    if not MIN_PRIORITY <= priority <= highest:
        raise MissionError(f"{option} must be in [{MIN_PRIORITY}, {highest}] (a SCHED_FIFO priority), got {priority}")
    return priority


def run_realtime(priority: int, option: str = "--rt-priority") -> None:
    """Put every thread of this process (and so every thread it starts later) under SCHED_FIFO
    at ``priority``. A MissionError that says what is missing if the system refuses."""
    _set_fifo(_thread_ids(), priority, option)


def _set_fifo(tids: list[int], priority: int, option: str) -> None:
    check_priority(priority, option)
    if not hasattr(os, "sched_setscheduler"):
        raise MissionError(f"{option}: real-time scheduling (SCHED_FIFO) needs Linux")
    param = os.sched_param(priority)
    try:
        for tid in tids:
            try:
                os.sched_setscheduler(tid, os.SCHED_FIFO, param)
            except ProcessLookupError:
                pass  # a thread that ended meanwhile
    except PermissionError:
        raise MissionError(
            f"{option} {priority}: SCHED_FIFO not permitted here: it needs root, CAP_SYS_NICE, or an "
            f"rtprio limit of at least {priority} (`ulimit -r`, /etc/security/limits.conf); or run without it"
        ) from None
    except OSError as exc:  # e.g. EINVAL: a cgroup with no real-time budget
        raise MissionError(f"{option} {priority}: the system refused SCHED_FIFO ({exc.strerror})") from None


def require_permitted(priority: int, option: str = "--rt-priority") -> None:
    """Check, without changing this process, that SCHED_FIFO at ``priority`` would be granted
    (a launcher asks before starting children that would each fail): a throwaway thread tries."""
    check_priority(priority, option)
    failure: list[MissionError] = []

    def attempt() -> None:
        try:
            _set_fifo([0], priority, option)  # this thread only; it ends here
        except MissionError as exc:
            failure.append(exc)

    probe = threading.Thread(target=attempt, name="rt-probe")
    probe.start()
    probe.join()
    if failure:
        raise failure[0]


def scheduling_of(tid: int = 0) -> tuple[str, int]:
    """(policy name, priority) of thread ``tid`` (0: the calling thread), e.g. ("fifo", 20);
    ("unknown", 0) where the system does not say (not Linux)."""
    if not hasattr(os, "sched_getscheduler"):
        return "unknown", 0
    policy = os.sched_getscheduler(tid)
    names = {os.SCHED_OTHER: "other", os.SCHED_FIFO: "fifo", os.SCHED_RR: "rr", os.SCHED_BATCH: "batch"}
    return names.get(policy, str(policy)), os.sched_getparam(tid).sched_priority


def _thread_ids() -> list[int]:
    try:
        return [int(tid) for tid in os.listdir("/proc/self/task")]
    except OSError:  # no /proc: the calling thread only
        return [0]
