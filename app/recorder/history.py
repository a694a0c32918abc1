"""The pointers a session has applied, kept so that a session taken over from a replay can be
recorded from its start.

A recording starts at a session start, so that it replays exactly. A session taken over
from a replay did start at t = 0, from the replay's file: its whole input is the replayed
samples up to the take-over (:meth:`~app.session.sources.SampleSource.applied`) and the
pointers the controller applied since. :class:`AppliedPointers` keeps the second part, as the
recorder would have written it, and the recorder writes both first (``Recorder(history=)``).
"""

from __future__ import annotations

from collections.abc import Sequence

from app.errors import AppError
from app.recorder.channels import PointerChanges
from app.session.loop import Session
from app.session.sources import PointerSample
from controller.output import ControlOutput


class HistoryTooLong(AppError):
    """More pointer changes than :attr:`AppliedPointers.limit`: the history is no longer kept,
    and the session can only be recorded from a restart."""


class AppliedPointers:
    """An observer of one session (``(session, out)`` each tick) that keeps, after ``before``,
    a sample whenever a side's applied pointer (position or yaw) changes, stamped with the
    tick's time, like the recorder's ``/pointer`` channels. Past ``limit`` samples (about 20
    minutes of both feet dragged without a pause) it stops keeping them: :attr:`samples`
    then raises :class:`HistoryTooLong`."""

    def __init__(self, session: Session, before: Sequence[PointerSample] = (), limit: int = 500_000) -> None:
        self.session = session
        self.limit = limit
        self._samples: list[PointerSample] | None = list(before)
        self._changes = PointerChanges()

    @property
    def too_long(self) -> bool:
        return self._samples is None

    @property
    def samples(self) -> list[PointerSample]:
        """The samples so far (the list this keeps growing: copy it to keep it)."""
        if self._samples is None:
            raise HistoryTooLong(
                f"more than {self.limit} pointer changes since the session started; Record restarts the robot"
            )
        return self._samples

    def __call__(self, session: Session, out: ControlOutput) -> None:
        if session is not self.session or self._samples is None:
            return
        for side, v, yaw in self._changes(session.controller):
            self._samples.append(PointerSample(out.t, side, tuple(v), yaw))
        if len(self._samples) > self.limit:
            self._samples = None
