"""Signed state without a network: the roster, the envelope, what a receiver refuses, presence
proofs, and the key files (O_EXCL | O_NOFOLLOW, 0600)."""

from __future__ import annotations

import logging
import os
import types

import pytest
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey

from mission.bus import DropReason, Inbox, KeySpace, encode
from mission.bus.files import write_private
from mission.bus.presence import Proofs, claim_body
from mission.bus.secure import make_ca, make_deployment
from mission.bus.signing import REPLAY_WINDOW_S, Signer
from mission.bus.trust import SIGNERS_FILE, issue_signer, load_trust
from mission.errors import BusError
from tests.bus.helpers import follower

SWARM = "hsign"
KEYS = KeySpace(SWARM)
T0 = 1_800_000_000.0  # a wall clock (Unix s)


@pytest.fixture(scope="module")
def deployment(tmp_path_factory):
    return make_deployment(types.SimpleNamespace(ids=(1, 2, 3)), tmp_path_factory.mktemp("keys"), swarm=SWARM)


def _state(k: int, aircraft_id: int = 3, nonce: int = 77):
    return encode(follower(aircraft_id, out=1, time_s=10.0 + 0.05 * k, seq=k + 1, nonce=nonce))


def _receiver(deployment) -> Inbox:
    return Inbox(KEYS, own_id=1, verifier=load_trust(deployment.monitor_dir).verifier())


def test_each_aircraft_gets_its_own_key_bound_to_its_id(deployment):
    three = load_trust(deployment.host_dir(3), own_id=3)
    assert sorted(three.roster) == [1, 2, 3] and three.signer.aircraft_id == 3
    assert load_trust(deployment.monitor_dir).signer is None  # a monitor signs nothing
    with pytest.raises(BusError, match="not aircraft 2's signing key"):
        load_trust(deployment.host_dir(3), own_id=2)  # host 3's key is not 2's
    for path in (deployment.host_dir(3) / "state-signing.key", deployment.out_dir / SIGNERS_FILE):
        assert path.stat().st_mode & 0o077 == 0


def test_a_certificate_not_issued_by_the_swarm_ca_is_refused(deployment, tmp_path):
    _, rogue_key, rogue_cert = make_ca()  # the attacker's own CA, a certificate "aircraft-3"
    _, pem = issue_signer(rogue_key, rogue_cert, 3, 30)
    forged = tmp_path / "forged"
    forged.mkdir()
    (forged / "ca.pem").write_bytes((deployment.out_dir / "ca.pem").read_bytes())
    (forged / SIGNERS_FILE).write_bytes(pem)
    with pytest.raises(BusError, match="not issued by the swarm CA"):
        load_trust(forged)


def test_only_the_aircraft_itself_signs_what_receivers_accept(deployment, caplog):
    inbox = _receiver(deployment)
    genuine = load_trust(deployment.host_dir(3), own_id=3).signer
    host_2 = load_trust(deployment.host_dir(2), own_id=2).signer  # what a compromised host 2 holds
    stranger = Signer(3, Ed25519PrivateKey.generate())  # a key of its own claiming to be 3
    key = KEYS.state(3)
    with caplog.at_level(logging.WARNING, logger="mission.bus"):
        assert inbox.ingest(key, host_2.seal(key, _state(0), T0), 0.0, wall_s=T0) is DropReason.BAD_SIGNATURE
        assert inbox.ingest(key, stranger.seal(key, _state(0), T0), 0.0, wall_s=T0) is DropReason.BAD_SIGNATURE
        for k in range(3):  # an old or open-bus peer: said once, then counted
            assert inbox.ingest(key, _state(k), 0.0, wall_s=T0) is DropReason.UNSIGNED
    assert [r.getMessage() for r in caplog.records if "unsigned" in r.getMessage()] and len(caplog.records) == 2
    # The signature binds the key: 3's genuine state re-put on 2's key, or as a presence claim, is refused.
    sealed = genuine.seal(key, _state(0), T0)
    assert inbox.ingest(KEYS.state(2), sealed, 0.0, wall_s=T0) is DropReason.BAD_SIGNATURE
    assert inbox.latest == {}
    assert inbox.ingest(key, sealed, 0.0, wall_s=T0) is None
    assert inbox.latest[3].msg.seq == 1
    assert inbox.stats().dropped == {"bad_signature": 3, "unsigned": 3}


