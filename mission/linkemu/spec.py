"""``--link "loss=P,delay_ms=D,jitter_ms=J"``: what a bad radio link does to each message."""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from mission.errors import MissionError


class LinkSpecError(MissionError):
    """A ``--link`` value is malformed or out of range."""


@dataclass(frozen=True)
class LinkSpec:
    """Loss probability per datagram and one-way delay ``delay_ms ± jitter_ms`` (uniform), in
    *vehicle* milliseconds: the relay divides by the time scale so that a run at K = 10 sees the
    same link, measured on the aircraft's clocks, as one at K = 1."""

    loss: float = 0.0
    delay_ms: float = 0.0
    jitter_ms: float = 0.0

    def __post_init__(self) -> None:
        for name in ("loss", "delay_ms", "jitter_ms"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise LinkSpecError(f"--link: {name} must be a finite number, got {value!r}")
        if not 0.0 <= self.loss < 1.0:
            raise LinkSpecError(f"--link: loss must be in [0, 1), got {self.loss:g}")
        if self.delay_ms < 0 or self.jitter_ms < 0:
            raise LinkSpecError("--link: delay_ms and jitter_ms must be >= 0")
        if self.jitter_ms > self.delay_ms:
            raise LinkSpecError(
                f"--link: jitter_ms ({self.jitter_ms:g}) larger than delay_ms ({self.delay_ms:g}) would need negative delays"
            )

    @property
    def impaired(self) -> bool:
        return self.loss > 0 or self.delay_ms > 0

    def draw(self, rng: random.Random) -> float | None:
        """One datagram's fate: None = lost, else its one-way delay in vehicle seconds."""
        if self.loss > 0 and rng.random() < self.loss:
            return None
        return self.delay_s(rng)

    def delay_s(self, rng: random.Random) -> float:
        if self.jitter_ms == 0:
            return self.delay_ms / 1000.0
        return rng.uniform(self.delay_ms - self.jitter_ms, self.delay_ms + self.jitter_ms) / 1000.0

    def __str__(self) -> str:
        return f"loss={self.loss:g},delay_ms={self.delay_ms:g},jitter_ms={self.jitter_ms:g}"


def parse_link_spec(text: str) -> LinkSpec:
    """``"loss=0.2,delay_ms=50,jitter_ms=20"`` (any subset, any order) -> LinkSpec."""
    values: dict[str, float] = {}
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        key, sep, value = part.partition("=")
        key = key.strip()
        if not sep:
            raise LinkSpecError(f"--link {text!r}: {part!r} is not KEY=VALUE (keys: loss, delay_ms, jitter_ms)")
        if key not in ("loss", "delay_ms", "jitter_ms"):
            raise LinkSpecError(f"--link {text!r}: unknown key {key!r} (keys: loss, delay_ms, jitter_ms)")
        if key in values:
            raise LinkSpecError(f"--link {text!r}: {key} given twice")
        try:
            values[key] = float(value)
        except ValueError:
            raise LinkSpecError(f"--link {text!r}: {key} = {value.strip()!r} is not a number") from None
    if not values:
        raise LinkSpecError(f"--link {text!r}: nothing given (e.g. loss=0.2,delay_ms=50,jitter_ms=20)")
    return LinkSpec(**values)
