"""Keep JSBSim off the console.

JSBSim prints a banner and load chatter to stdout; ``set_debug_level(0)`` does not stop the
banner (docs/guides/jsbsim.md). Two things do, and both must happen before the first ``FGFDMExec``:
``JSBSIM_DEBUG=0`` in the environment and a logger of our own installed with
``jsbsim.set_logger`` (thread-local, so every thread that builds an FGFDMExec calls this).
Warnings and errors are kept, not dropped, so a backend can report them.
"""

import os

os.environ.setdefault("JSBSIM_DEBUG", "0")

import jsbsim  # noqa: E402  (the variable above must be set before the import)


class CollectingLogger(jsbsim.FGLogger):
    """An FGLogger that prints nothing and keeps the last WARN-or-worse records."""

    def __init__(self, keep: int = 50):
        super().__init__()
        self._keep = keep
        self._level = None
        self._parts: list[str] = []
        self.records: list[tuple[str, str]] = []  # (level name, message), oldest first

    def set_level(self, level):
        self._level = level
        self._parts = []

    def file_location(self, filename, line):
        pass

    def message(self, message):
        self._parts.append(message)

    def format(self, fmt):
        pass

    def flush(self):
        text = "".join(self._parts).strip()
        self._parts = []
        if text and self._level is not None and self._level >= jsbsim.LogLevel.WARN:
            self.records.append((self._level.name, text))
            del self.records[: -self._keep]


def silence_jsbsim() -> CollectingLogger:
    """Install a silent logger for this thread (idempotent) and return it."""
    current = jsbsim.get_logger()
    if isinstance(current, CollectingLogger):
        return current
    logger = CollectingLogger()
    jsbsim.set_logger(logger)
    return logger
