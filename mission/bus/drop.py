"""Why the bus dropped a received sample: the keys of ``BusStats.dropped`` and of every refusal."""

import enum


class DropReason(str, enum.Enum):
    """Why a received sample was dropped (the keys of ``BusStats.dropped``)."""

    OVERSIZED = "oversized"  # payload longer than MAX_PAYLOAD_BYTES
    MALFORMED = "malformed"  # not MessagePack, or not the schema's shape and types
    VERSION = "version"  # an array whose first element is a schema version other than ours
    NON_FINITE = "non_finite"  # NaN or infinity in a float field
    INVALID = "invalid"  # finite and well-typed but out of range or inconsistent
    SPOOFED = "spoofed"  # id in the key != id in the payload, or someone else using our own id
    # Our own sample (our id and session nonce) routed back to us: zenoh's router mesh can loop a
    # sample back to its origin while its routes re-form (seen after a partition heals). Harmless,
    # and counted apart so that it never reads as a spoof.
    ECHO = "echo"
    BAD_KEY = "bad_key"  # key under the swarm prefix that does not name an aircraft id
    OUT_OF_ORDER = "out_of_order"  # sequence number older than one already accepted from that id
    # Plausibility (mission.bus.plausible), against the scenario and the sender's own history:
    UNKNOWN_ID = "unknown_id"  # sender (or the out-neighbour / root leader it names) not in the scenario
    WRONG_ROLE = "wrong_role"  # role other than the scenario's for that id, or a root leader that is not a leader
    IMPLAUSIBLE_MOTION = "implausible_motion"  # speed or turn rate far outside the scenario's, or a jump in position
    SEQ_JUMP = "seq_jump"  # seq far ahead of what the sender can have sent since (2**63-1 must not silence it)
    CLOCK_JUMP = "clock_jump"  # time_s backwards, or ahead of the time elapsed here: a restart, not news
    NEW_SESSION = "new_session"  # first messages of a new nonce (a restart), held until it is confirmed
    REPLAY = "replay"  # an ended session's message no newer than the last taken from it: a recording
    # The signed bus (mission.bus.signing), checked before anything else:
    UNSIGNED = "unsigned"  # no signature envelope: an old or open-bus peer on a signed bus
    BAD_SIGNATURE = "bad_signature"  # not signed by that aircraft's key (or no key for that id)
    STALE = "stale"  # signed time stamp outside the replay window around the receiver's clock
