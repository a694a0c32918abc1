"""``biped-teleop serve``: simulation and controller in realtime behind a viser web page.

:class:`LiveServer` wires the parts, each in one place: the app (:class:`LiveApp`: mailbox,
loop, recording), the checks between the web server and the app (:class:`PageGate` on the
token and the origin, hooked into viser by :class:`ViserGuard`), who drives
(:class:`ControlLock`), and the widgets (:class:`TeleopUI`, which reach the app only through
:class:`PageApi`), with the optional Zenoh bridge. :func:`serve` runs it until a signal.
"""

from __future__ import annotations

import errno
import logging
import os
import pathlib
import signal
import socket
import sys
import threading

from app.errors import AppError
from app.live.access import WATCH, Access, Tokens, is_loopback
from app.live.control_lock import ControlLock
from app.live.live_app import LiveApp
from app.live.page_api import PageApi
from app.live.page_gate import PageGate
from app.live.settings import LiveSettings
from app.live.ui import FRAME_HZ, TeleopUI
from app.live.viser_hook import ViserGuard, quiet_viser_server
from app.paths import resolve_track
from app.replay.loading import load_recording
from app.robots import DEFAULT_ROBOT

__all__ = ["LiveApp", "LiveServer", "LiveSettings", "ServeError", "free_port", "serve"]
log = logging.getLogger("biped.serve")


class ServeError(AppError):
    """The server cannot start (port in use, bad host); the message says what to do."""


def check_port_free(host: str, port: int) -> None:
    """:class:`ServeError` when ``host:port`` cannot be bound (viser would silently take
    another port)."""
    try:
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind((host, port))
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            raise ServeError(f"port {port} on {host} is in use: stop the other server or pass --port N") from None
        raise ServeError(f"cannot listen on {host}:{port} ({exc.strerror}): pass --host 127.0.0.1") from None


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket() as s:
        s.bind((host, 0))
        return s.getsockname()[1]


class LiveServer:
    """The live app behind a viser server on ``host:port``, with the Zenoh bridge when
    ``zenoh_args`` are given; ``start()`` and ``stop()`` (ports freed, files closed).

    ``tokens`` (default: random) open the page (:attr:`url`, :attr:`watch_url`); pages of
    ``allow_origins`` may connect besides the server's own; ``share``: a page may open a
    public share URL through viser's service; ``plain_light``: the page without an
    environment map and shadows (for browsers that draw WebGL in software); ``frame_hz``:
    how often the scene is sent to the pages."""

    def __init__(
        self,
        settings: LiveSettings,
        host: str = "127.0.0.1",
        port: int = 8080,
        share: bool = False,
        zenoh_args=None,
        record_dir: str | pathlib.Path | None = None,
        tokens: Tokens | None = None,
        allow_origins: tuple[str, ...] = (),
        plain_light: bool = False,
        frame_hz: float = FRAME_HZ,
    ) -> None:
        settings.check()
        self.host, self.port = host, port if port != 0 else free_port(host)
        self.access = Access(host, self.port, tokens or Tokens.random(), tuple(allow_origins))
        self.gate = PageGate(self.access, share=share)
        self.zenoh_args, self.plain_light, self.frame_hz = zenoh_args, plain_light, frame_hz
        self.app = LiveApp(settings, record_dir=record_dir)
        self.server = self.guard = self.lock = self.bridge = self.ui = None
        self.insecure_zenoh: list[str] = []  # endpoints beyond loopback that listen without authentication

    @property
    def url(self) -> str:
        """The page's link, with its token (as ``serve`` prints it)."""
        return self.access.url()

    @property
    def watch_url(self) -> str:
        """The watch-only link."""
        return self.access.url(WATCH)

    @property
    def ws_url(self) -> str:
        """The websocket of a non-browser viewer that may drive (its token in the query)."""
        return self.url.replace("http://", "ws://", 1)

    def _zenoh_wanted(self) -> bool:
        return self.zenoh_args is not None and not getattr(self.zenoh_args, "no_zenoh", False)

    def _check_zenoh(self) -> None:
        """Refuse to listen beyond loopback without authentication (before any port opens)."""
        from app.live.zenoh_config import check_listen_auth, zenoh_config

        a = self.zenoh_args
        cfg = zenoh_config(getattr(a, "zenoh_listen", None), getattr(a, "zenoh_connect", None),
                           getattr(a, "zenoh_config", None))  # fmt: skip
        self.insecure_zenoh = check_listen_auth(cfg, insecure=getattr(a, "zenoh_insecure", False))

    def start(self) -> LiveServer:
        if self._zenoh_wanted():
            self._check_zenoh()
        check_port_free(self.host, self.port)
        self.server = quiet_viser_server(self.host, self.port)
        try:
            if self.server.get_port() != self.port:
                raise ServeError(f"port {self.port} on {self.host} is in use: stop the other server or pass --port N")
            self.guard = ViserGuard(self.server, self.gate)
            if self._zenoh_wanted():
                from app.live.zenoh_bridge import ZenohBridge

                self.bridge = ZenohBridge.from_args(self.zenoh_args, self.app.loop, self.app.mailbox, self.app.rejects)
                self.bridge.start()
            self.lock = ControlLock(self.server, self.guard.may_drive, self.guard.watch_link)
            page = PageApi(self.app, self.bridge, refused=self.gate.refusals.add)
            self.ui = TeleopUI(self.server, page, self.lock, plain_light=self.plain_light, frame_hz=self.frame_hz)
            self.app.start()
            self.ui.start()
        except BaseException:
            self.stop()
            raise
        return self

    def stop(self) -> None:
        if self.ui is not None:
            self.ui.stop()
        self.app.stop()
        if self.bridge is not None:
            self.bridge.close()
        if self.server is not None:
            self.server.stop()


