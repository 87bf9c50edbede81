"""An app as its own process: the command line, configuration, signals, the tick loops.

:func:`run_app` is the whole ``__main__`` of an app (:func:`main_for`): it parses the common
arguments (community, network, clock, config file), prints ``--interface`` / ``--example``,
installs SIGINT/SIGTERM handlers and runs the real-time or lockstep loop; every Zenoh session is
closed with ``with`` so that the process never hangs on exit.
"""

from __future__ import annotations

import argparse
import faulthandler
import gc
import json
import signal
import sys
import threading
from typing import Any

from bus.app import App
from bus.argtypes import PORT, number
from bus.clock import LockstepFollower, RealClock, mark_ready, wait_origin
from bus.community import Community
from bus.config import ConfigError, describe, example, from_mapping, plain
from bus.netconf import DEFAULT_PORT, NetConfig, security_from_file
from bus.ticks import TickTiming

#: Seconds an app may take to close its Zenoh session after ``on_shutdown`` (then it exits 1).
CLOSE_TIMEOUT_S = 1.0
#: Lockstep, an app with after-tick work (the logger): at most this long after its stop it
#: waits for the master's last relay (the posts of the last tick), if it has not come yet.
FINAL_RELAY_WAIT_S = 0.5


def network_arguments(p: argparse.ArgumentParser) -> None:
    """``--community``, ``--port``, ``--connect``, ``--listen``, ``--zenoh-config``: how a
    process (an app or a tool such as ``auv poke``) joins a community."""
    p.add_argument("--community", default="default", help="community name (key prefix)")
    p.add_argument("--port", type=PORT, default=DEFAULT_PORT,
                   help=f"loopback rendezvous port (default {DEFAULT_PORT})")
    p.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                   help="Zenoh endpoint to connect to, e.g. tcp/10.0.0.1:7447 (a router)")
    p.add_argument("--listen", action="append", default=[], metavar="ENDPOINT",
                   help="Zenoh endpoint to listen on (default tcp/127.0.0.1:0)")
    p.add_argument("--zenoh-config", default=None, metavar="FILE", help="a Zenoh JSON5 config")


def common_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments every app process takes."""
    network_arguments(p)
    p.add_argument("--name", default=None, help="app name on the bus (default: the app's NAME)")
    p.add_argument("--lease-ms", type=number(1, 10**7, integer=True, units='ms'),
                   default=2000, help="link lease (ms): hang detection")
    p.add_argument("--mode", choices=("peer", "client"), default="peer",
                   help="Zenoh mode: peer (mesh) or client (only through a router)")
    p.add_argument("--secure", default=None, metavar="FILE",
                   help="JSON credentials and write rules (see bus.netconf.security_from_file)")
    p.add_argument("--config", default=None, metavar="FILE",
                   help="YAML/JSON file with this app's configuration mapping")
    p.add_argument("--config-json", default=None, metavar="JSON",
                   help="the configuration mapping as JSON text")
    p.add_argument("--clock", choices=("real", "lockstep"), default="real")
    p.add_argument("--warp", type=number(0, 1000, above=True),
                   default=1.0, help="time warp (real clock)")
    p.add_argument("--time-origin", type=number(), default=None,
                   help="wall-clock epoch of community time 0 (real clock)")
    p.add_argument("--origin-file", default=None, metavar="FILE",
                   help="real clock: after start-up, mark this app ready beside FILE and take "
                        "the origin from FILE once the launcher writes it (overrides "
                        "--time-origin)")
    p.add_argument("--tick", type=number(0.001, 10.0, units='s'),
                   default=0.1, help="lockstep tick (s)")
    p.add_argument("--interface", action="store_true", help="print the interface and exit")
    p.add_argument("--example", action="store_true", help="print an example config and exit")
    p.add_argument("--json", action="store_true", help="with --interface/--example: JSON")


def _load_config_mapping(args: argparse.Namespace) -> tuple[dict[str, Any], str]:
    if args.config_json is not None:
        try:
            return json.loads(args.config_json), "--config-json"
        except ValueError as exc:
            raise ConfigError(f"--config-json: not JSON: {exc}") from None
    if args.config is None:
        return {}, "defaults"
    import yaml

    try:
        with open(args.config, encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except OSError as exc:
        raise ConfigError(f"{args.config}: cannot read: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{args.config}: not valid YAML: {exc}") from None
    return data or {}, args.config


def print_interface(cls: type[App], as_json: bool) -> None:
    """Print an app's interface (variables with type, units, example)."""
    data = cls.INTERFACE.as_dict()
    if as_json:
        print(json.dumps({"app": cls.NAME, **data}, indent=2))
        return
    print(f"{cls.NAME}: {cls.DESCRIPTION}")
    for side in ("subscribes", "publishes"):
        print(f"\n{side.upper()}:")
        for v in data[side]:
            print(f"  {v['name']:<20} {v['type']:<7} {v['units']:<8} e.g. {v['example']!r:<12}"
                  f" {v['description']}")