def test_replays_are_refused_late_or_within_the_window(deployment):
    inbox = _receiver(deployment)
    signer = load_trust(deployment.host_dir(3), own_id=3).signer
    key = KEYS.state(3)
    recording = [signer.seal(key, _state(k), T0 + 0.05 * k) for k in range(10)]
    for k, sealed in enumerate(recording):
        assert inbox.ingest(key, sealed, 0.05 * k, wall_s=T0 + 0.05 * k) is None
    # Within the window: the signed seq is old (or the very same bytes: a copy, no news).
    assert inbox.ingest(key, recording[3], 0.6, wall_s=T0 + 0.6) is DropReason.OUT_OF_ORDER
    assert inbox.ingest(key, recording[-1], 0.6, wall_s=T0 + 0.6) is None and inbox.latest[3].msg.seq == 10
    # Later (a recorded session played back to a receiver that never saw it): stale.
    fresh = _receiver(deployment)
    late = T0 + REPLAY_WINDOW_S + 1.0
    assert all(fresh.ingest(key, s, late, wall_s=late) is DropReason.STALE for s in recording)
    assert fresh.latest == {}


def test_presence_is_proven_only_by_the_aircraft_and_only_for_a_while(deployment):
    proofs = Proofs(KEYS, load_trust(deployment.monitor_dir).verifier())
    three = load_trust(deployment.host_dir(3), own_id=3).signer
    two = load_trust(deployment.host_dir(2), own_id=2).signer
    key = KEYS.presence(3)
    assert proofs.ingest(key, two.seal(key, claim_body(3, 5), T0), T0) is DropReason.BAD_SIGNATURE
    assert proofs.ingest(key, three.seal(KEYS.state(3), claim_body(3, 5), T0), T0) is DropReason.BAD_SIGNATURE
    assert not proofs.proven(3, T0)
    claim = three.seal(key, claim_body(3, 5), T0)
    assert proofs.ingest(key, claim, T0) is None and proofs.proven(3, T0 + 1.0)
    # Replaying the same claim later proves nothing more: it is judged by its signed time.
    assert proofs.ingest(key, claim, T0 + 2.9) is None
    assert not proofs.proven(3, T0 + proofs.ttl_s + 0.1)


def test_key_files_are_created_afresh_owner_only_and_never_through_a_symlink(tmp_path):
    path = write_private(tmp_path / "a.key", b"secret")
    assert path.read_bytes() == b"secret" and path.stat().st_mode & 0o777 == 0o600
    with pytest.raises(BusError, match="already exists"):
        write_private(path, b"other")
    victim = tmp_path / "victim"
    victim.write_bytes(b"keep me")
    os.symlink(victim, tmp_path / "trap.key")
    with pytest.raises(BusError, match="already exists|symbolic link"):
        write_private(tmp_path / "trap.key", b"secret")
    assert victim.read_bytes() == b"keep me"
    # Replacing: atomic (rename), 0600 whatever the old mode, the symlink itself replaced.
    os.chmod(path, 0o644)
    write_private(path, b"new", replace=True)
    assert path.read_bytes() == b"new" and path.stat().st_mode & 0o777 == 0o600
    write_private(tmp_path / "trap.key", b"secret", replace=True)
    assert victim.read_bytes() == b"keep me" and not (tmp_path / "trap.key").is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.key", "trap.key", "victim"]  # no temporaries left


