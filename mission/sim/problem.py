"""Flatten one or many planned scenarios into per-vehicle arrays for the integrators.

Vehicles of all scenarios are concatenated; neighbour indices point into the flat arrays, so
scenarios never interact and one kernel serves N = 5 and N = 5 x 1000 alike.
"""

from dataclasses import dataclass

import numpy as np

from mission.guidance.leader import PHASE_JOIN
from mission.guidance.wind import MODE_AIR, MODE_GROUND
from mission.plan import Plan
from vehicles.limits import G_MPS2
from vehicles.turbulence import GUST_DT_S, dryden_parameters, gust_coefficients

TURBULENCE_BAND = {"none": 0.01, "light": 0.05, "moderate": 0.10, "severe": 0.15}  # docs/guides/wind.md


@dataclass(frozen=True)
class WindArrays:
    """Per-vehicle wind inputs (N,) of a batch in which some scenario has ``[wind]``."""

    wind_x: np.ndarray  # steady wind, m/s east
    wind_y: np.ndarray  # m/s north
    mode: np.ndarray  # MODE_GROUND | MODE_AIR
    va_min: np.ndarray  # airspeed range of the ground-speed hold, m/s
    va_max: np.ndarray
    lat_min: np.ndarray  # lateral-acceleration limits from the bank limits, m/s^2 (+ left)
    lat_max: np.ndarray
    gust: np.ndarray  # (N, 12) Dryden coefficients (vehicles.turbulence.gust_coefficients)
    seed: np.ndarray  # (N,) scenario turbulence seed
    band: np.ndarray  # convergence band for the scenario's turbulence level
    gust_dt_s: float

    @property
    def turbulent(self) -> bool:
        return bool(np.any(self.gust[:, 11] > 0.0))


@dataclass(frozen=True)
class BatchProblem:
    x0: np.ndarray  # (N,) m, ENU
    y0: np.ndarray
    gamma0: np.ndarray  # rad
    speed: np.ndarray  # m/s
    u_min: np.ndarray  # rad/s
    u_max: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    neighbour: np.ndarray  # (N,) int64 flat index; leaders point at themselves (unused)
    is_leader: np.ndarray  # (N,) bool
    target_x: np.ndarray
    target_y: np.ndarray
    orbit_radius: np.ndarray  # leaders' R; 1.0 for followers (unused)
    orbit_direction: np.ndarray  # leaders' +1/-1; 1.0 for followers (unused)
    radius_expected: np.ndarray  # for convergence bookkeeping
    rate_expected: np.ndarray
    scenario_index: np.ndarray  # (N,) which input plan each vehicle came from
    ids: np.ndarray  # (N,) vehicle ids
    wind: WindArrays | None = None  # None: still air everywhere (today's engines, bit for bit)

    @property
    def n(self) -> int:
        return int(self.x0.shape[0])

    def initial_phase(self) -> np.ndarray:
        return np.full(self.n, PHASE_JOIN)

    def fresh_state(self):
        """Mutable integration state both engines start from: x, y, gamma, leader phase, the
        last time out of the 1% band (-1: never) and the saturated time."""
        return (
            self.x0.copy(),
            self.y0.copy(),
            self.gamma0.copy(),
            self.initial_phase(),
            np.full(self.n, -1.0),
            np.zeros(self.n),
        )


def problem_from_plans(plans: list[Plan]) -> BatchProblem:
    cols: dict[str, list] = {k: [] for k in BatchProblem.__dataclass_fields__}
    offset = 0
    for s_idx, plan in enumerate(plans):
        sc = plan.scenario
        index = {v.id: k for k, v in enumerate(sc.vehicles)}
        for k, (spec, vp) in enumerate(zip(sc.vehicles, plan.vehicles)):
            cols["x0"].append(spec.position_m[0])
            cols["y0"].append(spec.position_m[1])
            cols["gamma0"].append(spec.gamma_rad)
            cols["speed"].append(spec.speed_mps)
            cols["u_min"].append(spec.turn_rate_limits[0])
            cols["u_max"].append(spec.turn_rate_limits[1])
            c1, c2 = plan.gains_of(spec.id)
            cols["c1"].append(c1)
            cols["c2"].append(c2)
            nb = vp.out_neighbour
            cols["neighbour"].append(offset + (index[nb] if nb is not None else k))
            cols["is_leader"].append(spec.is_leader)
            cols["target_x"].append(sc.world.target_m[0])
            cols["target_y"].append(sc.world.target_m[1])
            cols["orbit_radius"].append(vp.orbit_radius if spec.is_leader else 1.0)
            cols["orbit_direction"].append(float(vp.orbit_direction) if spec.is_leader else 1.0)
            cols["radius_expected"].append(np.nan if vp.radius_expected is None else vp.radius_expected)
            cols["rate_expected"].append(np.nan if vp.omega_root is None else vp.omega_root)
            cols["scenario_index"].append(s_idx)
            cols["ids"].append(spec.id)
        offset += len(sc.vehicles)
    ints = {"neighbour", "scenario_index", "ids"}
    del cols["wind"]
    arrays = {
        k: np.asarray(v, dtype=np.int64 if k in ints else (bool if k == "is_leader" else np.float64))
        for k, v in cols.items()
    }
    return BatchProblem(**arrays, wind=wind_arrays(plans) if any(p.scenario.wind for p in plans) else None)


def wind_arrays(plans: list[Plan], gust_dt_s: float = GUST_DT_S) -> WindArrays:
    """The wind columns for ``plans`` (a plan without ``[wind]`` flies in still air)."""
    rows = []
    for plan in plans:
        sc = plan.scenario
        w = sc.wind
        wx, wy = w.velocity_enu if w else (0.0, 0.0)
        mode = MODE_AIR if sc.guidance.wind_mode == "air" else MODE_GROUND
        level = w.turbulence if w else "none"
        for spec in sc.vehicles:
            left, right = spec.bank_limits_deg
            sigma, scale = dryden_parameters(level, spec.altitude_m)
            rows.append(
                (
                    (wx, wy, mode, *spec.airspeed_bounds),
                    (-G_MPS2 * np.tan(np.radians(right)), G_MPS2 * np.tan(np.radians(left))),
                    gust_coefficients(sigma, scale, spec.speed_mps, gust_dt_s),
                    (w.seed if w else 0, TURBULENCE_BAND[level]),
                )
            )
    base = np.array([r[0] for r in rows], dtype=np.float64).reshape(-1, 5)
    lat = np.array([r[1] for r in rows], dtype=np.float64).reshape(-1, 2)
    return WindArrays(
        *base.T,
        lat[:, 0],
        lat[:, 1],
        np.array([r[2] for r in rows], dtype=np.float64).reshape(-1, 12),
        np.array([r[3][0] for r in rows], dtype=np.int64),
        np.array([r[3][1] for r in rows], dtype=np.float64),
        float(gust_dt_s),
    )
