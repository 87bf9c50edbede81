"""What the MOOS bridge relays, under which name, and how times map (pure: no sockets, no bus).

A route is ``PATTERN[->NAME][@PERIOD]``:

- ``PATTERN``: a variable name or a wildcard pattern (``*`` any characters; ``?`` one
  character, on the MOOS side only, as MOOS's wildcard registration);
- ``->NAME``: the name on the other side (``NAV_HEADING->NAV_HEADING_CARIBOU``); a pattern
  with one ``*`` may be renamed with one ``*``, which stands for what it matched
  (``NAV_*->CARIBOU_NAV_*``);
- ``@PERIOD`` (``from_moos`` only): at most one message per PERIOD seconds from the MOOSDB
  (MOOS's registration interval; 0, the default, is every message).

Times: MOOS time is the wall clock times the MOOS warp (plus the skew to the MOOSDB's clock),
community time is (wall − origin) × the community's warp; :class:`TimeMap` converts both
ways, so a value keeps its time across the bridge whatever the two warps are.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

_BUS_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")
_BUS_PATTERN = re.compile(r"^[A-Za-z0-9_.\-*]+$")
_MOOS_PATTERN = re.compile(r"^[^\s,=:]+$")


@dataclass(frozen=True)
class Route:
    """One parsed route (see the module docstring)."""

    text: str
    pattern: str
    target: str = ""
    period_s: float = 0.0

    @property
    def wildcard(self) -> bool:
        """True if the pattern holds a wildcard."""
        return "*" in self.pattern or "?" in self.pattern

    def regex(self) -> re.Pattern[str]:
        """The pattern as a regular expression, its ``*`` as group 1 when renaming by it."""
        out = []
        for ch in self.pattern:
            out.append("(.*)" if ch == "*" else "." if ch == "?" else re.escape(ch))
        return re.compile("".join(out) + r"\Z")

    def rename(self, name: str, match: re.Match[str]) -> str:
        """The name on the other side of the bridge for ``name`` (matched by :meth:`regex`)."""
        if not self.target:
            return name
        if "*" in self.target:
            return self.target.replace("*", match.group(1))
        return self.target


def parse_route(text: str, side: str) -> Route:
    """A route from its text; ``side`` is ``to_moos`` (patterns on the bus) or ``from_moos``.

    Raises
    ------
    ValueError
        Naming the route and the rule it breaks.
    """
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"{side}: empty route {text!r}")
    where = f"{side}: {text!r}"
    body, period = text.strip(), 0.0
    if "@" in body:
        if side != "from_moos":
            raise ValueError(f"{where}: a period (@S) is only for from_moos (the MOOSDB "
                             "sends at most one message per period)")
        body, _, p = body.rpartition("@")
        try:
            period = float(p)
        except ValueError:
            raise ValueError(f"{where}: period {p!r} is not a number of seconds") from None
        if not 0.0 <= period <= 3600.0:
            raise ValueError(f"{where}: period {period:g} s is out of range [0, 3600]")
    pattern, sep, target = (s.strip() for s in body.partition("->"))
    if sep and not target:
        raise ValueError(f"{where}: nothing after '->' (the new name)")
    ok = _BUS_PATTERN if side == "to_moos" else _MOOS_PATTERN
    if not pattern or not ok.match(pattern):
        allowed = ("letters, digits, _ . - and *" if side == "to_moos"
                   else "no spaces, commas, '=' or ':'")
        raise ValueError(f"{where}: bad pattern {pattern!r} ({allowed})")
    route = Route(text, pattern, target, period)
    stars = pattern.count("*")
    if target:
        if target.count("*") > 1 or ("*" in target and (stars != 1 or "?" in pattern)):
            raise ValueError(f"{where}: a '*' in the new name needs exactly one '*' (and no "
                             "'?') in the pattern")
        if route.wildcard and "*" not in target:
            raise ValueError(f"{where}: renaming a pattern needs a '*' in the new name "
                             "(every match would get the same name)")
        check = target.replace("*", "X")
        if side == "from_moos" and not _BUS_NAME.match(check):
            raise ValueError(f"{where}: bad name on the bus {target!r} (letters, digits, _ . -)")
        if side == "to_moos" and not _MOOS_PATTERN.match(check):
            raise ValueError(f"{where}: bad MOOS name {target!r}")
    elif side == "from_moos" and not route.wildcard and not _BUS_NAME.match(pattern):
        raise ValueError(f"{where}: {pattern!r} is not a name on the bus (letters, digits, "
                         "_ . -): rename it with ->NAME")
    return route


class Router:
    """Finds the route of a variable name and its name on the other side (cached per name).

    Parameters
    ----------
    routes:
        The routes in order; the first match wins.
    """

    def __init__(self, routes: tuple[Route, ...]) -> None:
        self.routes = routes
        self._compiled = [(r, r.regex()) for r in routes]
        self._cache: dict[str, str | None] = {}

    def target(self, name: str) -> str | None:
        """The name on the other side, or None if no route takes ``name``."""
        try:
            return self._cache[name]
        except KeyError:
            pass
        out = None
        for r, rx in self._compiled:
            m = rx.match(name)
            if m is not None:
                out = r.rename(name, m)
                break
        if len(self._cache) < 100_000:  # names from outside: keep the cache bounded
            self._cache[name] = out
        return out


class TimeMap:
    """MOOS time ↔ community time.

    Parameters
    ----------
    origin:
        Wall-clock epoch (s) of community time 0.
    warp:
        The community's time warp.
    moos_warp:
        The MOOS community's time warp.
    skew:
        The MOOSDB's clock minus ours (MOOS seconds), when it is applied.
    """

    def __init__(self, origin: float, warp: float, moos_warp: float, skew: float = 0.0) -> None:
        self.origin, self.warp, self.moos_warp, self.skew = origin, warp, moos_warp, skew

    def to_community(self, t_moos: float) -> float:
        """Community time of MOOS time ``t_moos``."""
        return ((t_moos - self.skew) / self.moos_warp - self.origin) * self.warp

    def to_moos(self, t: float) -> float:
        """MOOS time of community time ``t``."""
        return (t / self.warp + self.origin) * self.moos_warp + self.skew


#: Units of MOOS-IvP variables that none of this project's apps declare (MOOS-IvP's
#: conventions: uSimMarine, pMarinePID, pHelmIvP); the rest come from the apps' interfaces.
MOOS_UNITS = {"NAV_YAW": "rad", "NAV_LAT": "deg", "NAV_LONG": "deg", "NAV_ALTITUDE": "m",
              "NAV_HEADING_OVER_GROUND": "deg", "NAV_SPEED_OVER_GROUND": "m/s"}


def unit_conflicts(routes: tuple[Route, ...], units: dict[str, str]) -> list[str]:
    """Routes that join two names of different units, each as one sentence naming the route.

    ``units`` maps variable names to their units (:data:`MOOS_UNITS` fills the gaps). A
    renaming wildcard route is checked for every known name it matches.
    """
    known = {**MOOS_UNITS, **units}
    out = []
    for r in routes:
        if not r.target:
            continue
        rx = r.regex()
        names = [n for n in known if rx.match(n)] if r.wildcard else [r.pattern]
        for n in names:
            m = rx.match(n)
            if m is None:
                continue
            t = r.rename(n, m)
            if n in known and t in known and known[n] != known[t]:
                out.append(f"route {r.text!r} joins {n} ({known[n]}) and {t} ({known[t]}): "
                           "different units, and the bridge does not convert"
                           + (" (a speed goal becomes thrust through the speed app: route "
                              "DESIRED_SPEED and add `speed: {}` to apps)"
                              if {known[n], known[t]} == {"m/s", "%"} else ""))
    return out
