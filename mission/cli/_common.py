"""Small helpers shared by sub-commands: JSON output, progress on a terminal."""

import json
import os
import sys
from pathlib import Path

from mission.errors import MissionError

# Local MAVLink ports: `mission vehicle` listens on udpin:127.0.0.1:<base + id> by default and
# `mission start` sends to udpout:127.0.0.1:<base + id>.
DEFAULT_PORT_BASE = 14560


def check_output_file(target: str | None) -> None:
    """Refuse an unwritable --json PATH before any work is done ('-' is stdout)."""
    if not target or target == "-":
        return
    parent = Path(target).resolve().parent
    if not parent.is_dir():
        raise MissionError(f"--json {target}: directory {parent} does not exist")
    if Path(target).is_dir() or not os.access(parent, os.W_OK):
        raise MissionError(f"--json {target}: cannot write there")


def prepare_output_dir(target: str | None) -> None:
    """Create --plot/--log-dir DIR up front, so a bad path fails before a long run, not after."""
    if not target:
        return
    try:
        Path(target).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise MissionError(f"cannot create directory {target}: {exc.strerror}") from None
    if not os.access(target, os.W_OK):
        raise MissionError(f"cannot write into directory {target}")


def write_json(obj, target: str) -> None:
    text = json.dumps(obj, indent=2)
    if target == "-":
        sys.stdout.write(text + "\n")
    else:
        with open(target, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")


class Progress:
    """A one-line progress bar on stderr, shown only when stderr is a terminal."""

    def __init__(self, label: str, enabled: bool | None = None):
        self.label = label
        self.enabled = sys.stderr.isatty() if enabled is None else enabled

    def __call__(self, fraction: float) -> None:
        if self.enabled:
            bar = "#" * int(30 * fraction)
            sys.stderr.write(f"\r{self.label} [{bar:<30}] {100 * fraction:5.1f}%")
            sys.stderr.flush()

    def done(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