def test_a_deployment_never_overwrites_and_the_swarm_can_keep_no_ca_key(deployment, tmp_path):
    with pytest.raises(BusError, match="already exists"):
        make_deployment(types.SimpleNamespace(ids=(1, 2, 3)), deployment.out_dir, swarm=SWARM)
    run = make_deployment(types.SimpleNamespace(ids=(1, 2)), tmp_path / "run", swarm=SWARM, keep_ca_key=False)
    assert not (run.out_dir / "ca.key").exists() and (run.out_dir / "ca.pem").is_file()
    assert sorted(load_trust(run.host_dir(2), own_id=2).roster) == [1, 2]


def test_a_recording_of_the_current_session_played_back_in_order_never_takes_over(deployment):
    """Signed, within the window: 3 goes quiet (it is restarting) and its session, recorded, is
    played back in order. On a signed bus a message of the sender's session that does not follow
    the current one is a copy, never a rival run of it; the restarted 3 takes over."""
    inbox = _receiver(deployment)
    signer = load_trust(deployment.host_dir(3), own_id=3).signer
    key = KEYS.state(3)
    recording = [signer.seal(key, _state(k), T0 + 0.05 * k) for k in range(20)]
    for k, sealed in enumerate(recording):
        assert inbox.ingest(key, sealed, 0.05 * k, wall_s=T0 + 0.05 * k) is None
    for n, sealed in enumerate(recording):  # 3 is silent; the attacker plays it back
        k = 20 + n
        inbox.new_round()
        refused = inbox.ingest(key, sealed, 0.05 * k, wall_s=T0 + 0.05 * k)
        assert refused in (DropReason.OUT_OF_ORDER, DropReason.REPLAY)  # (REPLAY once its session ended)
        restarted = signer.seal(key, _state(k, nonce=78), T0 + 0.05 * k)  # its new session, carrying on
        inbox.ingest(key, restarted, 0.05 * k, wall_s=T0 + 0.05 * k)
    assert inbox.latest[3].msg.nonce == 78 and inbox.stats().restarts == 1


class _Samples:
    """A zenoh session's stand-in for EventChannel's reader: the samples a subscriber would hold."""

    def __init__(self, samples):
        self.samples = list(samples)

    def declare_subscriber(self, key, handler):
        return self

    def try_recv(self):
        return self.samples.pop(0) if self.samples else None


def _sample(key: str, payload: bytes):
    return types.SimpleNamespace(key_expr=key, payload=types.SimpleNamespace(to_bytes=lambda: payload))


def test_events_are_signed_like_states_and_only_the_aircraft_itself_is_believed(deployment):
    """A ground station with the roster believes aircraft 3's events only when 3 sealed them: a
    bare event (an unsigned peer) and one sealed by host 2's key on 3's event key are dropped."""
    import time

    from mission.bus.event import EventMessage, encode_event
    from mission.bus.event_channel import EventChannel

    key = KEYS.event(3)
    body = encode_event(EventMessage(3, 12.5, "vehicle", "Fence breached", 1))
    genuine = load_trust(deployment.host_dir(3), own_id=3).signer
    host_2 = load_trust(deployment.host_dir(2), own_id=2).signer
    forged_as_3 = Signer(3, host_2._key)  # host 2's key, claiming to be 3
    now = time.time()
    samples = [
        _sample(key, genuine.seal(key, body, now)),
        _sample(key, body),  # unsigned
        _sample(key, forged_as_3.seal(key, body, now)),
        _sample(key, genuine.seal(key, body, now - 10 * REPLAY_WINDOW_S)),  # a recording played back
    ]
    channel = EventChannel(_Samples(samples), KEYS, None, verifier=load_trust(deployment.monitor_dir).verifier())
    channel.listen()
    heard = channel.take()
    assert [(m.id, m.text) for m in heard] == [(3, "Fence breached")]
    assert channel.dropped == {
        DropReason.UNSIGNED.value: 1,
        DropReason.BAD_SIGNATURE.value: 1,
        DropReason.STALE.value: 1,
    }
