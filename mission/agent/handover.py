"""The long safe hold's hand-over to the autopilot and the take-back after it, per autopilot
through the link's profile (docs/reference/px4.md#how-the-agent-flies-px4):

- ArduPlane: the setpoints stop and 3 s later its GUIDED timeout flies the GUIDED target, the
  orbit the agent set at start; the mode stays GUIDED, so taking back is steering again.
- PX4: the stopped setpoints alone would give COM_OBL_RC_ACT's mode (Position by default: straight
  on). So the agent sends DO_REPOSITION into Hold about its hold orbit's centre at its own layer,
  and when a valid neighbour is back it runs the start sequence's middle again (setpoints for
  1 s, OFFBOARD, confirmed by heartbeat).

That Hold is the agent's own doing, told to the pilot watch (``PilotWatch.expect``), so it is no
override. Any other mode change meanwhile is the pilot's: the agent then never takes back.
The commands run on a thread of their own: the control loop never waits for their ACKs.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from mission.agent.override import PilotWatch
from mission.agent.safehold import HoldOrbit, hold_orbit
from mission.errors import MissionError


class Handover:
    """Feed :meth:`update` each tick with whether the agent's core steers (``False``: handed
    over) and the pilot watch; ``log(text)`` records what happened."""

    def __init__(self, link, orbit: HoldOrbit | None, log: Callable[[str], None]):
        self.link = link
        self.orbit = orbit
        self.log = log
        self.handed = False
        self._busy: threading.Thread | None = None

    @classmethod
    def of(cls, link, plan, aircraft_id: int, flight_log) -> Handover:
        """The hand-over about aircraft ``aircraft_id``'s own hold orbit, logged in ``flight_log``
        on the vehicle's clock."""

        def log(text: str) -> None:
            st = link.state()
            flight_log.event(0.0 if st is None else st.time_s, text)

        return cls(link, hold_orbit(plan, aircraft_id), log)

    def update(self, steer: bool, watch: PilotWatch) -> None:
        mode = self.link.hand_over_mode
        if not steer and not self.handed:
            self.handed = True
            if mode is not None and self.orbit is not None:
                watch.expect(mode)  # before the command: its first heartbeat must not read as an override
                self._run(self._give, watch)
        elif steer and self.handed:
            self.handed = False
            if mode is not None and watch.expected == mode and not watch.overridden and watch.mode == mode:
                self._run(self._take, watch)
            else:
                watch.expect(None)

    def _run(self, target, watch: PilotWatch) -> None:
        if self._busy is not None:
            self._busy.join()  # a give still under way finishes before its take
        self._busy = threading.Thread(target=target, args=(watch,), name="handover", daemon=True)
        self._busy.start()

    def _give(self, watch: PilotWatch) -> None:
        o = self.orbit
        if o is None:
            return
        try:
            self.link.hand_over(*o.centre_m, o.altitude_m, o.radius_m, o.ccw)
        except MissionError as exc:
            watch.expect(None)  # whatever the vehicle does now is not ours
            self.log(
                f"safe hold: hand-over to {self.link.hand_over_mode} refused ({exc}): the autopilot's own failsafe acts"
            )
            return
        self.log(
            f"safe hold: handed over, {self.link.hand_over_mode} about ({o.centre_m[0]:.0f}, {o.centre_m[1]:.0f}) at {o.altitude_m:g} m"
        )

    def _take(self, watch: PilotWatch) -> None:
        try:
            self.link.take_back()
        except MissionError as exc:
            self.log(f"safe hold ended, but taking the vehicle back failed ({exc}); it stays in {watch.mode}")
            return
        watch.expect(None)
        self.log(f"safe hold ended: the agent's own {self.link.hand_over_mode} taken back, steering again")
