"""WGS-84 geodetic <-> local ENU about a fixed origin, for one point at a time. Plain floats.

Every position sample crosses this seam: the mock vehicle reports its ENU state as latitude,
longitude and altitude (20 Hz), the fence and loiter navigation bring it back to ENU about home
(10-50 Hz), and the agent brings each GLOBAL_POSITION_INT back to the scenario's ENU frame.
pymap3d does the same sums for arrays of any shape, at ~130 us a call on one point (its
broadcasting), which was a seventh of a process serving ten mock vehicles. These are the
textbook formulas with the origin's trigonometry kept; the tests hold them to pymap3d (well
below a micrometre and a nano-degree within hundreds of km of the origin).
"""

import math
from dataclasses import dataclass, field

from vehicles.errors import VehicleConfigError

# WGS-84 (NIMA TR8350.2): semi-major axis and flattening; e^2 = f (2 - f).
A_M = 6378137.0
F = 1.0 / 298.257223563
E2 = F * (2.0 - F)
B_M = A_M * (1.0 - F)
_ITERATIONS = 8  # latitude fixed point: converges to rounding in 3-4 near the surface


def geodetic_to_ecef(lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
    """Earth-centred, Earth-fixed metres of a point ``alt_m`` above the ellipsoid."""
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    s, c = math.sin(lat), math.cos(lat)
    n = A_M / math.sqrt(1.0 - E2 * s * s)  # prime-vertical radius of curvature
    return (n + alt_m) * c * math.cos(lon), (n + alt_m) * c * math.sin(lon), (n * (1.0 - E2) + alt_m) * s


def ecef_to_geodetic(x: float, y: float, z: float) -> tuple[float, float, float]:
    """Inverse of :func:`geodetic_to_ecef`: ``(lat_deg, lon_deg, alt_m)``.

    Latitude by the fixed point ``tan(lat) = z / (p (1 - e^2 N / (N + h)))`` from Bowring's
    parametric start; the height by ``p cos(lat) + z sin(lat) - a^2 / N``, which stays exact at
    the poles (``p / cos(lat) - N`` does not)."""
    p = math.hypot(x, y)
    lon = math.atan2(y, x)
    if p == 0.0:  # on the axis
        return math.copysign(90.0, z), math.degrees(lon), abs(z) - B_M
    lat = math.atan2(z, p * (1.0 - E2))
    for _ in range(_ITERATIONS):
        s = math.sin(lat)
        n = A_M / math.sqrt(1.0 - E2 * s * s)
        h = p * math.cos(lat) + z * s - A_M * A_M / n
        new = math.atan2(z, p * (1.0 - E2 * n / (n + h)))
        if new == lat:
            break
        lat = new
    s, c = math.sin(lat), math.cos(lat)
    n = A_M / math.sqrt(1.0 - E2 * s * s)
    return math.degrees(lat), math.degrees(lon), p * c + z * s - A_M * A_M / n


@dataclass(frozen=True)
class LocalFrame:
    """ENU frame tangent at ``(lat_deg, lon_deg, alt_m)``: x east, y north, z up (m)."""

    lat_deg: float
    lon_deg: float
    alt_m: float
    _rot: tuple = field(init=False, repr=False, compare=False)
    _origin: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        for name in ("lat_deg", "lon_deg", "alt_m"):
            if not math.isfinite(getattr(self, name)):
                raise VehicleConfigError(f"local frame origin {name} must be finite, got {getattr(self, name)!r}")
        lat, lon = math.radians(self.lat_deg), math.radians(self.lon_deg)
        object.__setattr__(self, "_rot", (math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)))
        object.__setattr__(self, "_origin", geodetic_to_ecef(self.lat_deg, self.lon_deg, self.alt_m))

    def to_enu(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        """Geodetic (deg, deg, m above the ellipsoid) -> ``(east_m, north_m, up_m)``."""
        x, y, z = geodetic_to_ecef(lat_deg, lon_deg, alt_m)
        x0, y0, z0 = self._origin
        dx, dy, dz = x - x0, y - y0, z - z0
        sp, cp, sl, cl = self._rot
        t = cl * dx + sl * dy
        return -sl * dx + cl * dy, -sp * t + cp * dz, cp * t + sp * dz

    def to_geodetic(self, east_m: float, north_m: float, up_m: float) -> tuple[float, float, float]:
        """Inverse of :meth:`to_enu`: ``(lat_deg, lon_deg, alt_m)``."""
        sp, cp, sl, cl = self._rot
        t = cp * up_m - sp * north_m
        x0, y0, z0 = self._origin
        return ecef_to_geodetic(x0 + cl * t - sl * east_m, y0 + sl * t + cl * east_m, z0 + sp * up_m + cp * north_m)