def print_example(cls: type[App], as_json: bool) -> None:
    """Print an example configuration (every key at its default, with units and help)."""
    if as_json:
        print(json.dumps(example(cls.Config), indent=2))
        return
    print(f"# {cls.NAME} configuration (every key at its default)")
    _print_fields(cls.Config, "")


def _print_fields(config_cls: type, indent: str) -> None:
    import dataclasses

    for d in describe(config_cls):
        note = " ".join(x for x in (d["units"], d["help"]) if x)
        note = f"   # {note}" if note else ""
        if dataclasses.is_dataclass(d["default"]):
            print(f"{indent}{d['name']}:{note}")
            _print_fields(type(d["default"]), indent + "  ")
            continue
        print(f"{indent}{d['name']}: {json.dumps(plain(d['default']))}{note}")


def run_app(cls: type[App], argv: list[str] | None = None) -> int:
    """Parse arguments and run ``cls`` until SIGTERM/SIGINT; returns the exit status."""
    p = argparse.ArgumentParser(prog=f"python -m apps.{cls.NAME}", description=cls.DESCRIPTION)
    common_arguments(p)
    args = p.parse_args(argv)
    if args.interface:
        print_interface(cls, args.json)
        return 0
    if args.example:
        print_example(cls, args.json)
        return 0
    try:
        mapping, source = _load_config_mapping(args)
        config = from_mapping(cls.Config, mapping, source)
        cls.check_config(config)
        net = NetConfig(connect=tuple(args.connect), listen=tuple(args.listen or
                        ("tcp/127.0.0.1:0",)), lease_ms=args.lease_ms,
                        config_file=args.zenoh_config, mode=args.mode,
                        security=security_from_file(args.secure) if args.secure else None)
    except (ConfigError, ValueError, OSError, KeyError) as exc:
        print(f"{args.name or cls.NAME}: error: {exc}", file=sys.stderr)
        return 2
    stop = threading.Event()

    def on_signal(signum: int, _frame: object) -> None:
        stop.set()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    sys.setswitchinterval(0.0005)  # Zenoh callbacks get the GIL promptly
    name = args.name or cls.NAME
    real = RealClock(args.warp, args.time_origin) if args.clock == "real" else None
    follower: LockstepFollower | None = None
    time_fn = real.now if real is not None else (lambda: follower.t if follower else 0.0)
    tick_rate = float(getattr(config, "app_tick", 10.0))
    period = max(1, round(1.0 / (tick_rate * args.tick)))  # lockstep: ticks per iteration
    try:
        with Community(name, args.community, net=net, port=args.port, time_fn=time_fn,
                       frame_mode=args.clock == "lockstep", period=period) as com:
            app = cls(config, com, name)
            if real is not None:
                app.time_origin, app.warp = real.origin, real.warp
            elif args.time_origin is not None:
                app.time_origin = args.time_origin
            try:
                app.on_start_up()
            except (ConfigError, ValueError) as exc:
                print(f"{name}: error: {exc}", file=sys.stderr)
                return 2
            # What start-up made (modules, models, tables) lives until exit: keep it out of
            # the cyclic collector's full passes (16 ms each in the logger, during a tick).
            gc.freeze()
            try:
                if real is not None and args.origin_file:
                    _take_origin(app, real, args.origin_file, name, stop)
                if real is not None:
                    _loop_real(app, com, real, tick_rate, stop)
                else:
                    follower = LockstepFollower(com, args.community, name, period)
                    _loop_lockstep(app, com, follower, args.tick, stop)
            finally:
                app.on_shutdown()
                st = com.stats
                print(f"{name}: stopped at t={app.t:.3f} after {app.iterations} iterations; "
                      f"posted {st.get('sent', 0)}, received {st.get('received', 0)}, rejected "
                      f"{ {k[9:]: v for k, v in st.items() if k.startswith('rejected_')} }"
                      + (f"; {app.tick_timing.line()}" if app.tick_timing else ""),
                      file=sys.stderr, flush=True)
                # Last resort against a hang in closing the session (a stuck Zenoh call would
                # keep the process past its SIGTERM budget): faulthandler's own thread needs
                # no GIL; it prints every thread's stack to the log and exits with status 1.
                faulthandler.dump_traceback_later(CLOSE_TIMEOUT_S, exit=True)
                if follower is not None:
                    follower.close()
    finally:
        faulthandler.cancel_dump_traceback_later()
    return 0


