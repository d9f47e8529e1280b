"""The guidance seam: one vehicle's turn-rate demand from its role and state (docs/guides/guidance.md).

Every consumer steers through :func:`turn_demand`: the live agent (``AgentCore``, scalars), the
numpy reference (arrays, one call per role) and the numba kernel (which compiles this very
source). So a new law is a module next to ``leader.py``/``follower.py``, a scenario key that
names it, and one branch here; the engines and the agent follow without edits.

The demand is unsaturated; callers clip it with :func:`mission.guidance.angles.saturate` to the
vehicle's own turn-rate limits.
"""

from mission.guidance.follower import follower_demand_unit, los_unit
from mission.guidance.leader import leader_demand
from mission.guidance.wind import controls, step_rates


def turn_demand(
    is_leader,
    phase,
    x,
    y,
    gamma,
    cos_gamma,
    sin_gamma,
    speed,
    x_j,
    y_j,
    gamma_j,
    c1,
    c2,
    target_x,
    target_y,
    radius,
    direction,
    u_min,
    u_max,
):
    """Unsaturated turn-rate demand (rad/s, + left).

    ``is_leader`` is one bool for the whole call (a scalar: the role picks the law). A leader
    flies its phase's law (``phase``: 0 join, 1 hold, 2 approach) about the target
    ``(target_x, target_y)`` on the orbit ``radius``/``direction``, within its turn-rate limits
    ``u_min``/``u_max`` (it picks which way round to turn by them); the neighbour arguments are
    unused. A follower steers on its out-neighbour j: j's heading ``gamma_j`` and the bearing to
    j's position ``(x_j, y_j)``; ``c1``/``c2`` are the gains, the target and limit arguments are
    unused.
    ``cos_gamma``/``sin_gamma`` are the own heading's cos/sin. Elementwise in everything else.

    In wind (docs/guides/wind.md) every heading here is a course over ground (own and j's), and
    the leader's ``speed`` is its scenario speed in both modes (the engines) or its airspeed (the
    agent in air mode); the demand is then a course rate that :func:`wind_step` flies as
    ``u V_g / v`` on a bound of the airspeed range (mission.guidance.wind.path_rate) and turns
    into airspeed and bank.
    """
    if is_leader:
        return leader_demand(
            phase, x, y, gamma, cos_gamma, sin_gamma, speed, target_x, target_y, radius, direction, u_min, u_max
        )
    los_cos, los_sin = los_unit(x, y, x_j, y_j)
    return follower_demand_unit(gamma, gamma_j, los_cos, los_sin, cos_gamma, sin_gamma, c1, c2)


def wind_controls(mode, target_gs, ground_speed, airspeed, u, cos_crab, sin_crab, va_min, va_max, lat_min, lat_max):
    """In wind: ``(airspeed rate m/s^2, lateral acceleration m/s^2 + left, airspeed-rate demand)``
    for the saturated course-rate command ``u`` (mission.guidance.wind.controls: ``mode`` 0
    ground-frame law with the ground-speed hold at ``target_gs``, 1 today's air-frame law)."""
    return controls(mode, target_gs, ground_speed, airspeed, u, cos_crab, sin_crab, va_min, va_max, lat_min, lat_max)


def wind_step(
    mode, target_gs, ground_speed, u, course_error, cos_chi, sin_chi, wind_x, wind_y, va_min, va_max, lat_min, lat_max
):
    """The engines' form of :func:`wind_controls`: ``(chi', V_g', V_a, lateral accel, airspeed-rate
    clip)`` on the ground state, with the course hold on ``course_error`` (the gusts' swing of the
    course, mission.guidance.wind.step_rates)."""
    return step_rates(mode, target_gs, ground_speed, u, course_error, cos_chi, sin_chi, wind_x, wind_y, va_min,
                      va_max, lat_min, lat_max)  # fmt: skip
