"""Scalar control primitives shared by the inner loops. Pure functions, plain floats.

Plain floats rather than numpy on purpose: these run once per control tick on one aircraft,
where numpy's per-call overhead would cost more than JSBSim's own step. The one clip is
:func:`vehicles.limits.saturate_scalar` (the scalar face of the stack's ``saturate``).
"""

from vehicles.limits import saturate_scalar as clip


def slew(target: float, current: float, rate_up: float, rate_down: float, dt_s: float) -> float:
    """Move ``current`` toward ``target`` at most ``rate_up`` (increasing) or ``rate_down``
    (decreasing) units per second; both rates positive."""
    return current + clip(target - current, -rate_down * dt_s, rate_up * dt_s)


def integrate(integral: float, error: float, ki: float, dt_s: float, limit: float, hold: bool = False) -> float:
    """Integrator ``integral + ki*error*dt`` clipped to ``±limit``; ``hold`` freezes it (anti-windup)."""
    if hold:
        return integral
    return clip(integral + ki * error * dt_s, -limit, limit)
