"""A Zenoh router in Python, for a device on another machine: ``python -m app.devices.router``.

Stands in for ``zenohd``: the server and the devices connect to it (``--zenoh-connect`` and
``--connect``) and it routes between them. ``--listen`` (repeatable, default
``tcp/0.0.0.0:7447``, every interface: this one is meant to be reached), ``--config
FILE.json5`` for TLS, user/password or access control. Runs until Ctrl-C or its stdin closes
(with ``--until-stdin-closes``).
"""

from __future__ import annotations

import argparse
import sys
import threading

from app.errors import AppError
from app.live.zenoh_config import open_session, zenoh_config


def open_router(listen: list[str], config_file: str | None = None):
    """A router session (unless the config file sets another mode), scouting and gossip off."""
    return open_session(zenoh_config(listen=listen, config_file=config_file, mode="router"))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m app.devices.router", description=__doc__.split("\n")[0])
    p.add_argument("--listen", metavar="ENDPOINT", action="append", default=None, help="default tcp/0.0.0.0:7447")
    p.add_argument("--config", metavar="FILE.json5", default=None, help="a Zenoh config (TLS, user/password, ACL)")
    p.add_argument("--until-stdin-closes", action="store_true", help="stop when stdin closes (for scripts and tests)")
    args = p.parse_args(argv)
    try:
        session = open_router(args.listen or ["tcp/0.0.0.0:7447"], args.config)
    except AppError as exc:
        print(f"router: {exc}", file=sys.stderr)
        return 2
    print(
        f"Zenoh router {session.info.zid()} listening on {', '.join(args.listen or ['tcp/0.0.0.0:7447'])}", flush=True
    )
    try:
        if args.until_stdin_closes:
            sys.stdin.read()
        else:
            threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
