"""Events over a real router: an aircraft publishes, a ground station reads; spoofed and broken
samples are dropped and counted."""

import pytest
import zenoh

from mission.bus import BusConfig, SwarmBus, encode_event
from mission.bus.config import session_config
from mission.bus.event import EventMessage
from mission.errors import BusError
from tests.waiting import wait_for

pytestmark = pytest.mark.integration


def test_an_aircraft_event_reaches_a_ground_station_and_forgeries_do_not(router):
    config = BusConfig(swarm="events-test", connect=(router.endpoint,))
    with SwarmBus(config, listen_all=False) as station, SwarmBus(config, own_id=3, listen_all=False) as aircraft:
        station.listen_events()
        got = []

        def heard() -> bool:
            aircraft.publish_event("vehicle", "Fence breached\n", 12.5)  # until the route is up
            got.extend(station.take_events())
            return bool(got)

        wait_for(heard, 20.0, "the event heard", period_s=0.1)
        first = got[0]
        assert (first.id, first.time_s, first.kind, first.text) == (3, 12.5, "vehicle", "Fence breached")
        assert first.seq >= 1
        # Someone else's session: an event of 3 on 4's key, and garbage on 5's.
        with zenoh.open(session_config(config)) as raw:
            raw.put(config.keys.event(4), encode_event(EventMessage(3, 1.0, "agent", "forged")))
            raw.put(config.keys.event(5), b"\xc1")
            raw.put(f"{config.keys.prefix}/007/event", encode_event(EventMessage(7, 1.0, "agent", "alias")))

            def refused() -> bool:
                # samples are judged when taken; late copies of 3's own event may still come
                assert all(e.text == "Fence breached" for e in station.take_events())
                return sum(station.events_dropped.values()) >= 3

            wait_for(refused, 10.0, "the bad event refused", period_s=0.05)
        assert station.events_dropped == {"spoofed": 1, "malformed": 1, "bad_key": 1}
        with pytest.raises(BusError, match="without an aircraft id"):
            station.publish_event("agent", "x", 0.0)
