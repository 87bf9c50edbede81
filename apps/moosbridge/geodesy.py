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


class LatLongFeed:
    """NAV_X/NAV_Y in, (lat, lon, t) out, on a thread of its own.

    PROJ is called from this one Python thread only: a pyproj ``Transformer`` used from Zenoh's
    callback threads (where NAV_X/NAV_Y arrive, several at once) crashed the process. The
    newest pair waits in a one-slot mailbox, so a slow projection never queues positions.

    Parameters
    ----------
    lat_origin, long_origin:
        The datum (deg).
    post:
        Called on the feed's thread with (lat deg, lon deg, time of the pair's later value).
    """

    def __init__(self, lat_origin: float, long_origin: float, post) -> None:
        import threading

        self._post = post
        self._lock = threading.Lock()
        self._xy: dict[str, float] = {}
        self._pair: tuple[float, float, float] | None = None
        self._ready = threading.Event()
        self._closed = False
        self.geodesy = Geodesy(lat_origin, long_origin)  # checks the origin here, at start
        self._thread = threading.Thread(target=self._run, args=(lat_origin, long_origin),
                                        name="lat-long", daemon=True)
        self._thread.start()

    def put(self, name: str, value: float, t: float) -> None:
        """A NAV_X or NAV_Y value; once both have come since the last pair, it is projected."""
        with self._lock:
            self._xy[name] = value
            if len(self._xy) < 2:
                return
            self._pair = (self._xy.pop("NAV_X"), self._xy.pop("NAV_Y"), t)
        self._ready.set()

    def _run(self, lat0: float, lon0: float) -> None:
        geo = Geodesy(lat0, lon0)  # its own Transformer, made and used on this thread
        while not self._closed:
            self._ready.wait()
            self._ready.clear()
            with self._lock:
                pair, self._pair = self._pair, None
            if pair is not None and not self._closed:
                lat, lon = geo.to_lat_long(pair[0], pair[1])
                self._post(lat, lon, pair[2])

    def close(self) -> None:
        """Stop the thread (it ends at its next wake-up)."""
        self._closed = True
        self._ready.set()
