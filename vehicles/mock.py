"""The loopback mock vehicle: :mod:`vehicles.kinematics` behind the ``PhysicsBackend`` seam.

Integrates in a local ENU frame tangent at the start point and reports geodetic positions
through :mod:`vehicles.geodesy`. Inner loops are ideal: the bank follows its command at the roll-rate limit,
airspeed and altitude slew to theirs.
"""

import math

import numpy as np

from vehicles import kinematics as kin
from vehicles.backend import BackendState, InitialState
from vehicles.errors import VehicleConfigError
from vehicles.geodesy import LocalFrame
from vehicles.limits import wrap, wrap_scalar
from vehicles.registry import MOCK_ROLL_RATE_DPS as DEFAULT_ROLL_RATE_DPS
from vehicles.turbulence import GUST_DT_S, DrydenGust


class MockBackend:
    """Kinematic fixed-wing (Dubins + roll rate + wind). Implements ``PhysicsBackend``."""

    def __init__(self, initial: InitialState, *, roll_rate_dps: float = DEFAULT_ROLL_RATE_DPS):
        if not initial.airspeed_mps > 0:
            raise VehicleConfigError(f"airspeed_mps must be > 0, got {initial.airspeed_mps!r}")
        self._initial = initial
        self._frame = LocalFrame(initial.lat_deg, initial.lon_deg, initial.alt_m)
        self._physical = (initial.bank_left_limit_rad, initial.bank_right_limit_rad)
        self._limits = kin.AirframeLimits(
            bank_left_rad=initial.bank_left_limit_rad,
            bank_right_rad=initial.bank_right_limit_rad,
            roll_rate_radps=math.radians(roll_rate_dps),
        )
        wind_n, wind_e = initial.wind_ne_mps
        self._steady_en = (float(wind_e), float(wind_n))
        self._wind_en = self._steady_en  # steady + gust, as of the latest step
        self._gust = None  # the scenario's Dryden turbulence: the batch simulator's model and seed
        if initial.turbulence != "none":
            height = initial.alt_m - initial.origin_alt_m
            self._gust = DrydenGust(
                initial.turbulence, height, initial.airspeed_mps, initial.turbulence_seed, initial.vehicle_id
            )
        self._gust_uv = (0.0, 0.0) if self._gust is None else self._gust.step()
        self._gust_clock = 0.0
        self._x = np.array([0.0, 0.0, 0.0, wrap(initial.yaw_rad), 0.0, initial.airspeed_mps])
        self._time_s = 0.0
        self._bank_cmd = 0.0
        self._yaw_rate_cmd: float | None = None  # set: hold this turn rate instead of a bank
        self._airspeed_cmd = initial.airspeed_mps
        self._up_cmd = 0.0  # metres above the start altitude
        self._prev_psi = self._x[kin.PSI]
        self._prev_phi = 0.0
        self._prev_up = 0.0
        self._rates = (0.0, 0.0)  # (phi_dot, psi_dot) over the last step
        self._climb = 0.0
        self._cached: BackendState | None = None

    # --- PhysicsBackend -------------------------------------------------------------------
    def step(self, dt_s: float) -> None:
        bank_cmd = self._bank_cmd
        if self._yaw_rate_cmd is not None:
            bank_cmd = float(kin.bank_for_yaw_rate(self._yaw_rate_cmd, self._x[kin.V]))
        previous = self._x
        self._wind_en = self._wind_now(dt_s)
        self._x = kin.step(previous, bank_cmd, self._airspeed_cmd, self._up_cmd, dt_s, self._limits, self._wind_en)
        self._rates = (
            (self._x[kin.PHI] - previous[kin.PHI]) / dt_s,
            wrap_scalar(float(self._x[kin.PSI] - previous[kin.PSI])) / dt_s,
        )
        self._climb = (self._x[kin.U] - previous[kin.U]) / dt_s
        self._time_s += dt_s
        self._cached = None

    def state(self) -> BackendState:
        if self._cached is None:
            self._cached = self._make_state()
        return self._cached

    def command_bank(self, roll_rad: float) -> None:
        self._yaw_rate_cmd = None
        self._bank_cmd = float(kin.clip_bank(roll_rad, self._limits))

    def command_turn_rate(self, yaw_rate_radps: float) -> None:
        self._yaw_rate_cmd = float(yaw_rate_radps)

    def command_airspeed(self, airspeed_mps: float) -> None:
        if not airspeed_mps > 0:
            raise VehicleConfigError(f"airspeed must be > 0, got {airspeed_mps!r}")
        self._airspeed_cmd = float(airspeed_mps)

    def command_altitude(self, alt_m: float) -> None:
        self._up_cmd = float(alt_m) - self._initial.alt_m

    def physical_bank_limits(self) -> tuple[float, float]:
        return self._physical

    def set_bank_limits(self, left_rad: float, right_rad: float) -> None:
        self._limits = kin.AirframeLimits(left_rad, right_rad, self._limits.roll_rate_radps)
        self._bank_cmd = float(kin.clip_bank(self._bank_cmd, self._limits))

    # --- helpers --------------------------------------------------------------------------
    def _wind_now(self, dt_s: float) -> tuple[float, float]:
        """Steady wind plus the gust (updated every GUST_DT_S), the gust along / left of the air
        heading as the Dryden model defines it."""
        if self._gust is None:
            return self._steady_en
        self._gust_clock += dt_s
        while self._gust_clock >= GUST_DT_S:
            self._gust_clock -= GUST_DT_S
            self._gust_uv = self._gust.step()
        ug, vg = self._gust_uv
        psi = float(self._x[kin.PSI])
        s, c = math.sin(psi), math.cos(psi)  # heading (east, north) = (sin psi, cos psi)
        return (self._steady_en[0] + ug * s - vg * c, self._steady_en[1] + ug * c + vg * s)

    @property
    def limits(self) -> kin.AirframeLimits:
        return self._limits

    def _make_state(self) -> BackendState:
        x = self._x
        lat, lon, alt = self._frame.to_geodetic(float(x[kin.E]), float(x[kin.N]), float(x[kin.U]))
        ve, vn = kin.ground_velocity_enu(x, self._wind_en)
        phi = float(x[kin.PHI])
        airspeed = float(x[kin.V])
        climb = float(self._climb)
        pitch = math.asin(max(-0.5, min(0.5, climb / airspeed)))
        phi_dot, psi_dot = self._rates
        # Body rates of a coordinated turn: psi_dot = (q sin(phi) + r cos(phi)) / cos(theta).
        q_body = psi_dot * math.sin(phi) * math.cos(pitch)
        r_body = psi_dot * math.cos(phi) * math.cos(pitch)
        return BackendState(
            time_s=self._time_s,
            lat_deg=float(lat),
            lon_deg=float(lon),
            alt_m=float(alt),
            roll_rad=phi,
            pitch_rad=pitch,
            yaw_rad=float(x[kin.PSI]),
            rollspeed_radps=float(phi_dot),
            pitchspeed_radps=float(q_body),
            yawspeed_radps=float(r_body),
            airspeed_mps=airspeed,
            groundspeed_mps=float(math.hypot(ve, vn)),
            vn_mps=float(vn),
            ve_mps=float(ve),
            vd_mps=-climb,
            climb_mps=climb,
            throttle_pct=50.0 + 10.0 * (self._airspeed_cmd - airspeed) + 5.0 * climb,
        )
