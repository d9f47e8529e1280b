"""`mission swarm`'s live status table: one table on stderr, redrawn in place."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING

from mission.errors import SwarmError
from mission.plan import Plan, VehiclePlan

if TYPE_CHECKING:
    from mission.swarm.run import Swarm


def status_table(plan: Plan) -> Callable[[Swarm, float], None]:
    """A status printer for :meth:`Swarm.run_for`: one table on stderr, redrawn in place."""
    tx, ty = plan.scenario.world.target_m
    omega = {v.id: _leader_rate(plan, v) for v in plan.vehicles if v.role == "leader"}
    drawn = [0]

    def show(swarm: Swarm, flown: float) -> None:
        observer = swarm.observer
        if observer is None:
            raise SwarmError("the status table needs a started swarm (its observer bus is not open)")
        lines = [
            f"t = {flown:7.1f} s (vehicle time)  swarm {swarm.swarm_name}",
            f"{'id':>3} {'role':8} {'out':>4} {'root':>4} {'dist m':>9} {'expect m':>9} {'rate':>8} {'sat':>4} {'pilot':>8}",
        ]
        for v in plan.vehicles:
            h = observer.latest(v.id)
            if h is None:
                lines.append(f"{v.id:>3} {v.role:8} {'(not heard)':>20}")
                continue
            m = h.msg
            spec = plan.scenario.vehicle(v.id)
            w = omega.get(m.root_leader) if m.root_leader is not None else None
            exp = "-" if w is None else f"{(v.orbit_radius if v.role == 'leader' else spec.speed_mps / abs(w)):9.1f}"
            lo, hi = spec.turn_rate_limits
            sat = "yes" if (m.turn_rate_radps <= 0.99 * lo or m.turn_rate_radps >= 0.99 * hi) else ""
            lines.append(
                f"{v.id:>3} {v.role:8} {m.out_neighbour or '-':>4} {m.root_leader or '-':>4} "
                f"{math.hypot(m.x_m - tx, m.y_m - ty):9.1f} {exp:>9} {m.turn_rate_radps:8.3f} {sat:>4} "
                f"{'OVERRIDE' if m.pilot_override else '':>8}"
            )
        out = (f"\x1b[{drawn[0]}F" if drawn[0] else "") + "\n".join(line + "\x1b[K" for line in lines) + "\n"
        sys.stderr.write(out)
        sys.stderr.flush()
        drawn[0] = len(lines)

    return show


def _leader_rate(plan: Plan, v: VehiclePlan) -> float:
    """A leader's orbit rate ``s*v/R`` (rad/s, + left): build_plan gives every leader both."""
    if v.orbit_radius is None or v.orbit_direction is None:
        raise SwarmError(f"aircraft {v.id}: a leader's plan without an orbit radius or direction")
    return v.orbit_direction * plan.scenario.vehicle(v.id).speed_mps / v.orbit_radius
