"""Plausible messages only: scenario limits, sessions (nonce + seq), clock jumps, and the agent's
commands unchanged by the spoofs of issue 10 on an unsecured bus."""

from __future__ import annotations

import collections
import math

import msgspec
from hypothesis import given, settings
from hypothesis import strategies as st

from mission.agent.core import AgentCore, OwnState, params_from_plan
from mission.bus import DropReason, Inbox, KeySpace, Plausibility, StateMessage, encode
from mission.bus.plausible import CARRY_ON_SPAN_S, CONFIRM, QUIET_S
from mission.plan import build_plan
from mission.scenario import scenario_from_toml
from tests.bus.helpers import follower, leader

KEYS = KeySpace("t")
NONCE = 123456789

SCENARIO = """
schema = 1
name = "pair"
[world]
target = [0.0, 0.0]
origin = { lat = 47.397742, lon = 8.545594, alt = 488.0 }
[guidance]
c1 = 1.0
c2 = 1.0
graph = "nearest-connected"
rate_hz = 20.0
[defaults]
turn_rate_limits = [-1.0, 1.0]
[[vehicle]]
id = 1
role = "leader"
position = [100.0, 0.0]
gamma = 1.5708
speed = 20.0
orbit_radius = 100.0
orbit_direction = "auto"
[[vehicle]]
id = 2
role = "follower"
position = [160.0, -40.0]
gamma = 1.2
speed = 22.0
"""


def _scenario():
    return scenario_from_toml(SCENARIO, "test", "pair")


def _policy():
    return Plausibility.from_scenario(_scenario())


def _leader_at(k: int, **changes):
    """Leader 1 on its 100 m orbit at tick k (20 Hz), session NONCE, seq k + 1."""
    t = 10.0 + 0.05 * k
    a = 0.2 * 0.05 * k
    fields = dict(time_s=t, x_m=100 * math.cos(a), y_m=100 * math.sin(a), gamma_rad=a + math.pi / 2,
                  speed_mps=20.0, turn_rate_radps=0.2, seq=k + 1, nonce=NONCE)  # fmt: skip
    fields.update(changes)
    return leader(1, **fields)


def _feed(inbox: Inbox, k: int, msg, own_s: float | None = None):
    return inbox.ingest(KEYS.state(msg.id), encode(msg), now_s=0.05 * k, own_s=own_s)


# -- scenario limits -------------------------------------------------------------------------------


def test_ids_and_roles_not_in_the_scenario_are_dropped_and_counted():
    inbox = Inbox(KEYS, own_id=2, policy=_policy())
    assert _feed(inbox, 0, leader(9, speed_mps=20.0, turn_rate_radps=0.2)) is DropReason.UNKNOWN_ID
    assert _feed(inbox, 0, follower(1, out=2, hops=None, root=None, speed_mps=20.0, turn_rate_radps=0.1)) is (
        DropReason.WRONG_ROLE
    )  # 1 is the scenario's leader
    assert inbox.latest == {}
    assert inbox.stats().dropped == {"unknown_id": 1, "wrong_role": 1}


def test_motion_far_outside_the_scenario_is_dropped():
    inbox = Inbox(KEYS, own_id=2, policy=_policy())
    assert _feed(inbox, 0, _leader_at(0, speed_mps=500.0)) is DropReason.IMPLAUSIBLE_MOTION
    assert _feed(inbox, 0, _leader_at(0, turn_rate_radps=-9.0)) is DropReason.IMPLAUSIBLE_MOTION
    assert _feed(inbox, 0, _leader_at(0)) is None
    # 2 km in one tick: a teleport, not a 20 m/s aircraft.
    assert _feed(inbox, 1, _leader_at(1, x_m=2000.0)) is DropReason.IMPLAUSIBLE_MOTION
    assert _feed(inbox, 1, _leader_at(1)) is None


# -- sessions --------------------------------------------------------------------------------------


def test_a_huge_seq_does_not_silence_the_sender():
    inbox = Inbox(KEYS, own_id=2)
    for k in range(5):
        assert _feed(inbox, k, _leader_at(k)) is None
    assert _feed(inbox, 5, _leader_at(5, seq=2**63 - 1)) is DropReason.SEQ_JUMP
    for k in range(5, 10):
        assert _feed(inbox, k, _leader_at(k)) is None
    assert inbox.latest[1].msg.seq == 10 and inbox.stats().dropped == {"seq_jump": 1}


