"""NAV_LAT/NAV_LONG from NAV_X/NAV_Y, as MOOS-IvP computes them (pure: no sockets, no bus).

MOOS-IvP builds with ``USE_UTM`` on (``ivp/src/CMakeLists.txt``), so pNodeReporter and
uSimMarineV22 turn local x/y into latitude/longitude with ``CMOOSGeodesy::UTM2LatLong``: x and
y are metres east and north of the datum (``LatOrigin``, ``LongOrigin``) *in the UTM grid of
the datum's zone* (WGS-84; the zone from the origin's longitude with the Norway and Svalbard
exceptions, ``+south`` below the equator), i.e. lat/lon = UTM⁻¹(E₀ + x, N₀ + y). The
projection itself is PROJ's, through pyproj, rather than written here.
"""

from __future__ import annotations

#: The datum when a mission gives none: MIT's sailing pavilion on the Charles River, the
#: origin of MOOS-IvP's own example missions (``LatOrigin = 42.358456``,
#: ``LongOrigin = -71.087589``).
DEFAULT_ORIGIN = (42.358456, -71.087589)


def utm_zone(lat: float, lon: float) -> int:
    """UTM zone number of a point, with CMOOSGeodesy::LLtoUTM's exceptions."""
    lon = (lon + 180.0) % 360.0 - 180.0
    zone = int((lon + 180.0) / 6.0) + 1
    if 56.0 <= lat < 64.0 and 3.0 <= lon < 12.0:
        zone = 32
    if 72.0 <= lat < 84.0:
        for lo, hi, z in ((0.0, 9.0, 31), (9.0, 21.0, 33), (21.0, 33.0, 35), (33.0, 42.0, 37)):
            if lo <= lon < hi:
                zone = z
    return zone


class Geodesy:
    """Local grid (m east/north of an origin) ↔ latitude/longitude (deg), UTM about the origin.

    Parameters
    ----------
    lat_origin, long_origin:
        The datum (deg, WGS-84).
    """

    def __init__(self, lat_origin: float, long_origin: float) -> None:
        from pyproj import Transformer

        self.origin = (lat_origin, long_origin)
        self.zone = utm_zone(lat_origin, long_origin)
        crs = f"+proj=utm +zone={self.zone} +ellps=WGS84" + (" +south" if lat_origin < 0 else "")
        self._to_utm = Transformer.from_crs("+proj=longlat +ellps=WGS84", crs, always_xy=True)
        self._to_ll = Transformer.from_crs(crs, "+proj=longlat +ellps=WGS84", always_xy=True)
        self.e0, self.n0 = self._to_utm.transform(long_origin, lat_origin)

    def to_lat_long(self, x: float, y: float) -> tuple[float, float]:
        """(lat, lon) in deg of the point ``x`` m east, ``y`` m north of the origin."""
        lon, lat = self._to_ll.transform(self.e0 + x, self.n0 + y)
        return lat, lon

    def to_local(self, lat: float, lon: float) -> tuple[float, float]:
        """(x, y) in m east/north of the origin of a point (deg)."""
        e, n = self._to_utm.transform(lon, lat)
        return e - self.e0, n - self.n0
