"""Pointer messages: validation of what devices, the browser or a track send.

A pointer message is ``{"position": [x, y, z]}`` in the world frame, metres: the sole
centre the operator asks for, with optional ``"yaw"`` [rad] (the foot's heading),
``"seq"`` (an integer 0 .. 2**53 - 1) and ``"stamp"`` (the sender's clock [s], 0 .. 1e10).
Anything else (not JSON, too large, no position, not three finite numbers, absurdly far
away, a seq or stamp out of range) is rejected with a reason, counted, and never reaches
the controller; the robot keeps the last good position. A live source also clamps a good
position into the :class:`Workspace` around the robot and refuses a sample older than the
newest it applied (:mod:`app.session.ordering`).
"""

from __future__ import annotations

import json
import math
import threading
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

MAX_ABS_COORDINATE = 100.0  # [m]: beyond this a pointer is a broken device, not a target
MAX_PAYLOAD_BYTES = 4096  # a pointer message is about 60 bytes; anything this large is garbage
MAX_SEQ = 2**53 - 1  # the largest integer a JSON number carries exactly (JavaScript's Number)
MAX_STAMP_S = 1e10  # [s] the year 2286 in Unix time: a larger stamp is not seconds (milliseconds?)
MAX_SOURCES = 256  # producers counted one by one (a flood of names must not grow memory)
CHANNEL = {"l": "/pointer/left", "r": "/pointer/right"}
SIDE_OF_CHANNEL = {v: k for k, v in CHANNEL.items()}
SIDE_NAME = {"l": "left", "r": "right"}
SIDE_OF_NAME = {v: k for k, v in SIDE_NAME.items()}

POINTER_SCHEMA: dict = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "Pointer",
    "description": "Where the operator wants one sole centre, world frame (x forward, y left, z up) [m].",
    "type": "object",
    "properties": {
        "position": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
        "yaw": {"type": "number", "description": "heading of the foot about z [rad]"},
        "seq": {
            "type": "integer",
            "minimum": 0,
            "maximum": MAX_SEQ,
            "description": "sender's sequence number, counting up: a sample older than the newest applied is refused",
        },
        "stamp": {
            "type": "number",
            "minimum": 0,
            "exclusiveMaximum": MAX_STAMP_S,
            "description": "sender's clock [s]: Unix time for a latency on the page, else any clock counting up",
        },
    },
    "required": ["position"],
}


class InvalidPointer(ValueError):
    """A pointer message that cannot be used; ``str()`` says why."""


@dataclass(frozen=True)
class PointerMessage:
    """A validated pointer message."""

    position: np.ndarray  # [m], world frame
    yaw: float | None = None  # [rad]
    seq: int | None = None
    stamp: float | None = None  # sender's clock [s]


def _number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def parse_pointer(payload: bytes | str | dict) -> PointerMessage:
    """The validated content of a pointer message, or :class:`InvalidPointer` saying what is wrong."""
    if isinstance(payload, bytes | str):
        if len(payload) > MAX_PAYLOAD_BYTES:
            raise InvalidPointer(f"message of {len(payload)} bytes, over {MAX_PAYLOAD_BYTES}: send one small object")
        try:
            payload = json.loads(payload)
        except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
            raise InvalidPointer(f'not JSON ({exc.__class__.__name__}): send {{"position": [x, y, z]}}') from None
    if not isinstance(payload, dict) or "position" not in payload:
        raise InvalidPointer('no "position" field: send {"position": [x, y, z]}')
    pos = payload["position"]
    if not isinstance(pos, list | tuple) or len(pos) != 3:
        raise InvalidPointer(f'"position" must be a list of three numbers, got {pos!r:.60}')
    if not all(_number(v) for v in pos):
        raise InvalidPointer(f'"position" must hold numbers, got {pos!r:.60}')
    if not all(math.isfinite(v) for v in pos):
        raise InvalidPointer(f'"position" must be finite, got {pos!r:.60}')
    if max(abs(v) for v in pos) > MAX_ABS_COORDINATE:
        raise InvalidPointer(f'"position" {pos!r:.60} is more than {MAX_ABS_COORDINATE:g} m from the origin')
    yaw, seq, stamp = payload.get("yaw"), payload.get("seq"), payload.get("stamp")
    if yaw is not None and not (_number(yaw) and math.isfinite(yaw)):
        raise InvalidPointer(f'"yaw" must be a finite number of radians, got {yaw!r:.40}')
    if seq is not None and not (isinstance(seq, int) and not isinstance(seq, bool)):
        raise InvalidPointer(f'"seq" must be an integer, got {seq!r:.40}')
    if seq is not None and not 0 <= seq <= MAX_SEQ:
        raise InvalidPointer(f'"seq" out of range: {str(seq)[:40]} (count up from 0, below 2**53)')
    if stamp is not None and not (_number(stamp) and math.isfinite(stamp)):
        raise InvalidPointer(f'"stamp" must be a finite number of seconds, got {stamp!r:.40}')
    if stamp is not None and not 0 <= stamp < MAX_STAMP_S:
        raise InvalidPointer(f'"stamp" out of range: {stamp:.6g} (seconds from 0 to 1e10: Unix time, not milliseconds)')
    return PointerMessage(
        np.array(pos, dtype=float), None if yaw is None else float(yaw), seq, None if stamp is None else float(stamp)
    )


