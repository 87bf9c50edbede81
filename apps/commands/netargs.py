"""Community and network arguments shared by the human tools (``auv poke``, ``auv scope``)."""

from __future__ import annotations

import argparse

from bus.netconf import NetConfig
from bus.process import network_arguments


def add_community_arguments(p: argparse.ArgumentParser) -> None:
    """``--community``, ``--port``, ``--connect``, ``--listen``, ``--zenoh-config``."""
    network_arguments(p)


def net_from_args(args: argparse.Namespace) -> NetConfig:
    """The :class:`NetConfig` the arguments describe."""
    return NetConfig(connect=tuple(args.connect),
                     listen=tuple(args.listen) or ("tcp/127.0.0.1:0",),
                     config_file=args.zenoh_config)
