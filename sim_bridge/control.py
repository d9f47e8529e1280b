"""Scalar control primitives shared by the inner loops. Pure functions, plain floats.

Plain ``math`` rather than numpy on purpose: these run once per control tick on one
aircraft, where numpy's per-call overhead would cost more than JSBSim's own step. For the same
reason the clip is written out inline in ``slew``/``integrate`` (a Python call is a sizeable
part of a tick; builtin ``min``/``max`` are slower still).
"""


def clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def slew(target: float, current: float, rate_up: float, rate_down: float, dt_s: float) -> float:
    """Move ``current`` toward ``target`` at most ``rate_up`` (increasing) or ``rate_down``
    (decreasing) units per second; both rates positive."""
    step, lo, hi = target - current, -rate_down * dt_s, rate_up * dt_s
    return current + (lo if step < lo else hi if step > hi else step)


def integrate(integral: float, error: float, ki: float, dt_s: float, limit: float, hold: bool = False) -> float:
    """Integrator ``integral + ki*error*dt`` clipped to ``±limit``; ``hold`` freezes it (anti-windup)."""
    if hold:
        return integral
    x = integral + ki * error * dt_s
    return -limit if x < -limit else limit if x > limit else x
