"""PilotWatch (the pilot wins) and the state message's appended ``pilot_override`` field."""

import msgspec

from mission.agent.override import PilotWatch
from mission.bus import StateMessage, decode, encode
from tests.bus.helpers import leader


def test_unconfirmed_heartbeats_keep_the_acked_state():
    w = PilotWatch()
    v = w.update("FBWA", False, confirmed=False)  # the heartbeat from before GUIDED/arm
    assert v.steer and not v.stop and v.event is None and not w.overridden


def test_override_stops_steering_until_guided_again():
    w = PilotWatch()
    assert w.update("GUIDED", True).steer
    v = w.update("LOITER", True)
    assert not v.steer and w.overridden and "pilot override" in v.event and "LOITER" in v.event
    assert w.update("LOITER", True) == type(v)(steer=False)  # said once
    v = w.update("RTL", True)
    assert not v.steer and "RTL" in v.event
    v = w.update("GUIDED", True)
    assert v.steer and not w.overridden and "ended" in v.event
    assert w.overrides == 1


def test_disarm_stops_the_agent_whatever_the_mode():
    for mode in ("GUIDED", "FBWA"):
        v = PilotWatch().update(mode, False)
        assert v.stop and not v.steer and "disarmed" in v.event


def test_pilot_override_round_trips_and_old_messages_still_decode():
    msg = leader(pilot_override=True)
    assert decode(encode(msg)).pilot_override is True
    assert decode(encode(leader())).pilot_override is False
    # A sender from before the field (16 elements) is still read, as not overridden.
    old = msgspec.msgpack.encode([1, *msgspec.structs.astuple(leader())[:-6]])  # (nor nonce, wind's, px4's)
    assert decode(old) == leader()
    assert len(StateMessage.__struct_fields__) == 21  # + the nonce, course, ground speed, mode, autopilot after
