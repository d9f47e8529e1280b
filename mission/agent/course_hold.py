"""The course hold on one aircraft (docs/guides/wind.md, "Gusts and the course hold"): the course
error ``e`` estimated from the GPS course alone. No I/O.

The batch engines know each gust update and add its swing of the course to ``e``; the agent sees
only its measured course. It keeps a reference course ``chi_ref`` that integrates the course rate
the aircraft was *told* to fly (the law's ``u`` with the hold's ``-k_c e`` and the bank limit:
what the bank setpoint asks for) and relaxes toward the measured course with the hold's 2 s time
constant; ``e = wrap(chi - chi_ref)``. In state form, per tick of measured length ``dt``:

    e_k = e_{k-1} exp(-k_c dt) + wrap(chi_k - chi_{k-1} - r_{k-1} dt)

the old error forgotten as the engines forget it, plus the course change the command does not
explain (``r_{k-1}`` the rate told at the previous tick). An aircraft that flies what it is told
in still air or a steady wind adds nothing, so ``e`` stays 0 and the law is the one without the
hold; a gust's swing ``D`` between two ticks adds ``D`` and is then forgotten exactly as in the
engines (``mission.guidance.wind.course_error_decay``). Integrating the law's ``u`` before the
hold instead would count the hold's own correction as a new swing and forget ``e`` twice as fast.

A real aircraft follows a new bank a roll time constant late; that lag shows as a small ``e``
(about the lag times the change of rate) that the hold flies out with the turn, not against it.
What the estimate cannot tell from a gust it must not fly: it restarts from 0 after a gap in the
telemetry (a reconnect), a course too slow to mean anything, a safe hold, or a tick the aircraft
was not steered by the agent (another flight mode), and it is clamped. A stale course cannot pass
for a steady one: the tick's time is the stamp of the GLOBAL_POSITION_INT the course comes from
(mission.link.telemetry), so a course that stops coming is a gap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mission.agent.model import OwnState
from mission.agent.wind_steer import WindSteer, WindSteerParams, steer_in_wind
from mission.guidance.wind import COURSE_HOLD_GAIN

# Below this ground speed the GPS course is mostly velocity noise (0.2 m/s of it is 0.04 rad at
# 5 m/s) and no fixed wing flies there in its envelope: the estimate restarts.
MIN_GROUND_SPEED_MPS = 5.0
# A gap between ticks this long (vehicle s) is a lost link or a stalled agent, not a gust: the
# course change over it says nothing about the hold's error. Skipped ticks under load are shorter.
MAX_GAP_S = 1.0
# Largest error flown out (rad, 20 deg): three times a moderate gust's swing of a 25 m/s
# aircraft (~0.1 rad); more is a missed turn or a mode the aircraft was in, and the hold's ask
# k_c e = 0.17 rad/s already needs most of a small fixed wing's bank.
MAX_COURSE_ERROR_RAD = math.radians(20.0)


def wrap(angle_rad: float) -> float:
    """``angle_rad`` in [-pi, pi]."""
    return math.remainder(angle_rad, math.tau)


def next_course_error(error_rad: float, dt_s: float, course_prev: float, course_now: float, rate_told: float) -> float:
    """The course error one tick of ``dt_s`` later: ``error_rad`` forgotten with the hold's time
    constant, plus the course change from ``course_prev`` to ``course_now`` that the course rate
    ``rate_told`` (rad/s, + left, held over the tick) does not explain; wrapped and clamped."""
    swing = wrap(course_now - course_prev - rate_told * dt_s)
    e = error_rad * math.exp(-COURSE_HOLD_GAIN * dt_s) + swing
    return min(max(wrap(e), -MAX_COURSE_ERROR_RAD), MAX_COURSE_ERROR_RAD)


@dataclass
class CourseErrorEstimate:
    """The course error of one aircraft from tick to tick: :meth:`update` with each tick's measured
    course, :meth:`told` with the course rate that tick's setpoint asks for, :meth:`reset` when
    the aircraft did not fly it."""

    error_rad: float = 0.0
    _last: tuple[float, float] | None = None  # (vehicle time s, course rad) of the last tick
    _rate_told: float | None = None  # course rate told since then (None: nothing was)

    def update(self, time_s: float, course_rad: float | None, ground_speed_mps: float | None) -> float:
        """The error at this tick (vehicle time ``time_s``, measured course and ground speed; None:
        the telemetry had none). Restarts from 0 when the course means nothing or the last tick
        is too far back (or ahead: a restarted vehicle clock)."""
        if (
            course_rad is None
            or ground_speed_mps is None
            or not math.isfinite(course_rad)
            or not ground_speed_mps >= MIN_GROUND_SPEED_MPS
        ):
            self.reset()
            return 0.0
        last, rate = self._last, self._rate_told
        self._last, self._rate_told = (time_s, course_rad), None
        dt = None if last is None else time_s - last[0]
        if last is None or rate is None or dt is None or not 0.0 < dt <= MAX_GAP_S:
            self.error_rad = 0.0
            return 0.0
        self.error_rad = next_course_error(self.error_rad, dt, last[1], course_rad, rate)
        return self.error_rad

    def told(self, course_rate_radps: float) -> None:
        """The course rate (rad/s, + left) this tick's setpoint asks the aircraft to fly."""
        self._rate_told = course_rate_radps if math.isfinite(course_rate_radps) else None

    def reset(self) -> None:
        """Forget everything: the next tick starts a new estimate at 0."""
        self.error_rad, self._last, self._rate_told = 0.0, None, None


def steer_held(
    p: WindSteerParams | None, estimate: CourseErrorEstimate, own: OwnState, u: float, plain: bool
) -> WindSteer | None:
    """The ground-frame law's setpoints for the saturated course rate ``u`` with the course hold
    on ``estimate`` (updated with this tick), or None without the law (``p`` None: still air or
    air mode) or without a GPS course and heading. ``plain``: fly ``u`` without the hold (a safe
    hold's orbit) and forget the estimate."""
    if p is None or own.ground_speed_mps is None or own.heading_rad is None:
        estimate.reset()
        return None
    if plain:
        estimate.reset()
    e = 0.0 if plain else estimate.update(own.time_s, own.gamma_rad, own.ground_speed_mps)
    w = steer_in_wind(p, u, own.ground_speed_mps, own.speed_mps, own.heading_rad, own.gamma_rad, e)
    if not plain:
        estimate.told(w.course_rate_radps)
    return w