def test_a_clock_jump_is_never_news():
    inbox = Inbox(KEYS, own_id=2)
    own = lambda k: 10.02 + 0.05 * k  # noqa: E731  (the receiver's clock, a little later than the sender's)
    for k in range(5):
        assert _feed(inbox, k, _leader_at(k), own(k)) is None
    assert _feed(inbox, 5, _leader_at(5, time_s=1e6, seq=6), own(5)) is DropReason.CLOCK_JUMP  # far ahead
    assert _feed(inbox, 5, _leader_at(5, time_s=0.5, seq=6), own(5)) is DropReason.CLOCK_JUMP  # backwards
    assert _feed(inbox, 5, _leader_at(5), own(5)) is None
    assert inbox.latest[1].msg.time_s == _leader_at(5).time_s
    assert inbox.latest[1].session == 1


def test_a_clock_standing_still_teaches_no_lag():
    # Arrange: the sender's vehicle held at t = 10 (its state republished before arming), heard
    # while our clock reads 10 too; it then arms 1.8 s (ours) before we do
    inbox = Inbox(KEYS, own_id=2)
    for k in range(4):
        assert _feed(inbox, k, _leader_at(0, seq=k + 1), own_s=10.0) is None
    # Act / Assert: flying, it is 1.8 s ahead of our just-started clock: not a jump
    for k in range(4, 8):
        assert _feed(inbox, k, _leader_at(k + 36, seq=k + 1), own_s=10.0 + 0.05 * (k - 4)) is None
    # ... and from its running clock on, a real jump is still one
    assert _feed(inbox, 8, _leader_at(80, seq=9), own_s=10.2) is DropReason.CLOCK_JUMP
    assert inbox.stats().restarts == 0


def test_a_restart_with_a_new_clock_is_adopted_once_the_old_session_is_quiet():
    inbox = Inbox(KEYS, own_id=2)
    for k in range(5):
        _feed(inbox, k, _leader_at(k))
    # The agent restarted (QUIET_S later): new nonce, seq from 1, and (a new vehicle) its clock from 0.
    later = 5 + round(QUIET_S / 0.05)
    new = [_leader_at(k, nonce=42, seq=k + 1, time_s=0.05 * k) for k in range(CONFIRM)]
    for k, msg in enumerate(new[:-1]):
        assert _feed(inbox, later + k, msg) is DropReason.NEW_SESSION
    assert _feed(inbox, later + CONFIRM, new[-1]) is None
    heard = inbox.latest[1]
    assert heard.msg.nonce == 42 and heard.session == 2 and inbox.stats().restarts == 1


def test_an_agent_restarted_on_a_flying_vehicle_carries_on_and_is_adopted_sooner():
    inbox = Inbox(KEYS, own_id=2, policy=_policy())
    for k in range(5):
        _feed(inbox, k, _leader_at(k))
    # Same vehicle clock and place, a new session, the old one silent: adopted once it has spoken
    # alone for CARRY_ON_SPAN_S (not the QUIET_S a session that does not carry on waits).
    span = round(CARRY_ON_SPAN_S / 0.05)
    for k in range(5, 5 + span):
        inbox.new_round()
        assert _feed(inbox, k, _leader_at(k, nonce=42, seq=k - 4)) is DropReason.NEW_SESSION
    assert _feed(inbox, 5 + span, _leader_at(5 + span, nonce=42, seq=span + 1)) is None
    assert inbox.latest[1].msg.nonce == 42 and inbox.stats().restarts == 1
    assert span < round(QUIET_S / 0.05)


def test_a_consistent_burst_slipped_between_two_genuine_messages_changes_nothing():
    """On an open bus: CONFIRM (and more) messages of a new session, carrying on from the genuine
    state, all between two of its 20 Hz messages. Not adopted (the genuine one spoke within the
    span), and the genuine session is never locked out."""
    inbox = Inbox(KEYS, own_id=2, policy=_policy())
    for k in range(40):
        inbox.new_round()
        if k == 10:
            for n in range(CONFIRM + 3):
                _feed(inbox, k, _leader_at(k, nonce=666, seq=n + 1))  # the genuine track, another session
        assert _feed(inbox, k, _leader_at(k)) is None
    assert inbox.latest[1].msg.nonce == NONCE and inbox.stats().restarts == 0


# -- takeover and replay (issue 23): a live session is never replaced, an ended one never back -----


def test_a_burst_of_fakes_far_away_never_becomes_the_latest_state():
    inbox = Inbox(KEYS, own_id=2, policy=_policy())
    for k in range(40):
        if k == 20:
            for n in range(CONFIRM + 2):  # a burst: more than CONFIRM fakes in a row, one session
                fake = _leader_at(k, nonce=666, seq=n + 1, x_m=5000.0, y_m=5000.0)
                assert _feed(inbox, k, fake) is DropReason.NEW_SESSION
        assert _feed(inbox, k, _leader_at(k)) is None
        assert inbox.latest[1].msg.nonce == NONCE
    assert inbox.stats().restarts == 0


