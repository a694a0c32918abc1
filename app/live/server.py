"""``biped-teleop serve``: simulation and controller in realtime behind a viser web page.

:class:`LiveApp` is what every live producer talks to: one :class:`PointerMailbox` (browser
gizmos, Zenoh devices), one :class:`LiveLoop` that owns the session, and the settings a
reset rebuilds it from. :func:`serve` wires it to the viser UI, the optional Zenoh bridge
and the process's signals.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import logging
import pathlib
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import viser

from app.errors import AppError
from app.live.runner import LiveLoop
from app.paths import resolve_track, user_recordings
from app.recorder.history import AppliedPointers, HistoryTooLong
from app.recorder.recorder import RecordingError
from app.recorder.switch import Recording
from app.replay.loading import load_recording
from app.session.loop import Session, SessionConfig
from app.session.pointers import PointerMessage, RejectCounter
from app.session.sources import PointerMailbox
from app.sim.terrain import TERRAINS
from controller import ControllerConfig
from controller.model import ModelErrors
from controller.output import ControlOutput

log = logging.getLogger("biped.serve")

COM_GENERATORS = {"com_shifter": "COM shifter (paper)", "preview": "preview control, N = 240"}


class ServeError(AppError):
    """The server cannot start (port in use, bad host); the message says what to do."""


@dataclass(frozen=True)
class LiveSettings:
    """What a live session is built from; changing any of it restarts the robot."""

    terrain: str = "flat"
    config: str = "default"  # "default" or "paper"
    seed: int = 0
    model_errors: bool = True
    body_rotator: bool = True
    com_generator: str = "com_shifter"

    def session_config(self) -> SessionConfig:
        ctl = ControllerConfig.paper() if self.config == "paper" else ControllerConfig.default()
        ctl = ctl.with_(
            rotator=dataclasses.replace(ctl.rotator, enabled=self.body_rotator),
            com_generator=self.com_generator,
            preview_n=240,
        )
        cfg = SessionConfig.seeded(ctl, self.seed, self.terrain)
        return cfg if self.model_errors else dataclasses.replace(cfg, model_errors=ModelErrors.off())

    @classmethod
    def of_session(cls, cfg: SessionConfig) -> LiveSettings:
        """What the page's settings show of a session built otherwise (a replay, with its
        own configuration): its terrain, body rotator, COM generator and model errors."""
        return cls(
            terrain=cfg.sim.terrain or "flat",
            seed=cfg.sim.seed,
            model_errors=cfg.model_errors.seed is not None,
            body_rotator=cfg.controller.rotator.enabled,
            com_generator=cfg.controller.com_generator,
        )


class LiveApp:
    """The live session's parts: mailbox, loop and settings. Thread-safe entry points only."""

    def __init__(
        self,
        settings: LiveSettings,
        log_fn: Callable[[str], None] | None = None,
        record_dir: str | pathlib.Path | None = None,
    ) -> None:
        self.settings = settings
        self.log = log_fn or log.warning
        self.rejects = RejectCounter(log=self.log, clock=time.monotonic)
        self.recording = Recording(record_dir or user_recordings(), on_error=lambda e: self.log(str(e)))
        self.mailbox = PointerMailbox(time.monotonic, self.rejects, on_raw=self.recording.raw)
        self.loop = LiveLoop(self._new_session(settings), on_tick=self._before_tick)
        self.loop.observers.append(self.recording)
        self.loop.observers.append(self._keep_history)
        self.on_reset: list[Callable[[LiveApp], None]] = []
        self.replay: dict | None = None  # what is being replayed (``load_recording``'s info), None when live
        self.history: AppliedPointers | None = None  # a session taken over from a replay: its pointers
        self.taken_over_note = ""

    def _new_session(self, settings: LiveSettings) -> Session:
        return Session(self.mailbox, settings.session_config())

    def _before_tick(self, session: Session) -> None:
        """Keep the workspace centred on the robot (loop thread)."""
        self.mailbox.centre = 0.5 * (session.sim.sole_position("l")[:2] + session.sim.sole_position("r")[:2])

    def _keep_history(self, session: Session, out: ControlOutput) -> None:
        if self.history is not None:
            self.history(session, out)

    def start(self) -> LiveApp:
        self.loop.start()
        return self

    def stop(self) -> None:
        self.loop.stop()
        self.recording.stop()

    def reset(self, settings: LiveSettings | None = None) -> None:
        """Rebuild the robot from ``settings`` (default: the current ones), live, between ticks."""
        self.loop.submit(lambda loop: self._reset(loop, settings))

    def _reset(self, loop: LiveLoop, settings: LiveSettings | None = None) -> None:
        self.settings = settings or self.settings
        self.mailbox.clear()
        self.replay = self.history = None
        loop.speed = 1.0
        loop.replace_session(self._new_session(self.settings))
        for fn in self.on_reset:
            fn(self)

    def record(self) -> None:
        """Start recording. A recording starts at a session start, so that it replays exactly:
        a live session restarts from its initial stance; a session taken over from a replay
        is recorded from that replay's start (its pointers until now, then on), and goes on."""

        def command(loop: LiveLoop) -> None:
            rec = self.recording.recorder
            if not self.recording.armed or (rec is not None and rec.recording and rec.session is loop.session):
                return  # stopped again before this ran, or recording this session already
            if self.history is not None:
                try:
                    samples = self.history.samples
                except HistoryTooLong as exc:
                    self.log(f"cannot record this session from its start: {exc}")
                else:
                    with contextlib.suppress(RecordingError):  # said through the status and the log
                        self.recording.start(loop.session, samples, note=self.taken_over_note)
                    return
            self._reset(loop)

        self.recording.arm()  # at once: a second click on the page's button is a Stop
        self.loop.submit(command)

    def stop_recording(self) -> pathlib.Path | None:
        return self.recording.stop(wait=False)

    def start_replay(self, path: str | pathlib.Path) -> dict:
        """Replay a recording or track from its start, with its own configuration; raises
        :class:`~app.errors.TrackError` (one line) for a bad file. Returns its description."""
        cfg, source, info = load_recording(resolve_track(path))

        def command(loop: LiveLoop) -> None:
            self.replay, self.history = {**info, "path": str(path)}, None
            self.mailbox.clear()
            loop.replace_session(Session(source, cfg))
            for fn in self.on_reset:
                fn(self)

        self.loop.submit(command)
        return info

    def take_over(self) -> None:
        """Turn the replay into a live session from this exact state: the pointers stay
        where the recording left them, and the browser drives from here."""

        def command(loop: LiveLoop) -> None:
            if self.replay is None:
                return
            session = loop.session
            self.history = AppliedPointers(session, session.source.applied())
            self.taken_over_note = f"taken over from a replay of {self.replay['path']} at t = {session.time:.3f} s"
            self.mailbox.clear()
            ctl = session.controller
            for side, p in ctl.pointer.items():
                if p is not None:
                    self.mailbox.offer(side, PointerMessage(p.copy(), ctl.pointer_yaw[side]), "browser")
            session.source = self.mailbox
            self.replay = None
            loop.speed = 1.0

        self.loop.submit(command)

    def set_speed(self, speed: float) -> None:
        """Replay speed, 0.25x to 4x (a live session always runs at 1x)."""
        speed = min(4.0, max(0.25, float(speed)))

        def command(loop: LiveLoop) -> None:
            loop.speed = speed if self.replay is not None else 1.0

        self.loop.submit(command)

    def set_paused(self, paused: bool) -> None:
        def command(loop: LiveLoop) -> None:
            loop.paused = paused

        self.loop.submit(command)


