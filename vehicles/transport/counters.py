"""What a MAVLink channel saw and did not act on (``vehicles.mavlink_io.Channel.counters``)."""

from dataclasses import dataclass, field


@dataclass
class Counters:
    """What a channel saw that it did not act on; reported, never raised."""

    received: int = 0
    sent: int = 0
    bad_crc: int = 0
    garbage: int = 0  # bad prefix, bad length, truncated datagrams
    bad_signature: int = 0  # unsigned or wrongly signed while signing is on
    other_system: int = 0  # addressed to someone else
    duplicate_system: int = 0  # another autopilot claiming our system id
    extra: dict = field(default_factory=dict)

    def count(self, name: str, n: int = 1) -> None:
        if hasattr(self, name) and name != "extra":
            setattr(self, name, getattr(self, name) + n)
        else:
            self.extra[name] = self.extra.get(name, 0) + n

    def as_dict(self) -> dict:
        out = {k: v for k, v in self.__dict__.items() if k != "extra"}
        out.update(self.extra)
        return out