def test_a_burst_then_one_fake_per_two_genuine_never_takes_over_nor_costs_a_genuine_message():
    """Issue 23's attack: a burst of CONFIRM fakes (a session of its own, far away), then one fake
    per two genuine messages for 10 s. Before the fix the fake session became the latest state
    and stayed it, and the genuine messages were dropped."""
    inbox = Inbox(KEYS, own_id=2, policy=_policy())
    genuine_dropped = fake_latest = 0
    fake_seq = 0

    def fake(k):
        nonlocal fake_seq
        fake_seq += 1
        return msgspec.structs.replace(_leader_at(k, nonce=666, seq=fake_seq), x_m=5000.0, y_m=5000.0)

    for k in range(200):  # 10 s at 20 Hz
        inbox.new_round()
        if k == 10:
            for _ in range(CONFIRM):
                _feed(inbox, k, fake(k))
        elif k > 10 and k % 2 == 0:
            _feed(inbox, k, fake(k))
        genuine_dropped += _feed(inbox, k, _leader_at(k)) is not None
        fake_latest += inbox.latest[1].msg.nonce == 666
    assert fake_latest == 0 and genuine_dropped == 0 and inbox.stats().restarts == 0


def test_a_recorded_session_replayed_after_a_restart_is_refused():
    inbox = Inbox(KEYS, own_id=2, policy=_policy())
    recording = [_leader_at(k) for k in range(20)]
    for k, msg in enumerate(recording):
        _feed(inbox, k, msg)
    # The genuine agent restarts on its flying vehicle (a new session carrying on) ...
    for k in range(20, 40):
        inbox.new_round()
        _feed(inbox, k, _leader_at(k, nonce=42, seq=k - 19))
    assert inbox.latest[1].msg.nonce == 42
    # ... then the old session, recorded, is played back (as it was, then shifted to look current).
    for n, msg in enumerate(recording):
        k = 40 + n
        inbox.new_round()  # a poll per tick (the unread-flood budget is per poll)
        assert _feed(inbox, k, msg) is DropReason.REPLAY
        shifted = msgspec.structs.replace(_leader_at(k, seq=msg.seq), nonce=NONCE)
        assert _feed(inbox, k, shifted) is DropReason.REPLAY
        _feed(inbox, k, _leader_at(k, nonce=42, seq=k - 19))
    assert inbox.latest[1].msg.nonce == 42 and inbox.stats().restarts == 1


def test_one_injected_new_session_changes_nothing():
    inbox = Inbox(KEYS, own_id=2)
    for k in range(10):
        if k == 5:
            assert _feed(inbox, k, _leader_at(k, nonce=7, seq=1)) is DropReason.NEW_SESSION
        assert _feed(inbox, k, _leader_at(k)) is None
    assert inbox.latest[1].session == 1 and inbox.stats().restarts == 0


@settings(max_examples=200, deadline=None)
@given(
    at=st.integers(1, 20),
    seq=st.integers(0, 2**63 - 1),
    nonce=st.sampled_from([0, NONCE, 2**63 - 1]),
    time_s=st.floats(0.0, 1e9),
    dx=st.floats(-1e4, 1e4),
)
def test_one_injected_message_of_any_kind_never_silences_a_sender(at, seq, nonce, time_s, dx):
    """Whatever one injected message says, the genuine stream loses at most CONFIRM - 1 messages."""
    inbox = Inbox(KEYS, own_id=2, policy=_policy())
    lost = 0
    for k in range(at + 10):
        if k == at:
            base = _leader_at(k)
            _feed(inbox, k, _leader_at(k, seq=seq, nonce=nonce, time_s=time_s, x_m=base.x_m + dx), 10.0 + 0.05 * k)
        lost += _feed(inbox, k, _leader_at(k), 10.0 + 0.05 * k) is not None
    assert lost <= CONFIRM - 1
    assert inbox.latest[1].msg == _leader_at(at + 9)


# -- the agent, end to end without a network --------------------------------------------------------


