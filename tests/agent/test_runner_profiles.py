"""The runner against both autopilot profiles through the ``VehicleLink`` autospec
(docs/reference/px4.md): the link's ``steer_mode`` (GUIDED on ArduPilot, OFFBOARD on PX4) is
the mode the agent steers in; leaving it is the pilot's override (no setpoint, never switched
back); the state messages carry the mode by the autopilot's names and the autopilot."""

import threading

import pytest

from mission.agent.flightlog import FlightLog
from mission.agent.runner import AgentRunner
from tests.agent.test_runner import SPEED, FakeBus, _leader_core, _records, _scripted_link, _state


class _Profile:
    def __init__(self, name):
        self.name = name


@pytest.mark.parametrize(
    "autopilot, steer_mode, other_mode", [("arduplane", "GUIDED", "LOITER"), ("px4", "OFFBOARD", "AUTO.LOITER")]
)
def test_leaving_the_profiles_steering_mode_is_the_pilots_override(tmp_path, autopilot, steer_mode, other_mode):
    samples = [_state(k * 0.05, mode=steer_mode) for k in range(10)]
    samples += [_state(0.5 + k * 0.05, mode=other_mode) for k in range(10)]
    samples += [_state(1.0 + k * 0.05, mode=steer_mode) for k in range(10)]
    stop = threading.Event()
    link = _scripted_link(samples, stop)
    link.steer_mode = steer_mode
    link.profile = _Profile(autopilot)
    bus = FakeBus()
    runner = AgentRunner(_leader_core(), link, bus, FlightLog(tmp_path / "a.jsonl", {"id": 1}), SPEED)
    runner.run(stop, max_wall_s=30.0)
    runner.log.close()
    assert link.send_bank.call_count == 20  # none while the vehicle was in another mode
    assert link.set_mode.call_count == 0  # never switched back
    _, events = _records(tmp_path / "a.jsonl")
    texts = [e["event"] for e in events]
    assert any(t.startswith(f"pilot override: vehicle switched to {other_mode}") for t in texts), texts
    assert any(t == f"pilot override ended: vehicle back in {steer_mode}; steering again" for t in texts), texts
    assert {m.autopilot for m in bus.published} == {autopilot}
    assert [m.mode for m in bus.published][:1] == [steer_mode] and other_mode in {m.mode for m in bus.published}
