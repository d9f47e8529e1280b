"""The pilot wins (docs/guides/safety.md): whether the agent may steer, from the vehicle's own heartbeat.

Anyone else taking the vehicle out of GUIDED (a pilot's switch, a ground station's RTL, the
vehicle's own failsafe) stops the agent's steering; the agent never switches it back and resumes
only when the vehicle is in GUIDED again. A disarmed vehicle ends the agent's flight. Pure logic:
the runner feeds it each tick's mode and armed flag and acts on what it returns.
"""

from __future__ import annotations

from dataclasses import dataclass

GUIDED = "GUIDED"


@dataclass(frozen=True)
class Verdict:
    """What this tick may do: ``steer`` (send a setpoint), ``stop`` (end the flight), ``event``
    (a line for the flight log, when something changed)."""

    steer: bool
    stop: bool = False
    event: str | None = None


class PilotWatch:
    """Tracks override from the heartbeats heard since the agent took control.

    ``update(mode, armed, confirmed)``: ``confirmed`` is False until a heartbeat newer than the
    agent's own GUIDED/arm commands has arrived (a 1 Hz heartbeat can lag the commands' ACKs; until
    then the ACKed state stands).
    """

    def __init__(self, steer_mode: str = GUIDED) -> None:
        self.steer_mode = steer_mode  # GUIDED (ArduPilot) or OFFBOARD (PX4): the link's profile says
        self.overridden = False
        self.mode: str | None = None
        self.overrides = 0
        self.expected: str | None = None  # the mode the agent's own hand-over put the vehicle in

    def expect(self, mode: str | None) -> None:
        """The agent itself hands the vehicle over into ``mode`` (None: no such mode): seeing it
        is no override; any other mode still is, and is never undone."""
        self.expected = mode

    def update(self, mode: str, armed: bool, confirmed: bool = True) -> Verdict:
        if not confirmed:
            return Verdict(steer=True)
        previous, self.mode = self.mode, mode
        if not armed:
            return Verdict(steer=False, stop=True, event=f"vehicle disarmed (mode {mode}): agent stops steering")
        if mode != self.steer_mode:
            if mode == self.expected and not self.overridden:
                return Verdict(steer=False)  # the agent's own hand-over, not a pilot
            if not self.overridden:
                self.overridden = True
                self.overrides += 1
                return Verdict(
                    steer=False,
                    event=f"pilot override: vehicle switched to {mode} (not by this agent: a pilot, a ground station "
                    "or its own failsafe); not steering, "
                    "not switching it back",
                )
            if mode != previous:
                return Verdict(steer=False, event=f"pilot override: vehicle now in {mode}")
            return Verdict(steer=False)
        if self.overridden:
            self.overridden = False
            return Verdict(steer=True, event=f"pilot override ended: vehicle back in {mode}; steering again")
        return Verdict(steer=True)
