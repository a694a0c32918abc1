"""The live app's recording switch: one observer that records every session from its start,
one file per session (Record / Stop in the page, ``serve --record``)."""

from __future__ import annotations

import contextlib
import pathlib
from collections.abc import Callable, Sequence
from typing import Any

from app.recorder.metadata import default_path
from app.recorder.recorder import Recorder, RecordingError
from app.session.loop import Session
from app.session.sources import PointerSample
from controller.output import ControlOutput


class Recording:
    """The live app's recording switch: one observer for ``loop.observers`` that keeps
    recording across resets, one file per session.

    :meth:`arm` (the Record button, or ``serve --record DIR`` before the loop starts): the
    next session start (a tick at t = 0: right after a reset, or the very first tick) opens
    ``folder/session-YYYYmmdd-HHMMSS.mcap``; :meth:`start` records a session at once (one that
    has not ticked yet, or one with the history of its pointers). While on, every new session
    (reset, new settings) closes the file and opens the next. :meth:`stop` (the Stop button)
    closes it. :meth:`raw` forwards the sources' messages. Nothing here raises into the loop:
    an error ends up in :meth:`status` and ``on_error``.
    """

    def __init__(
        self,
        folder: str | pathlib.Path = "recordings",
        on_error: Callable[[RecordingError], None] | None = None,
        on_file: Callable[[pathlib.Path], None] | None = None,
        **recorder_kw: Any,
    ) -> None:
        self.folder = pathlib.Path(folder)
        self.on_error = on_error
        self.on_file = on_file
        self.recorder_kw = recorder_kw
        self.armed = False
        self.recorder: Recorder | None = None
        self.error: RecordingError | None = None
        self.files: list[pathlib.Path] = []

    def arm(self) -> None:
        """Record from the next session start on (reset the session to begin now)."""
        self.error = None
        self.armed = True

    def start(self, session: Session, history: Sequence[PointerSample] | None = None, note: str = "") -> Recorder:
        """Record ``session`` now: one that has not ticked yet, or one that has, given the
        ``history`` of the pointers it applied (:mod:`app.recorder.history`). Raises
        :class:`RecordingError` if the folder is not writable."""
        self.arm()
        if self.recorder is not None:  # one file at a time
            self.recorder.close(reason="a new recording started", wait=False)
        return self._open(session, None, history=history, note=note)

    def stop(self, wait: bool = True) -> pathlib.Path | None:
        """Stop recording; the finished file's path (None if nothing was recorded)."""
        self.armed = False
        rec, self.recorder = self.recorder, None
        if rec is None:
            return None
        rec.close(wait=wait)
        return rec.path

    def raw(self, side: str, source: str, message: Any, accepted: bool, reason: str | None = None) -> None:
        rec = self.recorder
        if rec is not None:
            rec.raw(side, source, message, accepted, reason)

    def status(self) -> dict:
        rec = self.recorder
        if rec is not None:
            return {**rec.status(), "armed": self.armed}
        err = None if self.error is None else str(self.error)
        return {"recording": False, "armed": self.armed, "path": None, "name": None, "bytes": 0, "error": err}

    def _open(self, session: Session, first: ControlOutput | None, **kw: Any) -> Recorder:
        def failed(e: RecordingError) -> None:
            self.error = e
            self.armed = False
            if self.on_error is not None:
                self.on_error(e)

        try:
            rec = Recorder(session, default_path(self.folder), on_error=failed, first=first, **self.recorder_kw, **kw)
        except RecordingError as e:
            failed(e)
            raise
        self.recorder = rec
        self.files.append(rec.path)
        if self.on_file is not None:
            self.on_file(rec.path)
        return rec

    def __call__(self, session: Session, out: ControlOutput) -> None:
        rec = self.recorder
        if rec is not None and rec.session is session:
            rec(session, out)
            return
        if rec is not None:  # a new session: this file ends here
            rec.close(reason="the session was replaced (reset or new settings)", wait=False)
            self.recorder = None
        if self.armed and out.t == 0.0:
            with contextlib.suppress(RecordingError):  # reported through on_error and status()
                self._open(session, out)
