"""One line of `mission check`'s answer: a status, the check it came from, and what it found."""

from dataclasses import dataclass, field

OK, WARN, FAIL, INFO = "ok", "warn", "fail", "info"


@dataclass(frozen=True)
class Finding:
    status: str  # ok | warn | fail | info
    check: str  # graph | assumption1 | leader | saturation | stability | gains | fence | separation | airframe
    message: str
    vehicle: int | None = None
    data: dict = field(default_factory=dict)

    def line(self) -> str:
        who = f" vehicle {self.vehicle}" if self.vehicle is not None else ""
        return f"{self.status.upper():4} {self.check}{who}: {self.message}"
