"""The edge certificate with the aircraft in it: decay, damping and margins of one follower edge
under its own gains (docs/guides/guidance.md#per-follower-gains). Pure: no I/O.

An edge is certified when, with the follower's roll lag in the model,

- its equilibrium is stable (``decay > 0``) and not lightly damped (``damping >= MIN_DAMPING``):
  a ringing edge passes every disturbance down the chain;
- the linearised demand stays inside the follower's limits in steady state with room for a
  disturbance: at the orbit rate ``omega`` the headroom to the nearer limit must cover a heading
  or bearing error of ``DISTURBANCE_RAD`` (``demand_slope * DISTURBANCE_RAD``) plus the lap forcing;
- in wind under the air-frame law, the response to the lap forcing at the design wind (the
  neighbour's rate swing, passed on with ``forcing_gain``) also fits in that headroom;
- the law's slope ``C1 + C2 |cos e2|`` is at most ``MAX_DEMAND_SLOPE``: the timing margin. The
  agent steers on a state sampled a moment ago, and on a loaded host that moment changes from
  tick to tick; the follower turns ``|omega| * age`` meanwhile, so a change of the state's age by
  ``AGE_JITTER_S`` moves the demand by ``slope * |omega| * AGE_JITTER_S``, which should stay
  inside ``TIMING_SHARE`` of the 1% band the summary judges the turn rate on. In the swarm the
  commanded rate's ripple grows with the slope (follower 4 of the built-in at C2 = 1.22, slope
  1.24 1/s, rippled 3-5 times as much as its neighbours at slopes 0.16-0.3); the noise-free batch
  kernel alone would rank such a steep pair a second or two faster (docs/benchmarks.md, issue 26).
"""

import math
from dataclasses import dataclass

import numpy as np

from mission.guidance.edge_model import edge_batch
from mission.plan.gains import Edge
from mission.plan.roll_lag import roll_lag_s

DISTURBANCE_RAD = 0.1  # ~6 degrees of heading or bearing error absorbed without clipping
MIN_DAMPING = 0.2  # below this an edge rings for many orbits after each disturbance
SETTLE_DECADES = math.log(100.0)  # 1% of the initial error: the summary's convergence band
BAND = 0.01  # the summary's convergence band on the turn rate (docs/reference/summary.md#convergence)
# The change of the state's age (s, vehicle time) the law must absorb: 2 ms of wall time at the
# swarm's time scale 5 (late ticks on a loaded host move the own state's age by 0.02-0.19 s).
AGE_JITTER_S = 0.01
TIMING_SHARE = 0.5  # of the band, for the timing; the rest for the measurement's own ripple
MAX_DEMAND_SLOPE = TIMING_SHARE * BAND / AGE_JITTER_S  # 1/s (0.5): rad/s of demand per rad


@dataclass(frozen=True)
class EdgeContext:
    """What the certificate needs besides the gains: the edge, the aircraft and the wind."""

    edge: Edge
    tau_s: float  # the follower's roll lag (mission.plan.roll_lag)
    u_min: float  # the follower's turn-rate limits, rad/s
    u_max: float
    forcing: float = 0.0  # amplitude of the neighbour's rate swing at the lap frequency, rad/s

    @property
    def headroom(self) -> float:
        """rad/s between the orbit rate and the nearer limit (<= 0: Theorem 3 fails)."""
        w = self.edge.omega
        return min(self.u_max - w, w - self.u_min)


