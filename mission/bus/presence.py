"""Presence that proves itself: on a signed bus a liveliness token counts only with a signature.

A zenoh liveliness token carries no payload, so anyone allowed to declare ``<id>/alive`` (a
router-key holder, or anyone on an open bus) could make aircraft ``id`` look present, which
stops ``mission start --id <id>`` from starting. So on a signed bus each aircraft session also
puts a signed *presence claim* on ``circumnav/<swarm>/<id>/presence`` when it opens and every
:data:`CLAIM_PERIOD_S` while it is polled, and every verified state message counts as one too. A
receiver believes ``id`` present while its token exists **and** its latest verified claim was
signed less than :data:`PRESENCE_TTL_S` ago (the claim's own signed time, so a replayed claim
never extends that). A recording replayed later is stale (:mod:`mission.bus.signing`); one
replayed within the window can make a dead aircraft look alive for at most ``PRESENCE_TTL_S``.

The claim's body: a MessagePack array ``[id, nonce]`` (the sender's session nonce). Pure: no
zenoh, no clocks of its own.
"""

from __future__ import annotations

import logging
from collections import Counter

import msgspec

from mission.bus.keys import KeySpace
from mission.bus.message import DropReason, MessageRejected
from mission.bus.signing import Verifier

CLAIM_PERIOD_S = 0.5  # wall seconds between an aircraft's presence claims
PROOF_WAIT_S = 4 * CLAIM_PERIOD_S  # how long a held token's aircraft has to prove itself
PRESENCE_TTL_S = 3.0  # a claim (or verified state) older than this no longer proves presence

log = logging.getLogger("mission.bus")
_encoder = msgspec.msgpack.Encoder()
_decoder = msgspec.msgpack.Decoder(tuple[int, int])


def claim_body(aircraft_id: int, nonce: int) -> bytes:
    return _encoder.encode((aircraft_id, nonce))


class Proofs:
    """The latest verified presence proof of each aircraft (its signed Unix time)."""

    def __init__(self, keys: KeySpace, verifier: Verifier, ttl_s: float = PRESENCE_TTL_S):
        self.keys = keys
        self.verifier = verifier
        self.ttl_s = ttl_s
        self.signed_at: dict[int, float] = {}
        self.dropped: Counter[str] = Counter()

    def ingest(self, key: str, payload: bytes, wall_s: float) -> DropReason | None:
        """Take in one presence claim; returns why it was refused, or None."""
        reason = self._check(key, payload, wall_s)
        if reason is not None:
            self.dropped[reason.value] += 1
        return reason

    def _check(self, key: str, payload: bytes, wall_s: float) -> DropReason | None:
        ident = self.keys.id_of(key, "presence")
        if ident is None:
            return DropReason.BAD_KEY
        try:
            body, signed_s = self.verifier.open(key, ident, payload, wall_s)
        except MessageRejected as exc:
            return exc.reason
        try:
            claimed, _nonce = _decoder.decode(body)
        except (msgspec.DecodeError, msgspec.ValidationError):
            return DropReason.MALFORMED
        if claimed != ident:
            return DropReason.SPOOFED
        self.note(ident, signed_s)
        return None

    def note(self, aircraft_id: int, signed_s: float) -> None:
        """A verified message of ``aircraft_id`` signed at ``signed_s`` (a claim or a state)."""
        if signed_s > self.signed_at.get(aircraft_id, -1.0):
            self.signed_at[aircraft_id] = signed_s

    def proven(self, aircraft_id: int, wall_s: float) -> bool:
        signed = self.signed_at.get(aircraft_id)
        return signed is not None and wall_s - signed <= self.ttl_s


def wait_for_proof(session, keys: KeySpace, verifier: Verifier, aircraft_id: int, timeout_s: float) -> bool:
    """On an open zenoh ``session``: does ``aircraft_id`` prove its presence (a verified claim or
    state signed within the TTL) within ``timeout_s``? For the one-agent-per-aircraft check: a
    token alone, on a signed bus, may be anyone's."""
    import time

    import zenoh

    proofs = Proofs(keys, verifier)
    subs = [
        session.declare_subscriber(k, zenoh.handlers.RingChannel(256))
        for k in (keys.presence(aircraft_id), keys.state(aircraft_id))
    ]
    try:
        deadline = time.monotonic() + timeout_s
        while True:
            for sub, leaf in zip(subs, ("presence", "state"), strict=True):
                while (sample := sub.try_recv()) is not None:
                    key, payload, wall = str(sample.key_expr), sample.payload.to_bytes(), time.time()
                    if leaf == "presence":
                        proofs.ingest(key, payload, wall)
                    else:
                        try:
                            _body, signed_s = verifier.open(key, aircraft_id, payload, wall)
                        except MessageRejected:
                            continue
                        proofs.note(aircraft_id, signed_s)
            if proofs.proven(aircraft_id, time.time()):
                return True
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.02)
    finally:
        for sub in subs:
            sub.undeclare()


def token_holder_proven(session, keys: KeySpace, verifier: Verifier, aircraft_id: int) -> bool:
    """``aircraft_id``'s token is held: does its holder prove to be it within PROOF_WAIT_S? If
    not, say so (once, on the ``mission.bus`` logger) and count the token as nobody's."""
    if wait_for_proof(session, keys, verifier, aircraft_id, PROOF_WAIT_S):
        return True
    log.warning(
        "swarm bus: aircraft %d's presence token is held, but nobody proved to be aircraft %d within %g s "
        "(no signed claim): ignored (a squatter, a frozen agent, or one of an unsigned bus)",
        aircraft_id, aircraft_id, PROOF_WAIT_S,
    )  # fmt: skip
    return False