def _fly_follower(inject=None, direct=False):
    """Follower 2's commands over 80 ticks, its peers through an Inbox (as on the bus).
    ``inject(k)`` -> messages put on the bus before the genuine one of tick k; ``direct``: the
    injected messages bypass the inbox (what an agent without these checks would use)."""
    plan = build_plan(_scenario())
    core = AgentCore(params_from_plan(plan, 2, formation_timeout_s=0.2))
    inbox = Inbox(KEYS, own_id=2, policy=Plausibility.from_scenario(plan.scenario))
    out = []
    for k in range(80):
        own_t = 10.02 + 0.05 * k
        spoofs = inject(k) if inject else []
        peers = None
        for msg in spoofs:
            if direct:
                peers = {msg.id: msg}  # straight to the agent: no checks
            else:
                inbox.ingest(KEYS.state(msg.id), encode(msg), 0.05 * k, own_s=own_t)
        inbox.ingest(KEYS.state(1), encode(_leader_at(k)), 0.05 * k, own_s=own_t)
        heard = {pid: h.msg for pid, h in inbox.latest.items()}  # what the agent's runner hands over
        if peers is not None:
            heard.update(peers)
        own = OwnState(own_t, 160.0 - 5.0 * 0.05 * k, -40.0 + 20.0 * 0.05 * k, 1.2, 22.0, 0.0)
        cmd = core.step(own, heard)
        out.append((cmd.u_demand, cmd.out_neighbour))  # the demand: the command may sit at a limit
    return out


SPOOFS = {
    "huge seq": lambda k: [_leader_at(k, seq=2**63 - 1)] if k == 30 else [],
    "clock jump": lambda k: [_leader_at(k, time_s=1e6, seq=k + 1)] if k == 30 else [],
    "teleport": lambda k: [_leader_at(k, x_m=-400.0, seq=k + 1)] if k == 30 else [],
    "unknown leader": lambda k: (
        [leader(9, x_m=150.0, y_m=-30.0, speed_mps=20.0, turn_rate_radps=0.2, seq=k + 1)] if k >= 2 else []
    ),
}


def test_spoofs_on_an_unsecured_bus_change_no_command():
    clean = _fly_follower()
    assert clean[-1][1] == 1  # follows the leader
    for name, inject in SPOOFS.items():
        assert _fly_follower(inject) == clean, name


def test_a_spoof_fed_straight_to_the_agent_would_change_its_command():
    """The test above can fail: the same teleport spoof, bypassing the bus checks, steers the follower."""
    clean = _fly_follower()
    skewed = _fly_follower(SPOOFS["teleport"], direct=True)
    assert max(abs(a[0] - b[0]) for a, b in zip(clean, skewed, strict=True)) > 1e-3


def test_an_unknown_id_is_never_chosen_even_if_heard():
    """Bypassing the bus checks, an aircraft the scenario does not list is still never chosen."""
    flown = _fly_follower(SPOOFS["unknown leader"], direct=True)
    assert all(out != 9 for _u, out in flown)


def test_seq_sentinel_free_wire_round_trip_keeps_nonce():
    msg = _leader_at(3)
    at = StateMessage.__struct_fields__.index("nonce") + 1  # element 0 is the schema tag
    assert msgspec.msgpack.decode(encode(msg))[at] == NONCE


def test_a_sender_that_left_may_carry_on_but_what_it_had_sent_is_a_recording():
    inbox = Inbox(KEYS, own_id=2, policy=_policy())
    recording = [_leader_at(k) for k in range(10)]
    for k, msg in enumerate(recording):
        assert _feed(inbox, k, msg) is None
    inbox.forget(1)  # its presence ended (a router restart, or it died)
    inbox.new_round()
    assert all(_feed(inbox, 10, msg) is DropReason.REPLAY for msg in recording)  # played back: refused
    assert 1 not in inbox.latest
    assert _feed(inbox, 11, _leader_at(11)) is None  # the same session carrying on: taken
    assert inbox.latest[1].msg.seq == 12


@settings(max_examples=100, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.integers(1, 59),  # the tick it is injected at
            st.sampled_from([0, 7, 666, 2**63 - 1]),  # any nonce but the sender's
            st.integers(0, 2**63 - 1),
            st.floats(0.0, 1e6),
            st.floats(-1e4, 1e4),
        ),
        max_size=60,
    )
)
def test_while_the_sender_talks_no_other_session_ever_replaces_it(injections):
    """Invariant: at 20 Hz the genuine session is never quiet for QUIET_S, so whatever other
    sessions say (and however many of their messages agree), none becomes the latest state and no
    genuine message is lost."""
    inbox = Inbox(KEYS, own_id=2, policy=_policy())
    by_tick = collections.defaultdict(list)
    for at, nonce, seq, time_s, dx in injections:
        by_tick[at].append(_leader_at(at, nonce=nonce, seq=seq, time_s=time_s, x_m=100.0 + dx))
    for k in range(60):
        inbox.new_round()
        for fake in by_tick[k]:
            _feed(inbox, k, fake, 10.0 + 0.05 * k)
        assert _feed(inbox, k, _leader_at(k), 10.0 + 0.05 * k) is None
        assert inbox.latest[1].msg == _leader_at(k)
    assert inbox.stats().restarts == 0
