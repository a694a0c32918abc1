"""The live app: what every live producer talks to.

:class:`LiveApp` holds one :class:`PointerMailbox` (browser gizmos, Zenoh devices), one
:class:`LiveLoop` that owns the session, the recording, and the settings a reset rebuilds
the session from. Its methods are thread-safe: they hand commands to the loop, which runs
them between ticks. It knows no web page and no transport (:mod:`app.live.page_api` is the
page's door into it; :mod:`app.live.server` wires both).
"""

from __future__ import annotations

import contextlib
import logging
import pathlib
import time
from collections.abc import Callable

from app.live.runner import LiveLoop
from app.live.settings import SPEEDS, LiveSettings
from app.paths import resolve_track, user_recordings
from app.recorder.history import AppliedPointers, HistoryTooLong
from app.recorder.recorder import RecordingError
from app.recorder.switch import Recording
from app.replay.loading import load_recording
from app.session.loop import Session
from app.session.pointers import PointerMessage, RejectCounter
from app.session.sources import PointerMailbox
from controller.output import ControlOutput

log = logging.getLogger("biped.serve")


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
        """Rebuild the robot from ``settings`` (default: the current ones), live, between ticks;
        :class:`~app.errors.UnknownChoiceError` for settings outside the choices."""
        if settings is not None:
            settings.check()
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
        robot = self.settings.robot  # the page draws this robot: a file for another one is refused
        cfg, source, info = load_recording(resolve_track(path, robot), robot=robot)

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
        """Replay speed, 0.25x to 4x (a live session always runs at 1x); :class:`ValueError`
        outside that range (refused, not clamped)."""
        if isinstance(speed, bool) or not isinstance(speed, int | float) or not SPEEDS[0] <= speed <= SPEEDS[1]:
            raise ValueError(f"a replay speed is {SPEEDS[0]:g}x to {SPEEDS[1]:g}x, not {speed!r}")  # (NaN too)
        speed = float(speed)

        def command(loop: LiveLoop) -> None:
            loop.speed = speed if self.replay is not None else 1.0

        self.loop.submit(command)

    def set_paused(self, paused: bool) -> None:
        def command(loop: LiveLoop) -> None:
            loop.paused = paused

        self.loop.submit(command)
