"""Pointer sources: what tells the session where the operator wants each foot.

Anything with ``poll(t) -> {"l": position, "r": position}`` is a :class:`PointerSource`;
the session calls it once a control period, on simulation time. A replayed track is a
:class:`SampleSource`; the live server's browser gizmos and Zenoh devices feed a mailbox
source (``app.live``). Positions are sole centres in the world frame [m], already validated.

Headings are optional and separate, so every source that only knows positions works
unchanged: a source may also have ``poll_yaw(t) -> {"l": yaw, "r": yaw}`` [rad, world
frame, about z], each side's yaw at time ``t`` (a side left out, or None, asks for no
heading: the foot keeps its own). The session calls it right after ``poll`` when the
source has it and passes both to ``Controller.set_pointer(side, position, yaw)``.

Pushes likewise: a source may have ``poll_pushes(t) -> [Push]``, the pushes that start at
``t`` (:mod:`app.session.pushes`); the session applies each from that tick on.
"""

from __future__ import annotations

import bisect
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from app.session.ordering import Refusal, StreamOrder
from app.session.pointers import SIDE_NAME, PointerMessage, RejectCounter, Workspace
from app.session.pushes import Push

SIDES = ("l", "r")
# A sample stamped t applies at the tick whose clock reads t within this [s]: log times are
# whole nanoseconds, the simulation clock a float sum of 1 ms steps (both far below a 5 ms tick).
TIME_TOLERANCE_S = 1e-6


class PointerSource(Protocol):
    def poll(self, t: float) -> dict[str, np.ndarray]:
        """Each side's latest pointer position at simulation time ``t`` [s]; a side that
        has not been seen yet is left out."""
        ...


@dataclass(frozen=True)
class PointerSample:
    """One pointer position of one side at simulation time ``t`` [s]."""

    t: float  # [s]
    side: str  # "l" or "r"
    position: tuple[float, float, float]
    yaw: float | None = None  # heading asked for the foot [rad]; None: none asked


class SampleSource:
    """Replays timed samples on simulation time: ``poll(t)`` gives each side's latest position,
    ``poll_yaw(t)`` the yaw of that same sample (None when it carries none), ``poll_pushes(t)``
    each push once, at the first poll at or after its start time."""

    def __init__(self, samples: Sequence[PointerSample], pushes: Sequence[Push] = ()) -> None:
        self.pushes = sorted(pushes, key=lambda p: p.t)
        self._next_push = 0
        self.samples = {s: [x for x in samples if x.side == s] for s in SIDES}
        self.times = {s: [x.t for x in self.samples[s]] for s in SIDES}
        self.pos = {s: [np.array(x.position) for x in self.samples[s]] for s in SIDES}
        self.yaw = {s: [x.yaw for x in self.samples[s]] for s in SIDES}
        self.duration = max([x.t for x in samples] + [p.t + p.duration for p in self.pushes], default=0.0)
        self.polled: float | None = None  # the time of the last poll [s]

    def _latest(self, side: str, t: float) -> int:
        return bisect.bisect_right(self.times[side], t + TIME_TOLERANCE_S) - 1

    def applied(self) -> list[PointerSample]:
        """The samples that have taken effect: up to the last :meth:`poll`, in time order."""
        if self.polled is None:
            return []
        done = [x for s in SIDES for x in self.samples[s][: self._latest(s, self.polled) + 1]]
        return sorted(done, key=lambda x: x.t)

    def poll(self, t: float) -> dict[str, np.ndarray]:
        self.polled = t
        out = {}
        for side in SIDES:
            i = self._latest(side, t)
            if i >= 0:
                out[side] = self.pos[side][i]
        return out

    def poll_yaw(self, t: float) -> dict[str, float | None]:
        out = {}
        for side in SIDES:
            i = self._latest(side, t)
            if i >= 0:
                out[side] = self.yaw[side][i]
        return out

    def poll_pushes(self, t: float) -> list[Push]:
        """The pushes whose start time has come since the last call (each given once)."""
        start = self._next_push
        while self._next_push < len(self.pushes) and self.pushes[self._next_push].t <= t + TIME_TOLERANCE_S:
            self._next_push += 1
        return self.pushes[start : self._next_push]


@dataclass
class Feed:
    """One side's latest accepted target from its current owner."""

    position: np.ndarray
    yaw: float | None
    source: str
    received: float  # mailbox clock [s]


