"""Pointer sources: what tells the session where the operator wants each foot.

Anything with ``poll(t) -> {"l": position, "r": position}`` is a :class:`PointerSource`;
the session calls it once a control period, on simulation time. A replayed track is a
:class:`SampleSource`; the live server's browser gizmos and Zenoh devices feed a mailbox
source (``app.live``). Positions are sole centres in the world frame [m], already validated.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

SIDES = ("l", "r")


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


class SampleSource:
    """Replays timed samples on simulation time: ``poll(t)`` gives each side's latest position."""

    def __init__(self, samples: Sequence[PointerSample]) -> None:
        self.times = {s: [x.t for x in samples if x.side == s] for s in SIDES}
        self.pos = {s: [np.array(x.position) for x in samples if x.side == s] for s in SIDES}
        self.duration = max((x.t for x in samples), default=0.0)

    def poll(self, t: float) -> dict[str, np.ndarray]:
        out = {}
        for side in SIDES:
            i = bisect.bisect_right(self.times[side], t + 1e-12) - 1
            if i >= 0:
                out[side] = self.pos[side][i]
        return out
