"""MOOS bridge app: relays chosen variables between this community and a MOOSDB.

``to_moos`` routes take variables from the bus and post them to the MOOSDB, ``from_moos``
routes register at the MOOSDB and post what comes to the bus (routes and renaming:
:mod:`apps.moosbridge.routes`). On the way each value keeps its type (double, string,
binary) and its time (MOOS time ↔ community time, both warps respected); the bridge is the
poster on the other side and the original source rides along as aux (``src`` or
``src:aux``), so uXMS, pLogger, ``auv scope`` and the logger all show where a value came from.

No echo: the MOOSDB hands a client its own posts back when it registered for them, and a
member of the community hears its own posts too; the bridge drops both by their source,
so a variable routed both ways is never bounced back to the side it came from.

The link: the MOOS client (:class:`bus.moos.client.MoosClient`) reconnects when the MOOSDB
restarts; on each new connection the bridge posts the newest value of every variable it
relays to MOOS, so a restarted MOOSDB has them again. The link's state, the DB's community,
warp and skew, and every count (relayed, dropped by reason) are in APPCAST; a down link is a
run warning.

Relaying happens as messages arrive (on the MOOS client's thread and on the bus's thread),
not at the app's tick: a bridge that waited for ``iterate`` would add up to a tick of delay
to every message. Posts to MOOS go through the client's outbox (:mod:`bus.moos.outbox`), so a
MOOSDB that stops reading never stalls Zenoh's thread, where they arrive. ``iterate`` only
keeps the link warning. A MOOSDB has no lockstep clock, so the bridge refuses to run in one.

At the border: a route between two names of different units (``DESIRED_SPEED->DESIRED_THRUST``:
m/s to %) is refused at start, naming it (units from the apps' interfaces,
:func:`apps.moosbridge.routes.unit_conflicts`). One writer per actuator: a variable one of the
mission's own apps writes (``local_outputs``, filled in by the mission,
:mod:`apps.launch.crosscheck`) is not imported from MOOS unless ``moos_owns`` names it; one
line at start (or at the first such message of a wildcard route) and a count in APPCAST
(``refused_owned``). Positions: with ``NAV_X``/``NAV_Y`` relayed, the bridge also posts
``NAV_LAT``/``NAV_LONG`` to the MOOSDB, from the mission's datum (``lat_origin``,
``long_origin``) by MOOS-IvP's projection (:mod:`apps.moosbridge.geodesy`), for pNodeReporter
and pMarineViewer.
"""

from __future__ import annotations

import collections
import math
import sys
import threading
from dataclasses import dataclass, field

from apps.moosbridge.geodesy import DEFAULT_ORIGIN
from apps.moosbridge.routes import Route, Router, TimeMap, parse_route, unit_conflicts
from bus.app import App, BaseConfig, Interface, VarSpec
from bus.config import ConfigError
from bus.moos.client import MoosClient
from bus.wire import MAX_VALUE_BYTES, Message, WireError

LOCKSTEP_REFUSAL = ("a MOOSDB has no lockstep clock: run the bridge's community with the "
                    "real-time clock (auv launch --warp N, or clock: {mode: real})")


def parse_server(text: str) -> tuple[str, int]:
    """``HOST:PORT`` (or ``HOST``, port 9000) → (host, port); ValueError if malformed."""
    host, sep, port = text.strip().rpartition(":")
    if not sep:
        host, port = text.strip(), "9000"
    try:
        p = int(port)
    except ValueError:
        raise ValueError(f"server: {text!r} is not HOST:PORT (bad port {port!r})") from None
    if not host or not 0 < p < 65536:
        raise ValueError(f"server: {text!r} is not HOST:PORT (port 1-65535)")
    return host, p


