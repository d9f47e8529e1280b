"""The long safe hold's hand-over and take-back through the ``VehicleLink`` autospec, both
profiles (mission/agent/handover.py, docs/reference/px4.md#how-the-agent-flies-px4): PX4 is
handed over into Hold by the agent's own DO_REPOSITION, which is no override, and taken back
when the hold ends; a pilot's mode change meanwhile is an override and is never undone;
ArduPlane changes no mode either way."""

from unittest.mock import create_autospec

import pytest

from mission.agent.handover import Handover
from mission.agent.override import PilotWatch
from mission.agent.safehold import HoldOrbit
from mission.errors import CommandRejected
from mission.link import VehicleLink

ORBIT = HoldOrbit((0.0, 0.0), 300.0, True, 130.0)


def px4_link():
    link = create_autospec(VehicleLink, instance=True)
    type(link).hand_over_mode = "AUTO.LOITER"
    return link


def step(h: Handover, watch: PilotWatch, steer: bool, mode: str):
    """One tick: the vehicle's mode as the heartbeat says it, then what the core says."""
    verdict = watch.update(mode, armed=True)
    h.update(steer, watch)
    if h._busy is not None:
        h._busy.join(5)
    return verdict


def test_px4_hands_over_into_hold_by_its_own_reposition_and_takes_back():
    link, watch, said = px4_link(), PilotWatch("OFFBOARD"), []
    h = Handover(link, ORBIT, said.append)
    assert step(h, watch, True, "OFFBOARD").steer
    step(h, watch, False, "OFFBOARD")  # the core hands over
    link.hand_over.assert_called_once_with(0.0, 0.0, 130.0, 300.0, True)
    v = step(h, watch, False, "AUTO.LOITER")
    assert not v.steer and v.event is None and not watch.overridden  # its own doing: no override
    step(h, watch, True, "AUTO.LOITER")  # a valid neighbour is back
    link.take_back.assert_called_once_with()
    assert step(h, watch, True, "OFFBOARD").steer and watch.expected is None and watch.overrides == 0
    assert any("taken back" in t for t in said), said


def test_a_pilots_mode_change_during_the_hand_over_is_never_undone():
    link, watch = px4_link(), PilotWatch("OFFBOARD")
    h = Handover(link, ORBIT, lambda text: None)
    step(h, watch, False, "OFFBOARD")
    step(h, watch, False, "AUTO.LOITER")
    v = step(h, watch, False, "AUTO.RTL")  # the pilot (or a failsafe) chose Return
    assert watch.overridden and v.event is not None and v.event.startswith("pilot override")
    step(h, watch, True, "AUTO.RTL")
    step(h, watch, True, "AUTO.LOITER")  # even back in the mode the agent had chosen
    link.take_back.assert_not_called()
    assert not step(h, watch, True, "AUTO.LOITER").steer


def test_a_refused_hand_over_leaves_the_autopilots_own_failsafe_and_expects_nothing():
    link, watch, said = px4_link(), PilotWatch("OFFBOARD"), []
    link.hand_over.side_effect = CommandRejected("reposition", 1)
    h = Handover(link, ORBIT, said.append)
    step(h, watch, False, "OFFBOARD")
    assert watch.expected is None and any("refused" in t for t in said)
    assert step(h, watch, False, "POSCTL").event.startswith("pilot override")  # COM_OBL_RC_ACT's doing


@pytest.mark.parametrize("orbit", [ORBIT, None])
def test_arduplane_changes_no_mode_either_way(orbit):
    link, watch = create_autospec(VehicleLink, instance=True), PilotWatch("GUIDED")
    type(link).hand_over_mode = None
    h = Handover(link, orbit, lambda text: None)
    step(h, watch, False, "GUIDED")
    step(h, watch, True, "GUIDED")
    link.hand_over.assert_not_called()
    link.take_back.assert_not_called()
    assert step(h, watch, True, "GUIDED").steer


def test_the_runner_keeps_the_offboard_signal_alive_only_while_it_does_not_steer(tmp_path):
    import threading

    from mission.agent.flightlog import FlightLog
    from mission.agent.runner import AgentRunner
    from tests.agent.test_runner import SPEED, FakeBus, _leader_core, _scripted_link, _state

    samples = [_state(k * 0.05, mode="OFFBOARD") for k in range(10)]
    samples += [_state(0.5 + k * 0.05, mode="POSCTL") for k in range(10)]
    stop = threading.Event()
    link = _scripted_link(samples, stop)
    link.steer_mode = "OFFBOARD"
    runner = AgentRunner(_leader_core(), link, FakeBus(), FlightLog(tmp_path / "a.jsonl", {"id": 1}), SPEED)
    runner.run(stop, max_wall_s=30.0)
    runner.log.close()
    assert link.send_bank.call_count == 10 and link.keep_alive.call_count == 10
