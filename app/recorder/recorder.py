"""Recording a session to MCAP: applied pointers, raw input, robot state, metadata.

A :class:`Recorder` is an observer of ``(session, ControlOutput)``: attach it to
``session.listeners`` (headless) or to the live loop's ``observers`` (it runs on the loop
thread). It writes one MCAP file:

- ``/pointer/left``, ``/pointer/right``: the pointer positions as the controller applied them
  (after validation and workspace clamping), one message whenever one changes, with
  ``log_time`` = that tick's simulation time. This is a pointer track in the documented form,
  so :class:`~app.session.sources.SampleSource` replays it exactly.
- ``/pointer/raw``: what the sources sent, accepted or not, with the reason of a refusal
  (:meth:`Recorder.raw`, called by the live app from any thread); at most
  ``RAW_PER_SOURCE_PER_S`` a second per source, the rest of a flood counted in ``/log``.
- ``/state``: the robot at the control rate (:func:`state_schema` lists the fields).
- ``/log``: events, falls and refusals as ``foxglove.Log`` (Foxglove's Log panel).
- ``/push``: each push the session applied (:mod:`app.session.pushes`), at its start time,
  in full precision: a track's ``/push`` channel, so a recorded push replays bit for bit.
- metadata ``recording`` (robot file hash, the whole :class:`SessionConfig` as JSON, terrain,
  seeds, versions, start time), ``track`` (terrain, as shipped tracks have) and, when the
  file is closed properly, ``end`` (ticks, final state hash).

A recording starts at a session start (simulation time 0, before the first tick): a replay
rebuilds the same session from the metadata and re-applies the pointers, so it reproduces the
run bit for bit. A session recorded from later on (taken over from a replay) brings the
pointers it applied so far (``history``): they are written first, and ``/state`` starts at
the first recorded tick. Chunks are flushed at least every ``flush_s`` seconds of wall clock, so a
killed process leaves a file that replays up to its last chunk. Any write error (full disk,
removed folder) stops the recorder with a :class:`RecordingError` in :attr:`Recorder.error`;
the session goes on.
"""

from __future__ import annotations

import atexit
import collections
import contextlib
import datetime
import json
import logging
import pathlib
import threading
import time
import weakref
from collections.abc import Callable, Sequence
from typing import Any

from mcap.writer import CompressionType, Writer

from app.errors import AppError
from app.recorder.channels import PointerChanges, pointer_text, push_text, register_channels, register_push_channel
from app.recorder.metadata import _version, default_path, recording_metadata
from app.recorder.raw import RawLimit, raw_record
from app.recorder.state import _TF, SCENE_EVERY, StateEncoder
from app.session.loop import Session
from app.session.sources import PointerSample
from controller.output import ControlOutput

log = logging.getLogger("biped.recording")


class RecordingError(AppError):
    """A recording cannot be written (unwritable folder, full disk); the session goes on."""


# ---------------------------------------------------------------------------- the recorder
def _cannot_record(path: pathlib.Path, exc: OSError) -> RecordingError:
    return RecordingError(f"cannot record to {path}: {exc.strerror or exc}; choose a writable folder")