_KINDS = (  # (start of parse_pointer's reason, the fixed kind it is counted under)
    ("message of", "too large"),
    ("not JSON", "not JSON"),
    ('no "position"', "no position"),
    ('"position" must be a list', "position not a list of 3"),
    ('"position" must hold numbers', "position not numbers"),
    ('"position" must be finite', "position not finite"),
    ('"yaw"', "bad yaw"),
    ('"seq" out of range', "absurd seq"),
    ('"stamp" out of range', "absurd stamp"),
    ('"seq"', "bad seq"),
    ('"stamp"', "bad stamp"),
)


def kind_of(reason: str, kinds: tuple[tuple[str, str], ...], default: str) -> str:
    """The fixed kind of the first ``(start, kind)`` of ``kinds`` whose start begins
    ``reason``, else ``default`` (a reason's text holds the message's content, which must not
    become a counter key)."""
    return next((kind for start, kind in kinds if reason.startswith(start)), default)


def reason_kind(reason: str) -> str:
    """A fixed, short kind for one of :func:`parse_pointer`'s reasons."""
    far = reason.startswith('"position"') and "from the origin" in reason
    return kind_of(reason, _KINDS, "position too far" if far else "invalid")


def parse_position(payload: bytes | str | dict) -> np.ndarray:
    """The position of a pointer message, or :class:`InvalidPointer` saying what is wrong."""
    return parse_pointer(payload).position


@dataclass(frozen=True)
class Workspace:
    """Where a live pointer may be, relative to the midpoint of the soles [m]: ``reach``
    horizontally (a box), from ``z_min`` to ``z_max`` above the ground. A pointer outside is
    clamped onto it (and counted); the controller's own reach rule then does the rest."""

    reach: float = 1.2
    z_min: float = -0.15
    z_max: float = 1.2

    def clamp(self, p: np.ndarray, centre: np.ndarray) -> tuple[np.ndarray, bool]:
        lo = np.array([centre[0] - self.reach, centre[1] - self.reach, self.z_min])
        hi = np.array([centre[0] + self.reach, centre[1] + self.reach, self.z_max])
        q = np.minimum(np.maximum(p, lo), hi)
        return q, bool((q != p).any())


@dataclass
class RejectCounter:
    """Counts refused (or clamped) messages by reason, thread-safe; keeps the last few for
    display and logs each reason at most once per ``log_every`` seconds of ``clock``."""

    counts: Counter = field(default_factory=Counter)
    per_source: dict[str, Counter] = field(default_factory=dict)  # the same counts, by source (MAX_SOURCES)
    last: list[str] = field(default_factory=list)
    log: Callable[[str], None] | None = None
    clock: Callable[[], float] | None = None
    log_every: float = 1.0
    quiet: frozenset[str] = frozenset({"superseded"})  # kinds counted but not logged (the link's doing)
    _logged: dict[str, float] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def add(self, source: str, reason: str, kind: str | None = None) -> None:
        """Count one refusal from ``source``; ``kind`` groups reasons (default: the text
        before any colon, e.g. "not JSON")."""
        kind = kind or reason.split(":")[0].split("(")[0].strip()
        with self._lock:
            self.counts[kind] += 1
            mine = self.per_source.get(source)
            if mine is None and len(self.per_source) < MAX_SOURCES:
                mine = self.per_source[source] = Counter()
            if mine is not None:
                mine[kind] += 1
            self.last = [*self.last[-9:], f"{source}: {reason}"]
            if self.log is None or self.clock is None or kind in self.quiet:
                return
            now = self.clock()
            if now - self._logged.get(kind, -math.inf) < self.log_every:
                return
            self._logged[kind] = now
        self.log(f"rejected pointer from {source}: {reason} ({self.counts[kind]} so far)")

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def by_reason(self) -> dict[str, int]:
        with self._lock:
            return dict(self.counts)

    def of_source(self, source: str) -> dict[str, int]:
        """The counts by reason of one ``source`` (empty for a source beyond ``MAX_SOURCES``)."""
        with self._lock:
            return dict(self.per_source.get(source, {}))
