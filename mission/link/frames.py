"""Geodetic <-> local ENU about the scenario origin (pymap3d, WGS-84)."""

from dataclasses import dataclass
from functools import cached_property

import pymap3d


@dataclass(frozen=True)
class EnuFrame:
    """Local ENU frame tangent at ``(lat_deg, lon_deg, alt_m)``: x east, y north, z up (m)."""

    lat_deg: float
    lon_deg: float
    alt_m: float

    @classmethod
    def from_origin(cls, origin) -> "EnuFrame":
        """From a scenario ``Origin`` (``lat_deg``, ``lon_deg``, ``alt_m``)."""
        return cls(float(origin.lat_deg), float(origin.lon_deg), float(origin.alt_m))

    @cached_property
    def _origin_ecef(self) -> tuple:
        return pymap3d.geodetic2ecef(self.lat_deg, self.lon_deg, self.alt_m)

    def to_enu(self, lat_deg, lon_deg, alt_m):
        """Geodetic (deg, deg, m above the ellipsoid) -> ``(east_m, north_m, up_m)``. Broadcasts.

        ``pymap3d.geodetic2enu`` step by step with the origin's ECEF kept (the same operations,
        so the same numbers): it is called for every position sample the agent takes in."""
        x, y, z = pymap3d.geodetic2ecef(lat_deg, lon_deg, alt_m)
        x0, y0, z0 = self._origin_ecef
        return pymap3d.uvw2enu(x - x0, y - y0, z - z0, self.lat_deg, self.lon_deg)

    def to_geodetic(self, east_m, north_m, up_m):
        """Inverse of :meth:`to_enu`."""
        return pymap3d.enu2geodetic(east_m, north_m, up_m, self.lat_deg, self.lon_deg, self.alt_m)
