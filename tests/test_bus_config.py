"""Config dataclasses from mappings: unknown keys, types, ranges, choices, nesting."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from bus.app import BaseConfig
from bus.config import ConfigError, describe, example, from_mapping
from bus.netconf import NetConfig, Security, config_entries


@dataclass(frozen=True)
class Inner:
    kp: float = 1.0


@dataclass(frozen=True)
class Cfg(BaseConfig):
    gain: float = field(default=0.5, metadata={"range": (0.0, 2.0), "units": "rad/rad"})
    mode: str = field(default="pid", metadata={"choices": ("pid", "p")})
    count: int = 3
    names: tuple[str, ...] = ("a",)
    inner: Inner = field(default_factory=Inner)
    limit: float | None = None
    required: str = field(default="x")


def test_defaults_and_values():
    c = from_mapping(Cfg, {"gain": 1, "names": ["x", "y"], "inner": {"kp": 2}, "limit": 3})
    assert c.gain == 1.0 and isinstance(c.gain, float)
    assert c.names == ("x", "y") and c.inner.kp == 2.0 and c.limit == 3.0
    assert c.app_tick == 10.0


@pytest.mark.parametrize(
    "mapping, match",
    [
        ({"gian": 1.0}, r"m\.yaml: unknown key 'gian' \(did you mean 'gain'\?\)"),
        ({"gain": 3.0}, r"gain: 3.0 is out of range \[0.0, 2.0\] rad/rad"),
        ({"gain": "fast"}, r"gain: expected a number, got str"),
        ({"gain": float("nan")}, r"gain: expected a finite number"),
        ({"mode": "pi"}, r"mode: 'pi' is not one of pid, p"),
        ({"count": 2.5}, r"count: expected a whole number"),
        ({"count": True}, r"count: expected a whole number"),
        ({"names": "abc"}, r"names: expected a list"),
        ({"inner": {"ki": 1}}, r"inner: unknown key 'ki'"),
        ({"app_tick": 0}, r"app_tick: 0.0 is out of range \[0.01, 1000.0\] Hz"),
    ],
)
def test_bad_values_name_source_and_key(mapping, match):
    with pytest.raises(ConfigError, match=match):
        from_mapping(Cfg, mapping, "m.yaml")


def test_missing_required_key():
    @dataclass(frozen=True)
    class Req:
        vehicle: str

    with pytest.raises(ConfigError, match=r"src: vehicle: missing \(required\)"):
        from_mapping(Req, {}, "src")


def test_describe_and_example_cover_every_field():
    names = [d["name"] for d in describe(Cfg)]
    assert names[:2] == ["app_tick", "appcast_interval"] and "gain" in names
    assert from_mapping(Cfg, {k: v for k, v in example(Cfg).items() if k != "inner"}) == Cfg()


def test_default_network_is_loopback_without_multicast():
    e = config_entries(NetConfig())
    assert e["scouting/multicast/enabled"] is False
    assert e["listen/endpoints"] == ["tcp/127.0.0.1:0"]
    assert e["mode"] == "peer" and e["transport/link/tx/lease"] == 2000


def test_security_entries_deny_everyone_but_the_writers():
    sec = Security("heading", "pw", "/tmp/users.txt", {"DESIRED_RUDDER": ("heading", "helm")},
                   users=("heading", "helm", "logger", "sim", "launch"))
    e = config_entries(NetConfig(security=sec))
    acl = e["access_control"]
    assert acl["enabled"] is True and acl["default_permission"] == "allow"
    assert e["transport/auth/usrpwd/user"] == "heading"
    by_key = {r["key_exprs"][0]: r for r in acl["rules"]}
    rule = by_key["auv/*/var/DESIRED_RUDDER"]
    assert rule["permission"] == "deny" and rule["flows"] == ["ingress"]
    subj = {s["id"]: s["usernames"] for s in acl["subjects"]}
    pol = next(p for p in acl["policies"] if p["rules"] == [rule["id"]])
    assert subj[pol["subjects"][0]] == ["launch", "logger", "sim"]
    tick = by_key["auv/*/clock/tick"]
    pol = next(p for p in acl["policies"] if p["rules"] == [tick["id"]])
    assert "launch" not in subj[pol["subjects"][0]]


def test_netconfig_rejects_bad_values():
    with pytest.raises(ValueError, match="lease_ms"):
        NetConfig(lease_ms=5)
    with pytest.raises(ValueError, match="endpoint"):
        NetConfig(connect=("localhost",))


def test_select_runtime_compact_for_peers_and_clients_user_value_wins():
    from bus.netconf import COMPACT_RUNTIME, select_runtime

    env: dict[str, str] = {}
    assert select_runtime("peer", env) == COMPACT_RUNTIME
    assert env["ZENOH_RUNTIME"] == COMPACT_RUNTIME
    assert select_runtime("router", env) is None and "ZENOH_RUNTIME" not in env  # inherited
    env = {"ZENOH_RUNTIME": "()"}
    assert select_runtime("client", env) == "()"  # the user's choice is kept
    env = {"ZENOH_RUNTIME": COMPACT_RUNTIME}  # the user's own, unmarked: a router keeps it
    assert select_runtime("router", env) == COMPACT_RUNTIME


def test_unix_endpoints_are_short_distinct_and_stable():
    from bus.netconf import unix_endpoint

    long_name = "c" * 300
    rv = unix_endpoint("/run/user/1000/auv", long_name, 9300)
    assert rv == unix_endpoint("/run/user/1000/auv", long_name, 9300)  # every member agrees
    assert rv.startswith("unixsock-stream//run/user/1000/auv/") and rv.endswith(".sock")
    assert len(rv.split("/", 1)[1]) < 108  # the limit of a Unix socket path
    others = {unix_endpoint("/d", long_name, 9301), unix_endpoint("/d", long_name + "x", 9300),
              unix_endpoint("/d", long_name, 9300, "123-1"),
              unix_endpoint("/d", long_name, 9300, "123-2"), unix_endpoint("/d", long_name, 9300)}
    assert len(others) == 5


def test_socket_dir_is_private_or_refused(tmp_path, monkeypatch):
    import os
    import stat

    from bus.netconf import socket_dir

    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    d = socket_dir()
    assert d == str(tmp_path / "auv")
    assert stat.S_IMODE(os.stat(d).st_mode) == 0o700
    os.chmod(d, 0o777)  # open to others: not a place to listen in
    assert socket_dir() is None


def test_listening_tells_a_live_socket_from_a_stale_file(tmp_path):
    import socket

    from bus.netconf import listening

    path = tmp_path / "s.sock"
    assert not listening(f"unixsock-stream/{path}")
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        s.bind(str(path))
        assert not listening(f"unixsock-stream/{path}")  # bound, not listening
        s.listen(1)
        assert listening(f"unixsock-stream/{path}")
    assert not listening(f"unixsock-stream/{path}")  # the file is left behind: stale


def test_sweep_removes_dead_members_sockets_only(tmp_path):
    import fcntl

    from bus.netconf import sweep_stale

    for name in ("aaaa-111-1", "aaaa-222-1", "aaaa"):  # two members' sockets, a rendezvous
        (tmp_path / f"{name}.sock").touch()
        (tmp_path / f"{name}.sock.lock").touch()
    with open(tmp_path / "aaaa-222-1.sock.lock", "a") as held:  # a live member holds its lock
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert sweep_stale(str(tmp_path)) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "aaaa-222-1.sock", "aaaa-222-1.sock.lock", "aaaa.sock", "aaaa.sock.lock"]