@dataclass(frozen=True)
class MoosBridgeConfig(BaseConfig):
    """MOOS bridge settings."""

    server: str = field(default="127.0.0.1:9000", metadata={
        "help": "the MOOSDB, HOST:PORT"})
    moos_name: str = field(default="", metadata={
        "help": "client name at the MOOSDB (default: the app's name on the bus)"})
    to_moos: tuple[str, ...] = field(default=("NAV_*",), metadata={
        "help": "bus -> MOOSDB routes: PATTERN[->NAME]"})
    from_moos: tuple[str, ...] = field(
        default=("DESIRED_HEADING", "DESIRED_DEPTH", "DESIRED_THRUST"), metadata={
            "help": "MOOSDB -> bus routes: PATTERN[->NAME][@PERIOD_S]"})
    moos_warp: float = field(default=0.0, metadata={
        "range": (0.0, 1000.0), "help": "the MOOS community's time warp; 0 = read it off the "
                                        "MOOSDB's clock"})
    retry_s: float = field(default=0.5, metadata={"range": (0.05, 60.0), "units": "s",
                                                  "help": "wait before reconnecting"})
    link_timeout_s: float = field(default=5.0, metadata={
        "range": (0.5, 600.0), "units": "s", "help": "nothing from the MOOSDB this long: "
                                                     "reconnect"})
    repost_on_connect: bool = field(default=True, metadata={
        "help": "post the newest to_moos values again on every (re)connection"})
    app_tick: float = field(default=4.0, metadata={"range": (0.1, 100.0), "units": "Hz",
                                                   "help": "link checks (relaying is at once)"})
    moos_owns: tuple[str, ...] = field(default=(), metadata={
        "help": "bus variables the MOOS side writes although an app here declares them as "
                "output (e.g. DESIRED_THRUST from pMarinePIDV22)"})
    local_outputs: tuple[str, ...] = field(default=(), metadata={
        "help": "VAR=app+app: what the community's own apps write (set by the mission)"})
    lat_origin: float = field(default=DEFAULT_ORIGIN[0], metadata={
        "range": (-80.0, 84.0), "units": "deg", "help": "datum of NAV_X/NAV_Y (LatOrigin)"})
    long_origin: float = field(default=DEFAULT_ORIGIN[1], metadata={
        "range": (-180.0, 180.0), "units": "deg", "help": "datum of NAV_X/NAV_Y (LongOrigin)"})
    geodesy: bool = field(default=True, metadata={
        "help": "post NAV_LAT/NAV_LONG to MOOS with NAV_X/NAV_Y (MOOS-IvP's UTM projection)"})

    def __post_init__(self) -> None:
        parse_server(self.server)
        if self.moos_name and any(c.isspace() for c in self.moos_name):
            raise ValueError(f"moos_name: {self.moos_name!r} has spaces")
        for side in ("to_moos", "from_moos"):
            for text in getattr(self, side):
                parse_route(text, side)

    def owners(self) -> dict[str, str]:
        """Variable → the apps here that write it (``local_outputs``), minus ``moos_owns``."""
        out = {}
        for text in self.local_outputs:
            var, _, apps = text.partition("=")
            if var.strip() not in self.moos_owns:
                out[var.strip()] = apps.replace("+", ", ")
        return out

    def routes(self, side: str) -> tuple[Route, ...]:
        """The parsed routes of ``to_moos`` or ``from_moos``."""
        return tuple(parse_route(t, side) for t in getattr(self, side))


