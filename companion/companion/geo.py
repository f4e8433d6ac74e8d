"""Local east/north frame around an origin (lat, lon), in metres.

An equirectangular projection on the WGS84 ellipsoid's local radii: over a
lake (hundreds of metres) its error is far below GNSS noise (< 1 mm at 1 km
for the scale; the frame is only used within a few km of its origin).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

WGS84_A = 6378137.0
WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True)
class LocalFrame:
    origin_lat: float
    origin_lon: float

    def __post_init__(self) -> None:
        if not (-90.0 < self.origin_lat < 90.0 and -180.0 <= self.origin_lon <= 180.0):
            raise ValueError(f"origin ({self.origin_lat}, {self.origin_lon}) is not a valid latitude/longitude")

    @property
    def _radii(self) -> tuple[float, float]:
        """Metres per radian north (meridian) and east (parallel) at the origin."""
        s = math.sin(math.radians(self.origin_lat))
        w = math.sqrt(1.0 - WGS84_E2 * s * s)
        north = WGS84_A * (1.0 - WGS84_E2) / w**3
        east = WGS84_A / w * math.cos(math.radians(self.origin_lat))
        return north, east

    def to_xy(self, lat, lon) -> tuple[np.ndarray, np.ndarray]:
        north, east = self._radii
        x = np.radians(np.asarray(lon, dtype=np.float64) - self.origin_lon) * east
        y = np.radians(np.asarray(lat, dtype=np.float64) - self.origin_lat) * north
        return x, y

    def to_latlon(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        north, east = self._radii
        lat = self.origin_lat + np.degrees(np.asarray(y, dtype=np.float64) / north)
        lon = self.origin_lon + np.degrees(np.asarray(x, dtype=np.float64) / east)
        return lat, lon
