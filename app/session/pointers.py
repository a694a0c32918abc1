"""Pointer messages: validation of what devices, the browser or a track send.

A pointer message is ``{"position": [x, y, z]}`` in the world frame, metres: the sole
centre the operator asks for. Anything else (not JSON, no position, not three finite
numbers, absurdly far away) is rejected with a reason, counted, and never reaches the
controller; the robot keeps the last good position.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

MAX_ABS_COORDINATE = 100.0  # [m]: beyond this a pointer is a broken device, not a target
CHANNEL = {"l": "/pointer/left", "r": "/pointer/right"}
SIDE_OF_CHANNEL = {v: k for k, v in CHANNEL.items()}


class InvalidPointer(ValueError):
    """A pointer message that cannot be used; ``str()`` says why."""


def parse_position(payload: bytes | str | dict) -> np.ndarray:
    """The position of a pointer message, or :class:`InvalidPointer` saying what is wrong."""
    if isinstance(payload, bytes | str):
        try:
            payload = json.loads(payload)
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise InvalidPointer(f'not JSON ({exc.__class__.__name__}): send {{"position": [x, y, z]}}') from None
    if not isinstance(payload, dict) or "position" not in payload:
        raise InvalidPointer('no "position" field: send {"position": [x, y, z]}')
    pos = payload["position"]
    if not isinstance(pos, list | tuple) or len(pos) != 3:
        raise InvalidPointer(f'"position" must be a list of three numbers, got {pos!r:.60}')
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in pos):
        raise InvalidPointer(f'"position" must hold numbers, got {pos!r:.60}')
    if not all(math.isfinite(v) for v in pos):
        raise InvalidPointer(f'"position" must be finite, got {pos!r:.60}')
    if max(abs(v) for v in pos) > MAX_ABS_COORDINATE:
        raise InvalidPointer(f'"position" {pos!r:.60} is more than {MAX_ABS_COORDINATE:g} m from the origin')
    return np.array(pos, dtype=float)


@dataclass
class RejectCounter:
    """Counts rejected messages by reason and keeps the last few for display."""

    counts: Counter = field(default_factory=Counter)
    last: list[str] = field(default_factory=list)

    def add(self, source: str, reason: str) -> None:
        self.counts[source] += 1
        self.last = [*self.last[-9:], f"{source}: {reason}"]

    @property
    def total(self) -> int:
        return sum(self.counts.values())
