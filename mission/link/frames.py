"""Geodetic <-> local ENU about the scenario origin (WGS-84, :mod:`vehicles.geodesy`)."""

from dataclasses import dataclass
from functools import cached_property

from vehicles.geodesy import LocalFrame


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
    def _frame(self) -> LocalFrame:
        return LocalFrame(self.lat_deg, self.lon_deg, self.alt_m)

    def to_enu(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        """Geodetic (deg, deg, m above the ellipsoid) -> ``(east_m, north_m, up_m)``: every
        position sample the agent takes in goes through this."""
        return self._frame.to_enu(float(lat_deg), float(lon_deg), float(alt_m))

    def to_geodetic(self, east_m: float, north_m: float, up_m: float) -> tuple[float, float, float]:
        """Inverse of :meth:`to_enu`."""
        return self._frame.to_geodetic(float(east_m), float(north_m), float(up_m))