class MoosBridgeApp(App):
    """Relays variables between the community and a MOOSDB."""

    NAME = "moosbridge"
    DESCRIPTION = ("MOOS bridge: chosen variables both ways between the community and a "
                   "MOOSDB (pure Python MOOS client)")
    Config = MoosBridgeConfig
    #: Clocks the app runs with (the launcher refuses a lockstep mission with it).
    CLOCKS = ("real",)
    INTERFACE = Interface(
        subscribes=(VarSpec("*", "any", "", None,
                            "variables matching to_moos: posted to the MOOSDB (type and time "
                            "kept, source as aux)"),),
        publishes=(
            VarSpec("*", "any", "", None, "variables matching from_moos, from the MOOSDB "
                                          "(type and time kept, MOOS source as aux)"),
            VarSpec("APPCAST", "string", "", "{...}", "status report, with the MOOS link"),
        ),
    )

    @classmethod
    def check_config(cls, config) -> None:
        """Refuse routes that join names of different units (named, one per line)."""
        from apps.launch.crosscheck import variable_units
        from apps.launch.mission import APP_KINDS, app_class

        units = variable_units(app_class(k) for k in APP_KINDS)
        bad = [f"{side}: {p}" for side in ("to_moos", "from_moos")
               for p in unit_conflicts(config.routes(side), units)]
        if bad:
            raise ValueError("; ".join(bad))

    def on_start_up(self) -> None:
        if self.community.frame_mode:
            raise ConfigError(f"{self.name}: {LOCKSTEP_REFUSAL}")
        c = self.config
        self.moos_name = c.moos_name or self.name
        self.to_routes = Router(c.routes("to_moos"))
        self.from_routes = Router(c.routes("from_moos"))
        self.counts: collections.Counter[str] = collections.Counter()
        self.link = {"up": False, "text": "connecting"}
        self._post_lock = threading.Lock()
        #: to_moos: MOOS name -> the newest (value, community time, aux) relayed
        self.newest: dict[str, tuple[float | str | bytes, float, str]] = {}
        self.owners = c.owners()
        self.refused_owned: collections.Counter[str] = collections.Counter()
        for r in self.from_routes.routes:
            name = r.target or r.pattern
            if not r.wildcard and name in self.owners:
                self._say_refused(r.text, name)
        self.lat_long = None
        if c.geodesy and {"NAV_X", "NAV_Y"} <= {self.to_routes.target(n) for n in
                                                 ("NAV_X", "NAV_Y")}:
            from apps.moosbridge.geodesy import LatLongFeed

            self.lat_long = LatLongFeed(c.lat_origin, c.long_origin, self._post_lat_long)
        host, port = parse_server(c.server)
        self.moos = MoosClient(host, port, self.moos_name, on_mail=self.from_moos,
                               on_connect=self._on_connect, on_link=self._on_link,
                               warp=c.moos_warp, retry_s=c.retry_s,
                               link_timeout_s=c.link_timeout_s, outbox=True)
        for r in self.from_routes.routes:
            if r.wildcard:
                self.moos.register_pattern(r.pattern, "*", r.period_s)
            else:
                self.moos.register(r.pattern, r.period_s)
        for r in self.to_routes.routes:
            self.register(r.pattern, callback=self.from_bus)
        self.moos.start()

    # -- the two directions ---------------------------------------------------------------
    def _times(self) -> TimeMap:
        clk = self.moos.clock
        return TimeMap(self.time_origin, self.warp, clk.warp,
                       clk.skew.skew if clk.apply_skew else 0.0)

    def from_moos(self, msgs) -> None:
        """MOOS mail (the MOOS client's thread) → the bus."""
        tm = self._times()
        for m in msgs:
            if m.source == self.moos_name:
                self.counts["echo_from_moos"] += 1  # our own post, handed back by the DB
                continue
            name = self.from_routes.target(m.key)
            if name is None:
                self.counts["unrouted_from_moos"] += 1
                continue
            if name in self.owners:
                if not self.refused_owned[name]:
                    self._say_refused(m.key, name)
                self.refused_owned[name] += 1
                self.counts["refused_owned"] += 1
                continue
            value = m.value
            if m.data_type == "D":
                if not math.isfinite(value):
                    self.counts["dropped_nonfinite"] += 1
                    continue
            elif m.data_type not in ("S", "B"):
                self.counts["dropped_type"] += 1
                continue
            elif len(m.string) > MAX_VALUE_BYTES:
                self.counts["dropped_size"] += 1
                continue
            t = tm.to_community(m.time) if math.isfinite(m.time) else None
            if t is not None and not math.isfinite(t):
                t = None
            aux = f"{m.source}:{m.aux}" if m.aux else m.source
            try:
                with self._post_lock:
                    ok = self.community.notify(name, value, t, aux)
            except WireError as exc:
                self.counts[f"dropped_{exc.reason}"] += 1
                continue
            self.counts["from_moos" if ok else "dropped_type"] += 1

    def from_bus(self, m: Message) -> None:
        """A message of the community (the bus's thread) → the MOOSDB."""
        if m.source == self.name:
            self.counts["echo_from_bus"] += 1  # our own post (relayed from MOOS)
            return
        key = self.to_routes.target(m.name)
        if key is None:
            return
        aux = f"{m.source}:{m.aux}" if m.aux else m.source
        self.newest[key] = (m.value, m.time, aux)
        if self.moos.notify(key, m.value, self._times().to_moos(m.time), aux):
            self.counts["to_moos"] += 1
        else:
            self.counts["dropped_link_down"] += 1
        if self.lat_long is not None and m.name in ("NAV_X", "NAV_Y") and m.kind == "D":
            self.lat_long.put(m.name, float(m.value), m.time)

    def _post_lat_long(self, lat: float, lon: float, t: float) -> None:
        """NAV_LAT/NAV_LONG to MOOS (on the feed's thread), stamped as the NAV_X/NAV_Y pair."""
        tm = self._times().to_moos(t)
        for key, v in (("NAV_LAT", lat), ("NAV_LONG", lon)):
            self.newest[key] = (v, t, "geodesy")
            if self.moos.notify(key, v, tm, "geodesy"):
                self.counts["lat_long_to_moos"] += 1

    def _say_refused(self, route: str, name: str) -> None:
        print(f"{self.name}: not importing {name} from MOOS (route {route!r}): written here "
              f"by {self.owners[name]}; one writer per actuator (moos_owns: [{name}] gives it "
              "to the MOOS side)", file=sys.stderr, flush=True)

    def _on_connect(self) -> None:
        if self.config.repost_on_connect and self.newest:
            tm = self._times()
            items = [(k, v, tm.to_moos(t), aux) for k, (v, t, aux) in list(self.newest.items())]
            self.counts["reposted"] += self.moos.notify_many(items)

    def _on_link(self, up: bool, text: str) -> None:
        self.link = {"up": up, "text": text}
        print(f"{self.name}: {text}", file=sys.stderr, flush=True)

    # -- the app -------------------------------------------------------------------------
    def notify(self, name: str, value, aux: str = "") -> bool:
        with self._post_lock:  # relays post from the MOOS client's thread
            return super().notify(name, value, aux)

    def iterate(self, t: float) -> None:
        link = self.link
        if link["up"] or link["text"] == "connecting":  # not a fault before the first try
            self.retract_run_warning("MOOS_LINK")
        else:
            self.run_warning("MOOS_LINK", f"MOOSDB {self.config.server}: {link['text']}")

    def on_shutdown(self) -> None:
        if self.lat_long is not None:
            self.lat_long.close()
        self.moos.close()

    def status(self) -> dict:
        return {"link": "up" if self.link["up"] else "down", "link_text": self.link["text"],
                "moos": self.moos.status(), "relayed": dict(self.counts),
                "refused_owned": dict(self.refused_owned),
                "to_moos_routes": [r.text for r in self.to_routes.routes],
                "from_moos_routes": [r.text for r in self.from_routes.routes]}