class PointerMailbox:
    """The live pointer source: producers on other threads (browser gizmos, Zenoh devices)
    ``offer`` validated positions; the loop ``poll``s the latest of each side's owner.

    Each side has one owner at a time, named like ``"browser"`` or ``"device:NAME"``. A
    sample from another producer is refused (and counted) unless the side is free to take:
    a producer takes a side with :meth:`claim`, or automatically when ``auto_claim`` is set
    and the owner has sent nothing for ``stale_s``. No sample for ``stale_s`` holds the last
    target (the foot stays where it was asked to be) and :meth:`status` says "stale".
    A sample older (by ``seq`` or ``stamp``) than the newest its producer had applied for
    that side is refused (:class:`~app.session.ordering.StreamOrder`).
    ``clock`` is the wall clock here: it only judges staleness, never the simulation;
    ``wall_clock`` (Unix time) judges stamps from the future.
    """

    def __init__(
        self,
        clock: Callable[[], float],
        rejects: RejectCounter | None = None,
        workspace: Workspace | None = None,
        stale_s: float = 0.2,
        on_raw: Callable[[str, str, object, bool, str | None], None] | None = None,
        wall_clock: Callable[[], float] = time.time,
    ) -> None:
        self.clock = clock
        self.on_raw = on_raw  # (side, source, message, accepted, reason): every offer, for a recorder
        self.rejects = rejects or RejectCounter()
        self.workspace = workspace or Workspace()
        self.stale_s = stale_s
        self.centre = np.zeros(2)  # midpoint of the soles, updated by the loop
        self._lock = threading.Lock()
        self._owner: dict[str, str] = {s: "browser" for s in SIDES}
        self._feed: dict[str, Feed | None] = {s: None for s in SIDES}
        self._pushes: list[tuple[Push, str]] = []  # offered, not yet polled: (push, source)
        self._order = StreamOrder(wall_clock)

    def owner(self, side: str) -> str:
        with self._lock:
            return self._owner[side]

    def claim(self, side: str, source: str) -> None:
        """``source`` drives ``side`` from now on; the target stays where it was."""
        with self._lock:
            self._owner[side] = source

    def offer(self, side: str, msg: PointerMessage, source: str, auto_claim: bool = False) -> bool:
        """Offer a validated message for ``side``; returns whether it became the target.
        A position outside the workspace is clamped onto it and counted."""
        pos, clamped = self.workspace.clamp(msg.position, self.centre)
        now = self.clock()
        with self._lock:
            refusal = self._order.check(side, source, msg, now)
            owner, feed = self._owner[side], self._feed[side]
            if refusal is None and owner != source:
                idle = feed is None or feed.source != owner or now - feed.received > self.stale_s
                if auto_claim and idle:
                    self._owner[side] = source
                else:
                    refusal = Refusal("not the owner", f"{SIDE_NAME[side]} foot is driven by {owner}")
            if refusal is None:
                self._feed[side] = Feed(pos, msg.yaw, source, now)
                self._order.applied(side, source, msg, now)
        if self.on_raw is not None:
            self.on_raw(side, source, {"position": msg.position.tolist(), "yaw": msg.yaw}, refusal is None,
                        None if refusal is None else refusal.reason)  # fmt: skip
        if refusal is not None:
            self.rejects.add(source, refusal.reason, kind=refusal.kind)
            return False
        if clamped:
            self.rejects.add(source, f"{SIDE_NAME[side]} pointer {np.round(msg.position, 3).tolist()} outside the "
                             f"workspace, clamped", kind="outside workspace (clamped)")  # fmt: skip
        return True

    def offer_push(self, push: Push, source: str) -> None:
        """A validated push from ``source`` (the page, a device): applied from the next tick."""
        with self._lock:
            self._pushes.append((push, source))

    def poll_pushes(self, t: float) -> list[Push]:
        """The pushes offered since the last poll, each starting at ``t`` [s]."""
        with self._lock:
            offered, self._pushes = self._pushes, []
        return [Push(p.force, p.duration, t) for p, _ in offered]

    def restart_order(self, source: str) -> None:
        """``source`` starts its ``seq`` (and clock) again: a device that reconnected or restarted."""
        with self._lock:
            self._order.forget(source)

    def refuse(self, side: str, source: str, message: object, reason: str, kind: str | None = None) -> None:
        """Count (and pass on to ``on_raw``) a message refused before it reached :meth:`offer`."""
        self.rejects.add(source, reason, kind)
        if self.on_raw is not None:
            self.on_raw(side, source, message, False, reason)

    def clear(self) -> None:
        """Forget every target and every push not yet applied (after a reset): the feet hold
        until a producer moves, and a push pressed before the reset never reaches the new robot."""
        with self._lock:
            self._feed = {s: None for s in SIDES}
            self._pushes = []

    def poll(self, t: float) -> dict[str, np.ndarray]:
        with self._lock:
            return {s: f.position for s, f in self._feed.items() if f is not None}

    def target(self, side: str) -> np.ndarray | None:
        """The latest accepted position for ``side`` (None before the first) [m]."""
        with self._lock:
            f = self._feed[side]
            return None if f is None else f.position.copy()

    def poll_yaw(self, t: float) -> dict[str, float | None]:
        """Per side the heading sent with the latest target (None: none asked) [rad]."""
        with self._lock:
            return {s: f.yaw for s, f in self._feed.items() if f is not None}

    def status(self) -> dict[str, dict]:
        """Per side: owner, position, yaw, age [s] of the last accepted sample, stale."""
        now = self.clock()
        with self._lock:
            out = {}
            for s in SIDES:
                f = self._feed[s]
                age = None if f is None else now - f.received
                out[SIDE_NAME[s]] = {
                    "source": self._owner[s],
                    "position": None if f is None else [round(float(v), 4) for v in f.position],
                    "yaw": None if f is None else f.yaw,
                    "age_s": None if age is None else round(age, 3),
                    "stale": age is None or age > self.stale_s,
                }
            return out
