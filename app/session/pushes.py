"""Pushes: an external force on the robot's floating base (its torso or pelvis) for a while.

A push message is ``{"force": [fx, fy, fz], "duration": s}``: a force in the world frame
[N], applied at the base body's centre of mass from the tick that receives it for
``duration`` seconds (MuJoCo's ``xfrc_applied``). Its impulse is ``|force| * duration``
[N s]. The page's Push control, the Zenoh key ``PREFIX/push`` and a track's ``/push``
channel all give pushes in this form; a recording keeps the pushes as the session applied
them (with their simulation time), so a recorded push replays bit for bit.

Anything else (not JSON, too large, not three finite numbers, a force or a duration beyond
what a person or a test would apply) is refused with a reason, as a pointer message is.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from app.session.pointers import kind_of

MAX_FORCE_N = 2000.0  # about three times the paper's robot's weight: beyond it a message is broken
MAX_DURATION_S = 2.0
MAX_PAYLOAD_BYTES = 1024
PUSH_TOPIC = "/push"

PUSH_SCHEMA: dict = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "Push",
    "description": "An external force on the robot's floating base, world frame (x forward, y left, z up).",
    "type": "object",
    "properties": {
        "force": {
            "type": "array",
            "items": {"type": "number"},
            "minItems": 3,
            "maxItems": 3,
            "description": f"[N], |force| <= {MAX_FORCE_N:g}",
        },
        "duration": {"type": "number", "exclusiveMinimum": 0, "maximum": MAX_DURATION_S, "description": "[s]"},
    },
    "required": ["force", "duration"],
}


class InvalidPush(ValueError):
    """A push message that cannot be used; ``str()`` says why."""


@dataclass(frozen=True)
class Push:
    """A force [N] (world frame) on the base for ``duration`` [s] from simulation time ``t``."""

    force: tuple[float, float, float]
    duration: float
    t: float = 0.0

    @property
    def impulse(self) -> float:
        """``|force| * duration`` [N s]."""
        return math.hypot(*self.force) * self.duration

    def active(self, t: float) -> bool:
        """Whether the push acts at simulation time ``t`` (from ``t`` for ``duration``)."""
        return self.t - 1e-9 <= t < self.t + self.duration - 1e-9

    def to_json(self) -> bytes:
        return json.dumps({"force": [round(f, 6) for f in self.force], "duration": round(self.duration, 6)}).encode()


def parse_push(payload: bytes | str | dict, t: float = 0.0) -> Push:
    """The validated push of a message, starting at ``t`` [s], or :class:`InvalidPush`."""
    if isinstance(payload, bytes | str):
        if len(payload) > MAX_PAYLOAD_BYTES:
            raise InvalidPush(f"message of {len(payload)} bytes, over {MAX_PAYLOAD_BYTES}: send one small object")
        try:
            payload = json.loads(payload)
        except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
            kind = exc.__class__.__name__
            raise InvalidPush(f'not JSON ({kind}): send {{"force": [fx, fy, fz], "duration": s}}') from None
    if not isinstance(payload, dict) or "force" not in payload or "duration" not in payload:
        raise InvalidPush('a push needs "force" [N] and "duration" [s]: send {"force": [fx, fy, fz], "duration": s}')
    force, duration = payload["force"], payload["duration"]
    numbers = isinstance(force, list | tuple) and len(force) == 3
    numbers = numbers and all(isinstance(v, int | float) and not isinstance(v, bool) for v in force)
    if not numbers or not all(math.isfinite(v) for v in force):
        raise InvalidPush(f'"force" must be three finite numbers [N], got {force!r:.60}')
    if math.hypot(*force) > MAX_FORCE_N:
        raise InvalidPush(f'"force" of {math.hypot(*force):.0f} N, over {MAX_FORCE_N:g} N')
    if isinstance(duration, bool) or not isinstance(duration, int | float) or not math.isfinite(duration):
        raise InvalidPush(f'"duration" must be a number of seconds, got {duration!r:.30}')
    if not 0.0 < duration <= MAX_DURATION_S:
        raise InvalidPush(f'"duration" must be in (0, {MAX_DURATION_S:g}] s, got {duration:g}')
    return Push((float(force[0]), float(force[1]), float(force[2])), float(duration), t)


_KINDS = (  # (start of parse_push's reason, the fixed kind it is counted under)
    ("message of", "push too large"),
    ("not JSON", "push not JSON"),
    ("a push needs", "push incomplete"),
    ('"force" must be', "push force not 3 numbers"),
    ('"force" of', "push force too large"),
    ('"duration"', "push bad duration"),
)


def push_reason_kind(reason: str) -> str:
    """A fixed, short kind for one of :func:`parse_push`'s reasons."""
    return kind_of(reason, _KINDS, "push invalid")


def push_force(pushes: list[Push], t: float) -> np.ndarray:
    """The summed force [N] of the pushes acting at ``t``."""
    total = np.zeros(3)
    for p in pushes:
        if p.active(t):
            total += p.force
    return total


def capture_point(com: np.ndarray, com_vel: np.ndarray, omega: float) -> np.ndarray:
    """The instantaneous capture point ``xi = p_G + v_G / omega`` (x, y) [m] of the linear
    inverted pendulum with ``omega = sqrt(g / H_G)`` [1/s]: where the ZMP would have to be for
    the COM to come to rest above it. Outside the support polygon no ZMP can hold the robot:
    a step there catches it."""
    return np.asarray(com[:2], dtype=float) + np.asarray(com_vel[:2], dtype=float) / omega
