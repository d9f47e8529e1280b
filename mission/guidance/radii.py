"""Proposition 1: orbit radii for leaders that are not assigned one.

R_i = r_i(0)/beta + alpha*i   if r_i(0) >= r_out(0)   (i is the leader's id)
R_i = r_i(0)/beta             if r_i(0) <  r_out(0) or it senses no other leader
where out is the leader's nearest sensed other leader (Definition 2 applied among leaders).
"""

import numpy as np


def proposition1_radius(vehicle_id, r0, r0_out_leader, beta, alpha):
    """Radius (m) for one leader; ``r0_out_leader`` is None/nan when it senses no other leader."""
    if r0_out_leader is None or not np.isfinite(r0_out_leader) or r0 < r0_out_leader:
        return r0 / beta
    return r0 / beta + alpha * vehicle_id
