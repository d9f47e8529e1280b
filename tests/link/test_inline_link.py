"""``MavlinkVehicleLink.inline()``: the link read on the caller's thread, no receive thread.

Against a real ``VehicleEndpoint`` on loopback (tests/link/conftest.py) and, for the serial
unplug, a paced pty relay (tests/serial/relay.py). Our HEARTBEATs are counted where they land:
at the vehicle, from the frames its channel records.
"""

import threading
import time

import pytest

from mission.agent.core import AgentCore
from mission.agent.flightlog import FlightLog
from mission.agent.runner import AgentRunner
from mission.errors import LinkLost, LinkTimeout, MissionError
from mission.link import MavlinkVehicleLink
from tests.agent.params import leader_params
from tests.agent.test_runner import FakeBus
from tests.link.conftest import ORIGIN, port_of, start_vehicle
from tests.serial.relay import PtyRelay
from vehicles.mavlink_profile import COMPANION_COMPONENT, MODES

# a vehicle endpoint and a link over real UDP sockets on loopback, on the wall clock
pytestmark = pytest.mark.integration

SYSTEM_ID = 7  # conftest's vehicle


class HeartbeatCounter:
    """A channel recorder (``Channel.recorder``) that notes when each HEARTBEAT from
    ``(system, component)`` was received."""

    def __init__(self, system: int, component: int):
        self.source = (system, component)
        self.times: list[float] = []

    def record(self, frame: bytes) -> None:
        if frame[0] == 0xFD:  # MAVLink 2: sysid, compid, 24-bit msgid at 5, 6, 7..9
            source, msgid = (frame[5], frame[6]), int.from_bytes(frame[7:10], "little")
        elif frame[0] == 0xFE:  # MAVLink 1
            source, msgid = (frame[3], frame[4]), frame[5]
        else:
            return
        if msgid == 0 and source == self.source:
            self.times.append(time.monotonic())


def receive_threads(system_id: int = SYSTEM_ID) -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == f"link-{system_id}" and t.is_alive()]


def newer_states(link, last, n: int) -> list:
    out = []
    for _ in range(n):
        last = link.wait_state(newer_than_s=last.time_s, timeout_s=2.0)
        out.append(last)
    return out


def test_inline_has_no_receive_thread_and_telemetry_commands_and_parameters_work(guided_link, speed):
    link = guided_link
    assert receive_threads() and link.receiving_thread.is_alive()
    with link.inline():
        assert link.receiving_thread is None and not receive_threads()
        first = link.wait_state(timeout_s=2.0)
        states = newer_states(link, first, 10)
        stamps = [first.time_s] + [s.time_s for s in states]
        assert all(b > a for a, b in zip(stamps, stamps[1:]))  # each wait returns a new sample
        link.set_airspeed(speed)  # COMMAND_ACK waited for inline
        assert link.set_param("WP_LOITER_RAD", 123.0) == 123.0  # PARAM_VALUE waited for inline
        assert link.get_param("WP_LOITER_RAD") == 123.0
        link.set_mode("FBWA")
        assert link.wait_heartbeat(lambda hb: hb.custom_mode == MODES["FBWA"], timeout_s=3.0)
        assert not receive_threads()
        with pytest.raises(MissionError, match="already read inline"):
            with link.inline():
                pass
    assert link.receiving_thread is not None and link.receiving_thread.is_alive() and len(receive_threads()) == 1
    last = link.wait_state(timeout_s=2.0)
    assert newer_states(link, last, 3)[-1].time_s > last.time_s  # the thread delivers again
    link.set_mode("GUIDED")


def test_other_threads_are_woken_by_the_inline_reads(guided_link):
    link = guided_link
    got = {}

    def other():
        start = link.wait_state(timeout_s=2.0)
        got["newer"] = link.wait_state(newer_than_s=start.time_s, timeout_s=5.0)
        got["start"] = start
        got["texts"] = link.statustexts_since(0)

    with link.inline():
        reader = threading.Thread(target=other, name="inline-test-other")
        reader.start()
        last = link.wait_state(timeout_s=2.0)
        deadline = time.monotonic() + 10.0
        while reader.is_alive() and time.monotonic() < deadline:  # bounded: the reader ends within 5 s
            last = link.wait_state(newer_than_s=last.time_s, timeout_s=2.0)
        reader.join(1.0)
    assert not reader.is_alive()
    assert got["newer"].time_s > got["start"].time_s
    assert isinstance(got["texts"][1], int)


