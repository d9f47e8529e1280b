import pytest

from mission.bus import KeySpace
from mission.errors import BusError


def test_keys_of_one_aircraft_and_their_wildcards():
    keys = KeySpace("alpha")

    assert keys.state(7) == "circumnav/alpha/7/state"
    assert keys.alive(7) == "circumnav/alpha/7/alive"
    assert keys.all_states == "circumnav/alpha/*/state"
    assert keys.all_alive == "circumnav/alpha/*/alive"


@pytest.mark.parametrize("aircraft_id", [1, 42, 250])
def test_id_round_trips_through_its_keys(aircraft_id):
    keys = KeySpace("alpha")

    assert keys.id_of(keys.state(aircraft_id), "state") == aircraft_id
    assert keys.id_of(keys.alive(aircraft_id), "alive") == aircraft_id


@pytest.mark.parametrize(
    "key",
    ["circumnav/alpha/007/state", "circumnav/alpha/+7/state", "circumnav/alpha/0/state", "circumnav/alpha/251/state",
     "circumnav/alpha/x/state", "circumnav/alpha/7/alive", "circumnav/beta/7/state", "circumnav/alpha/1/2/state",
     "circumnav/alpha//state", "circumnav/alpha/\u0667/state"],
)  # fmt: skip
def test_keys_that_do_not_name_exactly_one_aircraft_give_none(key):
    assert KeySpace("alpha").id_of(key, "state") is None


@pytest.mark.parametrize("swarm", ["", "a/b", "a*", "$x", "a b", "x" * 65])
def test_bad_swarm_names_are_refused(swarm):
    with pytest.raises(BusError, match="swarm name"):
        KeySpace(swarm)


@pytest.mark.parametrize("aircraft_id", [0, 251, True, 1.0, "3"])
def test_bad_aircraft_ids_are_refused(aircraft_id):
    with pytest.raises(BusError, match="1..250"):
        KeySpace("alpha").state(aircraft_id)