@dataclass(frozen=True)
class EdgeCertificate:
    follower: int
    neighbour: int
    c1: float
    c2: float
    tau_s: float
    decay: float  # 1/s, -max Re(lambda) with the lag (-inf: no equilibrium)
    damping: float  # of the slowest oscillatory mode (1: none oscillates)
    frequency: float  # rad/s
    headroom: float  # rad/s
    disturbance_demand: float  # rad/s the law asks for DISTURBANCE_RAD of error
    forcing_demand: float  # rad/s of the lap forcing passed on (0 without air-frame wind)
    forcing_gain: float

    @property
    def margin(self) -> float:
        """Saturation margin, rad/s: headroom left after a disturbance and the lap forcing."""
        return self.headroom - self.disturbance_demand - self.forcing_demand

    @property
    def demand_slope(self) -> float:
        """rad/s of demand per rad of heading or bearing error at the equilibrium."""
        return self.disturbance_demand / DISTURBANCE_RAD

    @property
    def timing_margin(self) -> float:
        """1/s of law slope left under ``MAX_DEMAND_SLOPE`` (< 0: state-age jitter leaves the band)."""
        return MAX_DEMAND_SLOPE - self.demand_slope if math.isfinite(self.disturbance_demand) else -math.inf

    @property
    def certified(self) -> bool:
        return self.decay > 0 and self.damping >= MIN_DAMPING and self.margin >= 0 and self.timing_margin >= 0

    @property
    def settle_s(self) -> float:
        """Time for this edge's slowest mode to shrink to 1% (inf if not stable)."""
        return SETTLE_DECADES / self.decay if self.decay > 0 else math.inf

    def failures(self) -> list[str]:
        out = []
        if not math.isfinite(self.decay):
            out.append("no equilibrium: the follower cannot lock on")
        elif self.decay <= 0:
            out.append("unstable with the roll lag: it will oscillate, not converge")
        if math.isfinite(self.decay) and self.damping < MIN_DAMPING:
            out.append(f"damping {self.damping:.2f} < {MIN_DAMPING}: it rings after every disturbance")
        if self.margin < 0:
            out.append(
                f"saturation margin {self.margin:+.3f} rad/s: {DISTURBANCE_RAD:g} rad of error"
                + (" plus the lap forcing" if self.forcing_demand > 0 else "")
                + " asks more than the limits leave"
            )
        if math.isfinite(self.decay) and self.timing_margin < 0:
            out.append(
                f"law slope {self.demand_slope:.2f} 1/s > {MAX_DEMAND_SLOPE:g}: "
                f"{AGE_JITTER_S:g} s of state-age jitter moves the turn rate out of the {BAND:.0%} band"
            )
        return out


def certify_grid(ctx: EdgeContext, c1, c2, grid: int | None = None):
    """(EdgeBatch, margin, certified) for arrays of gains: the designer's vectorised form."""
    e = ctx.edge
    kw = {} if grid is None else {"grid": grid}
    b = edge_batch(e.speed_follower, e.speed_neighbour, e.omega, c1, c2, ctx.tau_s, **kw)
    margin = ctx.headroom - b.demand_slope * DISTURBANCE_RAD - b.forcing_gain * ctx.forcing
    ok = (b.decay > 0) & (b.damping >= MIN_DAMPING) & (margin >= 0) & (b.demand_slope <= MAX_DEMAND_SLOPE)
    return b, margin, ok


def certify_edge(ctx: EdgeContext, c1: float, c2: float) -> EdgeCertificate:
    b, _, _ = certify_grid(ctx, [c1], [c2])
    fg = float(b.forcing_gain[0])
    return EdgeCertificate(
        ctx.edge.follower,
        ctx.edge.neighbour,
        float(c1),
        float(c2),
        ctx.tau_s,
        float(b.decay[0]),
        float(b.damping[0]) if np.isfinite(b.decay[0]) else math.nan,
        float(b.frequency[0]),
        ctx.headroom,
        float(b.demand_slope[0]) * DISTURBANCE_RAD if np.isfinite(b.decay[0]) else math.nan,
        fg * ctx.forcing if np.isfinite(fg) else (math.inf if ctx.forcing > 0 else 0.0),
        fg,
    )


def lap_forcing(plan, root_id: int) -> float:
    """Amplitude (rad/s) of the root leader's air-frame rate swing at the design wind: holding a
    ground circle, its heading rate spans (V -+ w)^2 / (V R), so +-2 (w/V) |omega|. Zero in
    still air and under the ground-frame law (the edge model is then exact in the ground frame)."""
    sc = plan.scenario
    if sc.wind is None or sc.guidance.wind_mode != "air":
        return 0.0
    return 2.0 * sc.wind.design_speed_mps / plan.vehicle(root_id).orbit_radius


def edge_context(plan, edge: Edge, backend: str, forcing: float = 0.0) -> EdgeContext:
    spec = plan.scenario.vehicle(edge.follower)
    tau = roll_lag_s(spec, backend, plan.scenario.guidance.rate_hz)
    u_min, u_max = spec.turn_rate_limits
    return EdgeContext(edge, tau, u_min, u_max, forcing)


def plan_certificates(plan, backend: str) -> list[EdgeCertificate]:
    """Every follower edge of ``plan`` under its own gains, upstream first so that each edge's
    lap forcing is what its neighbour passes on."""
    edges = sorted(plan.edges(), key=lambda e: plan.vehicle(e.follower).hops or 0)
    passed: dict[int, float] = {}  # vehicle id -> amplitude of its rate swing, rad/s
    out = []
    for e in edges:
        nb = plan.vehicle(e.neighbour)
        upstream = passed.get(e.neighbour, lap_forcing(plan, nb.id) if nb.role == "leader" else 0.0)
        cert = certify_edge(edge_context(plan, e, backend, upstream), *plan.gains_of(e.follower))
        passed[e.follower] = cert.forcing_demand if math.isfinite(cert.forcing_demand) else math.inf
        out.append(cert)
    return out
