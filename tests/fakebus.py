"""A stand-in for :class:`bus.community.Community` to test app classes without processes."""

from __future__ import annotations

import collections

from bus.wire import Message


class FakeCommunity:
    """Records posts and registrations; ``deliver`` builds messages as the bus would."""

    frame_mode = False  # as a member in real time (True: lockstep)

    def __init__(self, community: str = "fake") -> None:
        self.community = community
        self.posts: list[tuple[str, object, float]] = []
        self.patterns: list[str] = []
        self.stats: collections.Counter = collections.Counter()
        self.alive_watchers = []

    def notify(self, name, value, t=None, aux=""):
        self.posts.append((name, value, t))
        return True

    def register(self, pattern, **kw):
        self.patterns.append(pattern)

    def watch_alive(self, cb):
        self.alive_watchers.append(cb)

    def fetch_mail(self, until=None):
        return []

    def last(self, name):
        """The last value posted under ``name`` (KeyError if none)."""
        for n, v, _t in reversed(self.posts):
            if n == name:
                return v
        raise KeyError(name)

    def names_since(self, i: int) -> list[str]:
        return [n for n, _v, _t in self.posts[i:]]


def msg(name, value, t, src="test"):
    """A bus message."""
    kind = "S" if isinstance(value, str) else "D"
    return Message(name, float(value) if kind == "D" else value, kind, t, src)


def make_app(cls, **config):
    """An app instance with a fake community, started up."""
    from bus.config import from_mapping

    cfg = from_mapping(cls.Config, config, "test")
    cls.check_config(cfg)
    com = FakeCommunity()
    app = cls(cfg, com)
    app.on_start_up()
    return app, com