class TeleopViserServer(viser.ViserServer):
    """A viser server that opens no public share tunnel unless ``allow_share``."""

    def __init__(self, *args, allow_share: bool = False, **kwargs) -> None:
        self.allow_share = allow_share
        self.refused_shares = 0
        super().__init__(*args, **kwargs)

    def request_share_url(self, verbose: bool = True) -> str | None:
        if not self.allow_share:
            self.refused_shares += 1
            log.warning("a page asked for a public share URL: refused (start serve with --share to allow it)")
            return None
        return super().request_share_url(verbose)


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
    ``zenoh_args`` are given; ``start()`` and ``stop()`` (ports freed, files closed)."""

    def __init__(
        self,
        settings: LiveSettings,
        host: str = "127.0.0.1",
        port: int = 8080,
        share: bool = False,
        zenoh_args=None,
        record_dir: str | pathlib.Path | None = None,
    ) -> None:
        if settings.terrain not in TERRAINS:
            raise ServeError(f"unknown terrain {settings.terrain!r}: choose one of {sorted(TERRAINS)}")
        self.host, self.port = host, port if port != 0 else free_port(host)
        self.share, self.zenoh_args = share, zenoh_args
        self.app = LiveApp(settings, record_dir=record_dir)
        self.server: TeleopViserServer | None = None
        self.bridge = None
        self.ui = None

    @property
    def url(self) -> str:
        return f"http://{'127.0.0.1' if self.host in ('0.0.0.0', '::') else self.host}:{self.port}"

    def start(self) -> LiveServer:
        from app.live.ui import TeleopUI

        check_port_free(self.host, self.port)
        self.server = TeleopViserServer(host=self.host, port=self.port, verbose=False, allow_share=self.share)
        try:
            if self.server.get_port() != self.port:
                raise ServeError(f"port {self.port} on {self.host} is in use: stop the other server or pass --port N")
            if self.zenoh_args is not None and not getattr(self.zenoh_args, "no_zenoh", False):
                from app.live.zenoh_bridge import ZenohBridge

                self.bridge = ZenohBridge.from_args(self.zenoh_args, self.app.loop, self.app.mailbox, self.app.rejects)
                self.bridge.start()
            self.ui = TeleopUI(self.server, self.app, bridge=self.bridge)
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


def serve(args) -> int:
    """Run the live app until SIGINT or SIGTERM; 0 on a clean stop."""
    settings = LiveSettings(
        terrain=args.terrain, config=args.config, seed=args.seed, model_errors=not args.no_model_errors
    )
    live = LiveServer(settings, args.host, args.port, args.share, zenoh_args=args, record_dir=args.record)
    if args.replay is not None:
        info = live.app.start_replay(args.replay)  # a bad file: one line and exit 2, before any port opens
        print(f"biped-teleop: replaying {args.replay} ({info.get('duration_s', 0):.1f} s)", flush=True)
    elif args.record is not None:
        live.app.recording.arm()  # the first tick opens the file
    if args.host not in ("127.0.0.1", "localhost", "::1"):
        print(f"warning: serving on {args.host}: every machine that reaches it can watch and drive the robot",
              file=sys.stderr)  # fmt: skip
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    live.start()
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