class Recorder:
    """Writes one session to one MCAP file; call it as an observer, :meth:`close` at the end.

    The observer (loop thread) only copies this tick's numbers into a queue; a writer thread
    formats them, writes the MCAP records and flushes a chunk to disk every ``flush_s``
    seconds of wall clock, so the loop never waits for compression or the disk.

    ``Recorder.start(session, folder)`` opens ``folder/session-YYYYmmdd-HHMMSS.mcap`` (or
    ``Recorder(session, path)``) and writes the metadata; the session must not have ticked
    yet. An unwritable folder raises :class:`RecordingError` there. Afterwards nothing
    raises: a write error stops the recorder, sets :attr:`error` and calls
    ``on_error(error)`` once, on the writer thread.
    """

    MAX_QUEUE = 200_000  # messages waiting for the writer (about 15 min at 200 Hz): the disk does not keep up

    def __init__(
        self,
        session: Session,
        path: str | pathlib.Path,
        *,
        flush_s: float = 1.0,
        chunk_size: int = 1024 * 1024,
        clock: Callable[[], float] = time.monotonic,
        on_error: Callable[[RecordingError], None] | None = None,
        note: str = "",
        first: ControlOutput | None = None,
        history: Sequence[PointerSample] | None = None,
    ) -> None:
        # A recording starts with the session: created before its first tick, or (``first``)
        # from the observer call of that first tick, which sees the same thing; or later, given
        # the ``history`` of the pointers the session applied so far (app.recorder.history).
        fresh = session.time == 0.0 and not session.metrics.modes
        first_tick = first is not None and first.t == 0.0 and len(session.metrics.modes) == 1
        if history is None and not (first_tick if first is not None else fresh):
            raise RecordingError(
                f"a recording starts at a session start, but this session is at t = {session.time:.3f} s: "
                "reset the session (or create the recorder with it), then record"
            )
        self.path = pathlib.Path(path)
        self.session = session
        self.flush_s = flush_s
        self.clock = clock
        self.on_error = on_error
        self.error: RecordingError | None = None
        self.closed = False
        self.ticks = 0
        self.end_reason = ""
        self._fell_logged = False
        self._queue: collections.deque = collections.deque()
        self._raw_limit = RawLimit()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._changes = PointerChanges()
        self._pushes = 0  # the session's pushes queued so far
        self._push_channel: int | None = None  # registered at the first push (writer)
        self._last_ns = round(session.time * 1e9)  # the time raw input and logs get before the first tick
        self._written: tuple[int, int, str] = (0, 0, "")  # states, last log time, last state hash (writer)
        self._scene_pointers: dict[str, list[float] | None] = {"l": None, "r": None}
        self._encoder = StateEncoder(session)
        # the session's ticks before the first recorded one (``first`` has run already)
        self._encoder.tick = round(session.time / session.controller.cfg.dt) - (first is not None)
        self._bytes = 0
        self._t_wall0 = clock()
        self._close_lock = threading.Lock()
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = self.path.open("wb")
        except OSError as exc:
            raise _cannot_record(self.path, exc) from None
        try:
            w = self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
            w.start(profile="", library=f"biped-teleop {_version('biped-teleop')}")
            self._ch = register_channels(w, session.sim.names.joints)
            self.metadata = recording_metadata(session, note)
            w.add_metadata("recording", self.metadata)
            track = {
                "generator": "biped-teleop recorder",
                "terrain": self.metadata["terrain"],
                "robot": session.cfg.robot,
            }
            w.add_metadata("track", track)
            w.flush()
            self._bytes = self._file.tell()
        except OSError as exc:
            self._file.close()
            raise _cannot_record(self.path, exc) from None
        if history:  # written first (by the writer thread): the file replays from the session start
            self._queue.append(("history", 0, list(history)))  # (a copy: the caller's list may grow)
        self._queue_pushes(session)  # those applied before (a session taken over from a replay)
        self._thread = threading.Thread(target=self._run, name="biped-recorder", daemon=True)
        _OPEN.add(self)
        self._thread.start()
        log.info("recording to %s", self.path)
        if first is not None:
            self(session, first)

    @classmethod
    def start(cls, session: Session, folder: str | pathlib.Path = "recordings", **kw: Any) -> Recorder:
        """A recorder of ``session`` writing ``folder/session-YYYYmmdd-HHMMSS.mcap``."""
        return cls(session, default_path(folder), **kw)

    # ------------------------------------------------------------------ status (any thread)
    @property
    def bytes_written(self) -> int:
        """Bytes in the file so far (grows at each flush, once a second)."""
        return self._bytes

    @property
    def recording(self) -> bool:
        return not self.closed and self.error is None

    def status(self) -> dict:
        """What a page shows: file name, size, simulated length, error."""
        return {
            "path": str(self.path),
            "name": self.path.name,
            "bytes": self._bytes,
            "seconds": round(self.ticks * self.session.controller.cfg.dt, 3),
            "recording": self.recording,
            "error": None if self.error is None else str(self.error),
        }

    # ------------------------------------------------------------------ input from the live app
    def raw(
        self, side: str, source: str, message: bytes | str | dict, accepted: bool, reason: str | None = None
    ) -> None:
        """A pointer message as ``source`` sent it for ``side`` ("l"/"r" or "left"/"right"),
        whether it was accepted and ``reason`` (why it was refused or clamped). Safe from any
        thread; stamped with the simulation time of the last tick."""
        if not self.recording:
            return
        now = self.clock()
        admitted, left_out = self._raw_limit.admit(source, now)
        self._log_left_out(left_out)
        if admitted:
            self._queue.append(("raw", self._last_ns, (side, source, message, accepted, reason, now)))

    @property
    def raw_dropped(self) -> int:
        """Raw messages not recorded: a source sent more than ``RAW_PER_SOURCE_PER_S`` a second."""
        return self._raw_limit.dropped

    def _log_left_out(self, left_out: list[tuple[str, int]]) -> None:
        for source, n in left_out:
            self._queue.append(("log", self._last_ns, (3, self._raw_limit.text(source, n))))

    # ------------------------------------------------------------------ the observer (loop thread)
    def __call__(self, session: Session, out: ControlOutput) -> None:
        if self.closed or self.error is not None:
            return
        if session is not self.session:
            self.close(reason="the session was replaced (reset or new settings)", wait=False)
            return
        try:
            q = self._queue
            ns = round(out.t * 1e9)
            self._last_ns = ns
            for change in self._changes(session.controller):
                q.append(("pointer", ns, change))
            self._queue_pushes(session)
            q.append(("state", ns, self._encoder.snapshot(session, out)))
            if out.event is not None:
                q.append(("log", ns, (2, f"{out.event}: {out.status}")))
            if out.fell and not self._fell_logged:
                self._fell_logged = True
                reason = session.metrics.fall_reason or session.controller.fall_reason
                q.append(("log", ns, (4, f"fall: {reason}")))
            self.ticks += 1
            if len(q) > self.MAX_QUEUE:
                raise OSError(f"{len(q)} messages wait for the disk: it does not keep up")
        except Exception as exc:  # never out of the observer: the session goes on
            self._fail(exc, out.t)

    def _queue_pushes(self, session: Session) -> None:
        pushes = session.pushes
        while self._pushes < len(pushes):
            p = pushes[self._pushes]
            self._queue.append(("push", round(p.t * 1e9), p))
            self._pushes += 1

    # ------------------------------------------------------------------ the writer thread
    def _run(self) -> None:
        try:
            self._write_loop()
        finally:
            _OPEN.discard(self)

    def _write_loop(self) -> None:
        last_flush = self.clock()
        while True:
            stopping = self._stop.is_set()
            try:
                self._drain()
                if stopping:
                    self._finish()
                    return
                if self.clock() - last_flush >= self.flush_s:
                    self._writer.flush()
                    self._bytes = self._file.tell()
                    last_flush = self.clock()
            except Exception as exc:
                self._fail(exc, self._last_ns * 1e-9)
                return
            self._wake.wait(min(0.02, self.flush_s / 4))
            self._wake.clear()

    def _drain(self) -> None:
        q, w, enc = self._queue, self._writer, self._encoder
        while q:
            kind, ns, item = q.popleft()
            if kind == "state":
                w.add_message(self._ch.state, log_time=ns, data=enc.format(item), publish_time=ns)
                self._written = (self._written[0] + 1, ns, item[-1])
                if item[0] % SCENE_EVERY == 0:
                    w.add_message(
                        self._ch.scene, log_time=ns, data=enc.scene(item, self._scene_pointers), publish_time=ns
                    )
            elif kind == "pointer":
                self._write_pointer(ns, *item)
            elif kind == "log":
                self._log(ns, *item)
            elif kind == "push":
                if self._push_channel is None:
                    self._push_channel = register_push_channel(w)
                w.add_message(self._push_channel, log_time=ns, data=push_text(item).encode(), publish_time=ns)
                fx, fy, fz = item.force
                text = f"({fx:.1f}, {fy:.1f}, {fz:.1f}) N for {item.duration:g} s ({item.impulse:.1f} N s)"
                self._log(ns, 2, f"push: {text}")
            elif kind == "history":
                for x in item:
                    self._write_pointer(round(x.t * 1e9), x.side, list(x.position), x.yaw)
            else:
                self._write_raw(ns, *item)

    def _write_pointer(self, ns: int, side: str, v: list[float], yaw: float | None) -> None:
        self._scene_pointers[side] = v
        data = pointer_text(v, yaw).encode()
        self._writer.add_message(self._ch.pointer[side], log_time=ns, data=data, publish_time=ns)

    def _write_raw(
        self, ns: int, side: str, source: str, message: Any, accepted: bool, reason: Any, wall: float
    ) -> None:
        body = raw_record(side, source, message, accepted, reason, wall - self._t_wall0)
        self._writer.add_message(self._ch.raw, log_time=ns, data=json.dumps(body).encode(), publish_time=ns)
        if not accepted or reason:
            verb = "refused" if not accepted else "clamped"
            self._log(ns, 3, f"{body['side']} pointer from {body['source']} {verb}: {body['reason']}")

    def _log(self, ns: int, level: int, message: str) -> None:
        body = {
            "timestamp": {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000},
            "level": level,
            "message": message,
            "name": "biped-teleop",
            "file": "",
            "line": 0,
        }
        self._writer.add_message(self._ch.log, log_time=ns, data=json.dumps(body).encode(), publish_time=ns)

    def _finish(self) -> None:
        dt = self.session.controller.cfg.dt
        ticks, last_ns, sha = self._written
        end = {
            "end_time": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "reason": self.end_reason,
            "ticks": str(ticks),
            "duration_s": repr(round(ticks * dt, 6)),
            "final_time_s": repr(round(last_ns * 1e-9 + dt, 6)) if ticks else "0.0",
            "final_state_sha256": sha,  # after the last tick written, whichever thread closed
            "steps": str(self.session.metrics.steps),
            "fell": _TF[self.session.metrics.fell],
        }
        self._writer.add_metadata("end", end)
        self._writer.finish()
        self._file.flush()
        self._bytes = self._file.tell()
        self._file.close()

    def _fail(self, exc: BaseException, t: float) -> None:
        if self.error is not None:
            return
        reason = getattr(exc, "strerror", None) or str(exc) or exc.__class__.__name__
        self.error = RecordingError(
            f"recording {self.path} stopped at t = {t:.2f} s: {reason}; the session goes on "
            f"(the file replays up to its last flushed chunk; free space or record to another folder)"
        )
        self.end_reason = "error"
        self._queue.clear()
        log.error("%s", self.error)
        if threading.current_thread() is self._thread:
            with contextlib.suppress(OSError):
                self._file.close()
        else:
            self._stop.set()
            self._wake.set()
        if self.on_error is not None:
            try:
                self.on_error(self.error)
            except Exception:
                log.exception("the recorder's on_error callback failed")

    # ------------------------------------------------------------------ the end
    def close(self, reason: str = "closed", wait: bool = True, timeout: float = 10.0) -> None:
        """Finish the file (summary, index, footer); safe to call twice and from any thread.
        ``wait``: until the writer has finished it (a few ms; ``False`` on the loop thread
        if that matters: the writer finishes on its own)."""
        with self._close_lock:
            first = not self.closed
            if first:
                self.closed = True
                if self.error is None:
                    self.end_reason = reason
                self._log_left_out(self._raw_limit.close())  # the last second's flood, said before the file ends
                self._stop.set()
                self._wake.set()
        if wait and threading.current_thread() is not self._thread:
            self._thread.join(timeout)
        if first and self.error is None:
            log.info("recording %s closed (%s): %d ticks", self.path, reason, self.ticks)


_OPEN: weakref.WeakSet[Recorder] = weakref.WeakSet()


@atexit.register
def _close_open_recorders() -> None:
    """An interpreter that exits (Ctrl-C included) finishes its recordings properly."""
    for r in list(_OPEN):
        r.close(reason="the program exited")
