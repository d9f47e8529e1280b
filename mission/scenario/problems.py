"""How the scenario loader words and gathers its refusals: each line names the file, the vehicle
(if any) and the key; a file's problems are raised together, one line each, up to ten."""

import re
import typing
from typing import Any

import msgspec

from mission.errors import ScenarioError

MAX_REPORTED = 10  # problems listed per file; the rest are counted


class Where:
    """Builds error messages that start with the file (and vehicle) they are about."""

    def __init__(self, source: str, vehicle: str | None = None):
        self.source = source
        self.vehicle = vehicle

    def at_vehicle(self, label: str) -> "Where":
        return Where(self.source, label)

    def error(self, message: str) -> ScenarioError:
        prefix = f"{self.source}: {self.vehicle}: " if self.vehicle else f"{self.source}: "
        return ScenarioError(prefix + message)


# DOTALL: a quoted TOML key may hold a newline, which msgspec quotes as it is in its message.
_MSGSPEC_PATH = re.compile(r"^(?P<msg>.*?)(?: - at `\$(?P<path>[^`]*)`)?$", re.DOTALL)


def convert(obj: Any, struct: type[msgspec.Struct], where: Where, section: str):
    """msgspec conversion with its error rewritten as 'section key 'x': problem'."""
    if not isinstance(obj, dict):
        raise where.error(f"{section} must be a table")
    try:
        return msgspec.convert(obj, struct)
    except msgspec.ValidationError as exc:
        match = _MSGSPEC_PATH.match(str(exc))
        assert match is not None  # every string matches: the path part is optional, "." spans newlines
        msg, path = match.group("msg"), (match.group("path") or "")
        unknown = re.match(r"Object contains unknown field `(.+)`", msg, re.DOTALL)
        missing = re.match(r"Object missing required field `(.+)`", msg, re.DOTALL)
        lead = f"{section}: " if section else ""
        if unknown:
            allowed = ", ".join(struct.__struct_fields__)
            raise where.error(f"{lead}unknown key {unknown.group(1)!r} (allowed: {allowed})") from None
        if missing:
            raise where.error(f"{lead}missing key {missing.group(1)!r}") from None
        key = path.lstrip(".").split(".")[0].split("[")[0] if path else "?"
        lead = f"{section} " if section else ""
        if msg.startswith("Invalid enum value"):
            msg += f" (allowed: {', '.join(repr(v) for v in _allowed_values(struct, key))})"
        raise where.error(f"{lead}key {key!r}: {msg[0].lower() + msg[1:]}") from None


def _allowed_values(struct: type, key: str) -> list:
    """The values a ``Literal[...]`` field of ``struct`` accepts (``Optional`` unwrapped)."""
    hint = typing.get_type_hints(struct).get(key)
    literals = [hint] if typing.get_origin(hint) is typing.Literal else list(typing.get_args(hint))
    return [v for lit in literals if typing.get_origin(lit) is typing.Literal for v in typing.get_args(lit)]


class Problems:
    """Collects one line per problem; raises them together, as one ScenarioError, at the end."""

    def __init__(self, source: str):
        self.source = source
        self.lines: list[str] = []
        self._non_finite: list[str] = []  # "file: vehicle 2: key 'speed'" already refused as NaN/inf

    def add(self, error: ScenarioError) -> None:
        for line in str(error).splitlines():  # a vehicle's refusal may carry several
            # A NaN fails every later rule on its key too ("must be > 0, got nan"): say it once.
            if not any(line.startswith(where) for where in self._non_finite):
                self.lines.append(line)

    def add_non_finite(self, where_key: ScenarioError, value: float) -> None:
        self.lines.append(f"{where_key}: non-finite number {value}")
        self._non_finite.append(str(where_key))

    def attempt(self, step, *args):
        """``step(*args)``, or None with its refusal noted."""
        try:
            return step(*args)
        except ScenarioError as exc:
            self.add(exc)
            return None

    def raise_if_any(self) -> None:
        if not self.lines:
            return
        shown = self.lines[:MAX_REPORTED]
        if len(self.lines) > MAX_REPORTED:
            shown.append(f"{self.source}: and {len(self.lines) - MAX_REPORTED} more problems")
        raise ScenarioError("\n".join(shown))
