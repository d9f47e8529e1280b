"""Told which peers changed, the core decides exactly as when it looks at every peer.

The runner hands the core the ids the bus heard (or forgot) since the last tick, so a follower on
its out-neighbour does its per-peer bookkeeping for one aircraft instead of N - 1. This flies two
cores through the same random swarm history (peers publishing or falling silent, restarting,
leaving and coming back, stale ones, relay times or none): one told what changed, one not.
Every command, event included, must be the same.
"""

from hypothesis import given, settings
from hypothesis import strategies as st

from mission.agent.core import AgentCore, OwnState, PeerState
from tests.agent.params import agent_params

ORDER = {1: 0, 2: 1, 3: 2, 4: 3, 5: 4}
OWN_ID = 4
PEERS = (1, 2, 3, 5)

step_events = st.fixed_dictionaries(
    {
        "publish": st.sets(st.sampled_from(PEERS)),  # these send a new state this tick
        "restart": st.sets(st.sampled_from(PEERS), max_size=1),  # a new session (nonce), seq from 1
        "leave": st.sets(st.sampled_from(PEERS), max_size=1),  # liveliness lost: gone from the bus
        "lag": st.floats(0.0, 0.2),
        "relayed": st.booleans(),
    }
)


def _core():
    return AgentCore(agent_params(id=OWN_ID, order=ORDER, stale_s=0.3, formation_timeout_s=0.2, holddown_s=0.1))


@settings(max_examples=150, deadline=None)
@given(
    history=st.lists(step_events, min_size=5, max_size=60), x0=st.lists(st.floats(-500, 500), min_size=4, max_size=4)
)
def test_a_core_told_what_changed_decides_as_one_that_looks_at_every_peer(history, x0):
    told, full = _core(), _core()
    peers: dict[int, PeerState] = {}
    seq = dict.fromkeys(PEERS, 0)
    nonce = dict.fromkeys(PEERS, 1)
    t = 0.0
    for k, ev in enumerate(history):
        t = 0.05 * (k + 1)
        changed = set()
        for pid in ev["leave"]:
            if peers.pop(pid, None) is not None:
                changed.add(pid)
        for pid in ev["restart"]:
            nonce[pid] += 1
            seq[pid] = 0
        for pid in ev["publish"] - ev["leave"]:
            seq[pid] += 1
            i = PEERS.index(pid)
            role = "leader" if pid == 1 else "follower"
            peers[pid] = PeerState(
                pid, role, t - ev["lag"], x0[i] + 10.0 * k, 20.0 * pid, 0.3, 20.0, 0.05,
                None, 0 if role == "leader" else 1, 1, seq[pid], nonce[pid],
            )  # fmt: skip
            changed.add(pid)
        heard = {pid: t - 0.01 for pid in peers} if ev["relayed"] else None
        me = OwnState(t, 0.0, 0.0, 1.0, 20.0, 0.0)
        a = told.step(me, dict(peers), heard, changed=changed)
        b = full.step(me, dict(peers), heard)
        assert a == b, (k, a, b)
