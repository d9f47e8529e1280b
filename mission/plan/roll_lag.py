"""The follower's roll response as one first-order time constant, from the airframe that flies it.

The edge certificate (:mod:`mission.guidance.edge_model`) models the turn rate flown as lagging
the demand by ``tau``. A roll-rate-limited bank is not linear, so ``tau`` is taken as the time the
aircraft needs to roll through its whole bank range, which a first-order lag of that constant
covers to 63%: conservative for the small corrections near the orbit, right for the large ones.
Plus half a control period: the agent samples and holds its demand at ``rate_hz``.

- ``mock`` (vehicles/): the bank slews at ``MOCK_ROLL_RATE_DPS`` toward the command;
- ``jsbsim`` (sim_bridge/): the bank setpoint slews at the lateral loop's ``roll_rate_radps``
  (half that toward a damaged side), then the bank loop closes at ``kp_bank`` (1/s).
"""

import math

from mission.scenario.model import VehicleSpec
from vehicles.registry import MOCK_ROLL_RATE_DPS

BACKENDS = ("mock", "jsbsim")


def roll_lag_s(spec: VehicleSpec, backend: str, rate_hz: float) -> float:
    """Time constant (s) of ``spec``'s turn-rate response on ``backend`` ("mock" | "jsbsim")."""
    bank = math.radians(max(spec.bank_limits_deg))
    hold = 0.5 / rate_hz
    if backend == "mock":
        return bank / math.radians(MOCK_ROLL_RATE_DPS) + hold
    if backend == "jsbsim":
        from sim_bridge.lateral import LateralGains  # numbers only: no JSBSim model is loaded

        g = LateralGains()
        left, right = spec.bank_limits_deg
        damaged = abs(left - right) > 1.0  # the loop slews slower toward the weaker side
        slew = g.roll_rate_radps * (g.damaged_roll_rate_factor if damaged else 1.0)
        return bank / slew + 1.0 / g.kp_bank + hold
    raise ValueError(f"unknown backend {backend!r} (known: {', '.join(BACKENDS)})")