def _take_origin(app: App, clock: RealClock, origin_file: str, name: str,
                 stop: threading.Event) -> None:
    """Mark the app ready and wait for the launcher's origin (see :mod:`bus.clock`)."""
    mark_ready(origin_file, name)
    origin = wait_origin(origin_file, stop)
    if origin is None:
        if not stop.is_set():
            print(f"{name}: error: no time origin in {origin_file}", file=sys.stderr)
            stop.set()
        return
    app.time_origin = clock.origin = origin


def _loop_real(app: App, com: Community, clock: RealClock, rate: float,
               stop: threading.Event) -> None:
    timing = app.tick_timing = TickTiming(1.0 / rate)
    if clock.now() < 0.0 and clock.sleep_until(0.0, stop):  # the run starts at time 0
        return
    t_next = clock.now()
    while not stop.is_set():
        now = clock.now()
        if timing.started(now, t_next) and "late_ticks" not in app.run_warnings:
            app.run_warning("late_ticks", f"a tick started {now - t_next:.3f} s late (period "
                            f"{timing.period:g} s): this machine cannot keep the app's rate; "
                            "counts in APPCAST ticks")
        app.step(now, com.fetch_mail())
        app.after_tick()
        t_next = timing.next_due(t_next, clock.now())  # far behind: skip, do not catch up
        if clock.sleep_until(t_next, stop):
            break


def _loop_lockstep(app: App, com: Community, follower: LockstepFollower, dt: float,
                   stop: threading.Event) -> None:
    pending, idle = threading.Event(), threading.Event()
    idle.set()
    deferred = app.lockstep_deferred

    def tick() -> None:
        if deferred and not idle.wait(5.0):  # the previous tick's after_tick comes first
            raise RuntimeError("after_tick of the previous tick did not finish within 5 s")
        follower.finish(app.lockstep_tick(follower.t, dt))
        if deferred:
            idle.clear()
            pending.set()

    def after() -> None:
        try:
            app.lockstep_after(dt)
        finally:
            idle.set()

    # each tick runs on the thread that delivers it; after_tick on this thread
    follower.run_inline(tick, stop, after=(pending, after) if deferred else None)
    if deferred:
        if follower.started:  # the master relays the last tick's posts before it stops us
            com.final_relay.wait(FINAL_RELAY_WAIT_S)
        after()


def main_for(cls: type[App]) -> None:
    """``if __name__ == "__main__": main_for(MyApp)`` — run and exit with its status."""
    raise SystemExit(run_app(cls))