def _robot(args) -> str:
    """``--robot``, else the robot of the ``--replay`` file, else the biped."""
    if args.robot is not None or args.replay is None:
        return args.robot or DEFAULT_ROBOT
    return load_recording(resolve_track(args.replay))[0].robot  # a bad file: one line, before any port opens


def serve(args) -> int:
    """Run the live app until SIGINT or SIGTERM; 0 on a clean stop."""
    settings = LiveSettings(
        terrain=args.terrain,
        config=args.config,
        seed=args.seed,
        model_errors=not args.no_model_errors,
        robot=_robot(args),
    )
    tokens = Tokens.from_options(args.token, args.no_token, dict(os.environ))
    live = LiveServer(settings, args.host, args.port, args.share, zenoh_args=args, record_dir=args.record,
                      tokens=tokens, allow_origins=tuple(args.allow_origin), plain_light=args.plain_light)  # fmt: skip
    if args.replay is not None:
        info = live.app.start_replay(args.replay)  # a bad file: one line and exit 2, before any port opens
        print(f"biped-teleop: replaying {args.replay} ({info.get('duration_s', 0):.1f} s)", flush=True)
    elif args.record is not None:
        live.app.recording.arm()  # the first tick opens the file
    if not is_loopback(args.host):
        print(f"warning: serving on {args.host}: whoever has the link (its token) can drive the robot, over plain "
              "HTTP; put a TLS reverse proxy in front on a network (docs/security.md)", file=sys.stderr)  # fmt: skip
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    live.start()
    for endpoint in live.insecure_zenoh:
        print(f"warning: Zenoh listens on {endpoint} without authentication (--zenoh-insecure): anyone who "
              "reaches it can drive the robot", file=sys.stderr, flush=True)  # fmt: skip
    print(f"biped-teleop: open {live.url} in a browser (Ctrl-C stops)", flush=True)
    try:
        while not stop.wait(0.2):
            pass
    finally:
        print("biped-teleop: stopping", flush=True)
        live.stop()
        for f in live.app.recording.files:
            print(f"biped-teleop: recorded {f}", flush=True)
    return 0