def test_heartbeats_keep_going_out_at_1_hz_inline(guided_link, vehicle):
    counter = HeartbeatCounter(SYSTEM_ID, COMPANION_COMPONENT)
    vehicle.links[0].channel.recorder = counter
    with guided_link.inline():
        start = time.monotonic()
        last = guided_link.wait_state(timeout_s=2.0)
        while time.monotonic() - start < 4.5:
            last = guided_link.wait_state(newer_than_s=last.time_s, timeout_s=2.0)
        end = time.monotonic()
    window = [t for t in counter.times if start <= t <= end]
    # One a second, counted at the vehicle: 4 or 5 in 4.5 s, one fewer if the last is in flight.
    assert 3 <= len(window) <= 6, window
    gaps = [b - a for a, b in zip(window, window[1:])]
    assert sum(gaps) / len(gaps) > 0.8, gaps  # never faster than the 1 s cadence (receive jitter aside)


def test_a_lost_vehicle_inline_is_link_lost_and_a_vehicle_that_comes_back_is_picked_up(vehicle_factory, link_factory):
    first = vehicle_factory()
    port = port_of(first)
    link = link_factory(f"udpout:127.0.0.1:{port}", heartbeat_timeout_s=1.0)
    link.connect(timeout_s=5.0)
    with link.inline():
        last = link.wait_state(timeout_s=2.0)
        first.stop()  # its thread ends and closes its socket
        with pytest.raises(LinkLost, match="no heartbeat"):
            for _ in range(40):  # bounded: a LinkTimeout per 0.25 s until the 1 s heartbeat timeout
                try:
                    last = link.wait_state(newer_than_s=last.time_s, timeout_s=0.25)
                except LinkTimeout:
                    pass
        assert link.link_lost
        heard = link.heartbeat_count
        # A new vehicle on the same port, on udpin: it learns where we are only from our
        # heartbeat, which the inline waits keep sending.
        vehicle_factory(urls=(f"udpin:127.0.0.1:{port}",))
        link.wait_heartbeat(timeout_s=5.0)
        assert link.heartbeat_count > heard and not link.link_lost
        link.check()
        assert not receive_threads()


def test_agent_runner_flies_with_its_link_inline(guided_link, tmp_path):
    link = guided_link
    stop = threading.Event()
    bus = FakeBus()
    seen = []
    publish = bus.publish_state.side_effect

    def publish_state(msg):
        seen.append((link.receiving_thread, len(receive_threads())))
        if len(seen) >= 20:
            stop.set()
        return publish(msg)

    bus.publish_state.side_effect = publish_state
    log = FlightLog(tmp_path / "a.jsonl", {"id": 1})
    runner = AgentRunner(AgentCore(leader_params(rate_hz=20.0)), link, bus, log, 20.0)
    try:
        stats = runner.run(stop, max_wall_s=30.0)
    finally:
        log.close()
    assert stats.ticks >= 20 and link.setpoints_sent >= 20
    assert seen and all(thread is None and alive == 0 for thread, alive in seen)
    assert link.receiving_thread is not None and link.receiving_thread.is_alive()


@pytest.mark.integration
def test_inline_serial_link_waits_for_an_unplugged_device_and_resumes(tmp_path):
    relay = PtyRelay(tmp_path, 57600)
    vehicle = start_vehicle(system_id=SYSTEM_ID, urls=[relay.url("vehicle")], time_scale=1.0)
    link = MavlinkVehicleLink(relay.url("agent"), SYSTEM_ID, ORIGIN)
    try:
        link.connect(timeout_s=10.0)
        with link.inline():
            last = link.wait_state(timeout_s=3.0)
            relay.unplug("agent")
            for _ in range(40):  # bounded: the read fails at once, queued frames may land first
                try:
                    last = link.wait_state(newer_than_s=last.time_s, timeout_s=0.25)
                except LinkTimeout:
                    pass
                if link.counters.get("device_lost") == 1:
                    break
            assert link.counters.get("device_lost") == 1
            # Past the 3 s heartbeat timeout the link waits for its device instead of giving up.
            for _ in range(40):
                with pytest.raises(LinkTimeout):
                    link.wait_state(newer_than_s=last.time_s, timeout_s=0.25)
                if link.link_lost:
                    break
            assert link.link_lost
            link.check()  # no LinkLost: the device is being waited for
            relay.replug("agent")
            state = link.wait_state(newer_than_s=last.time_s, timeout_s=5.0)  # reopened by the inline reads
            assert state.time_s > last.time_s and link.counters["device_reopened"] == 1
            link.set_mode("GUIDED")  # commands work again too
            assert not receive_threads()
    finally:
        link.close()
        vehicle.stop()
        relay.close()
