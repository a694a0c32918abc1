"""A Zenoh router in Python, for a device on another machine: ``python -m app.devices.router``.

Stands in for ``zenohd``: the server and the devices connect to it (``--zenoh-connect`` and
``--connect``) and it routes between them. ``--listen`` (repeatable, default: the config's,
else ``tcp/0.0.0.0:7447``, every interface: this one is meant to be reached), ``--config
FILE.json5`` for TLS, user/password or access control: beyond loopback it refuses to start
without authentication, unless ``--insecure``. Runs until Ctrl-C or its stdin closes (with
``--until-stdin-closes``).
"""

from __future__ import annotations

import argparse
import json
import sys
import threading

from app.errors import AppError
from app.live.zenoh_config import check_listen_auth, open_session, zenoh_config


def open_router(listen: list[str] | None, config_file: str | None = None, insecure: bool = False):
    """A router session (unless the config file sets another mode), scouting and gossip off; the
    endpoints it listens on, and those without authentication (``insecure`` only)."""
    cfg = zenoh_config(listen=listen, config_file=config_file, default_listen=["tcp/0.0.0.0:7447"], mode="router")
    unauthenticated = check_listen_auth(cfg, insecure, flags=("--config", "--insecure"))
    return open_session(cfg), json.loads(cfg.get_json("listen/endpoints")), unauthenticated


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m app.devices.router", description=__doc__.split("\n")[0])
    p.add_argument("--listen", metavar="ENDPOINT", action="append", default=None, help="default tcp/0.0.0.0:7447")
    p.add_argument("--config", metavar="FILE.json5", default=None, help="a Zenoh config (TLS, user/password, ACL)")
    p.add_argument("--until-stdin-closes", action="store_true", help="stop when stdin closes (for scripts and tests)")
    p.add_argument("--insecure", action="store_true", help="listen beyond loopback without authentication")
    args = p.parse_args(argv)
    try:
        session, listening, unauthenticated = open_router(args.listen, args.config, args.insecure)
    except AppError as exc:
        print(f"router: {exc}", file=sys.stderr)
        return 2
    for endpoint in unauthenticated:
        print(f"warning: listening on {endpoint} without authentication (--insecure)", file=sys.stderr, flush=True)
    print(f"Zenoh router {session.info.zid()} listening on {', '.join(map(str, listening))}", flush=True)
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
