import msgspec
from hypothesis import given
from hypothesis import strategies as st

from mission.bus import DropReason, Inbox, KeySpace, encode
from tests.bus.helpers import follower, leader

KEYS = KeySpace("t")


def test_valid_state_is_kept_as_latest():
    inbox = Inbox(KEYS, own_id=9)

    assert inbox.ingest(KEYS.state(1), encode(leader(1, seq=3)), now_s=5.0) is None

    assert inbox.latest[1].msg == leader(1, seq=3)
    assert inbox.latest[1].heard_at_s == 5.0
    assert inbox.latest[1].age_s(6.5) == 1.5
    assert inbox.latest[1].relayed_utc is None  # no router's time stamp given


def test_the_routers_time_stamp_of_a_kept_sample_is_kept_in_unix_seconds():
    import datetime
    from types import SimpleNamespace

    when = datetime.datetime(2026, 12, 16, 21, 0, 0, 250000, tzinfo=datetime.UTC)
    stamp = SimpleNamespace(get_time=lambda: when)  # what zenoh's Timestamp gives
    inbox = Inbox(KEYS, own_id=9)
    assert inbox.ingest(KEYS.state(1), encode(leader(1, seq=3)), 5.0, stamp=stamp) is None
    assert inbox.latest[1].relayed_utc == when.timestamp()

    def overflow():
        raise OverflowError("date value out of range")

    assert inbox.ingest(KEYS.state(1), encode(leader(1, seq=4)), 5.1, stamp=SimpleNamespace(get_time=overflow)) is None
    assert inbox.latest[1].msg.seq == 4 and inbox.latest[1].relayed_utc is None  # kept, without the stamp


def test_each_refusal_is_counted_under_its_reason_and_does_not_touch_latest():
    inbox = Inbox(KEYS, own_id=9)
    inbox.ingest(KEYS.state(1), encode(leader(1, seq=5)), 0.0)
    nan = msgspec.msgpack.decode(encode(leader(1)))
    nan[5] = float("nan")
    bad_version = msgspec.msgpack.decode(encode(leader(1)))
    bad_version[0] = 99
    cases = {
        DropReason.OVERSIZED: (KEYS.state(1), b"\x01" * 1000),
        DropReason.MALFORMED: (KEYS.state(1), b"\xc1garbage"),
        DropReason.VERSION: (KEYS.state(1), msgspec.msgpack.encode(bad_version)),
        DropReason.NON_FINITE: (KEYS.state(1), msgspec.msgpack.encode(nan)),
        DropReason.INVALID: (KEYS.state(1), msgspec.msgpack.encode(leader(1, hops=2, seq=9))),
        DropReason.SPOOFED: (KEYS.state(1), encode(leader(2, seq=9))),
        DropReason.BAD_KEY: ("circumnav/t/one/state", encode(leader(1, seq=9))),
        DropReason.OUT_OF_ORDER: (KEYS.state(1), encode(leader(1, seq=4))),
    }

    for reason, (key, payload) in cases.items():
        assert inbox.ingest(key, payload, 1.0) is reason

    assert inbox.stats().dropped == {reason.value: 1 for reason in cases}
    assert inbox.latest[1].msg.seq == 5


def test_a_sample_claiming_our_own_id_is_spoofed():
    inbox = Inbox(KEYS, own_id=3)

    assert inbox.ingest(KEYS.state(3), encode(follower(3)), 0.0) is DropReason.SPOOFED
    assert 3 not in inbox.latest


def test_our_own_sample_looped_back_is_an_echo_and_a_forged_one_still_a_spoof():
    inbox = Inbox(KEYS, own_id=3)
    inbox.own_nonce = 77
    assert inbox.ingest(KEYS.state(3), encode(follower(3, nonce=77)), 0.0) is DropReason.ECHO
    assert inbox.ingest(KEYS.state(3), encode(follower(3, nonce=78)), 0.0) is DropReason.SPOOFED
    assert inbox.ingest(KEYS.state(4), encode(follower(3, nonce=77)), 0.0) is DropReason.SPOOFED
    assert 3 not in inbox.latest and inbox.dropped == {"echo": 1, "spoofed": 2}


def test_same_seq_twice_is_a_duplicate_not_a_drop():
    inbox = Inbox(KEYS)
    payload = encode(leader(1, seq=7))

    inbox.ingest(KEYS.state(1), payload, 0.0)
    inbox.ingest(KEYS.state(1), payload, 0.0)

    stats = inbox.stats()
    assert (stats.accepted, stats.duplicates, stats.dropped_total) == (1, 1, 0)


def test_forget_lets_a_restarted_aircraft_start_its_seq_again():
    inbox = Inbox(KEYS)
    inbox.ingest(KEYS.state(1), encode(leader(1, seq=100)), 0.0)

    inbox.forget(1)

    assert 1 not in inbox.latest
    assert inbox.ingest(KEYS.state(1), encode(leader(1, seq=1)), 1.0) is None


@given(
    st.lists(st.tuples(st.sampled_from([KEYS.state(1), KEYS.state(2), "circumnav/t/x/state"]), st.binary(max_size=300)))
)
def test_garbage_never_raises_and_every_sample_is_accounted_for(samples):
    inbox = Inbox(KEYS, own_id=2)
    inbox.ingest(KEYS.state(1), encode(leader(1, seq=1)), 0.0)

    for key, payload in samples:
        inbox.ingest(key, payload, 1.0)

    stats = inbox.stats()
    assert stats.received == len(samples) + 1
    assert stats.received == stats.accepted + stats.duplicates + stats.dropped_total
    assert 2 not in inbox.latest  # our own id is never taken from the bus
    for aircraft_id, heard in inbox.latest.items():
        assert heard.msg.id == aircraft_id
        encode(heard.msg)  # raises if anything invalid got in


def test_the_first_state_of_each_session_is_kept_beside_the_latest():
    inbox = Inbox(KEYS)
    inbox.ingest(KEYS.state(1), encode(leader(1, seq=1, x_m=0.0, nonce=5)), 0.0)
    inbox.ingest(KEYS.state(1), encode(leader(1, seq=2, x_m=3.0, nonce=5, time_s=12.6)), 0.1)

    assert (inbox.first[1].msg.x_m, inbox.latest[1].msg.x_m) == (0.0, 3.0)

    # a restart (a new session, confirmed): its first state replaces the old session's
    for k in range(3):
        inbox.ingest(KEYS.state(1), encode(leader(1, seq=k + 1, x_m=10.0 + k, nonce=6, time_s=1.0 + k)), 1.0 + k)
    assert inbox.first[1].msg.nonce == 6 and inbox.first[1].msg.x_m == 12.0 == inbox.latest[1].msg.x_m

    inbox.forget(1)
    assert 1 not in inbox.first
