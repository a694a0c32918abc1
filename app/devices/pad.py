"""The pointer state a hand-held device edits (keyboard, SpaceMouse): two pointers, one selected.

Pure logic, no transport: a device starts it from the robot's feet (``PREFIX/state``),
applies the operator's actions and publishes :meth:`PointerPad.messages` at a steady rate
(a stream that stops for 0.2 s counts as stale at the server: the feet hold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from app.session.pointers import SIDE_NAME

LIFT = 0.06  # [m] above the ground when raised (the tracks lift about 7 cm)
PRESS = 0.02  # [m] below the ground when lowered: a lowered pointer presses the foot down to land
STEP = 0.02  # [m] per key press horizontally
STEP_Z = 0.01  # [m] per key press vertically
STEP_YAW = math.radians(5.0)
REACH = 0.8  # [m] a pointer stays within this of the midpoint of the feet it started from (the server clamps too)


@dataclass
class PointerPad:
    """Two pointers (sole centres, world frame) and which one the operator moves."""

    position: dict[str, np.ndarray]
    ground: dict[str, float]  # the ground height under each foot when it was synced [m]
    yaw: dict[str, float] = field(default_factory=lambda: {"l": 0.0, "r": 0.0})
    selected: str = "r"
    raised: dict[str, bool] = field(default_factory=lambda: {"l": False, "r": False})
    centre: np.ndarray = field(default_factory=lambda: np.zeros(2))

    @classmethod
    def from_state(cls, state: dict, selected: str = "r") -> PointerPad:
        """Pointers on the feet of a ``PREFIX/state`` message."""
        feet = {s: np.array(state["feet"][name], dtype=float) for s, name in SIDE_NAME.items()}
        headings = state.get("headings") or {}
        pad = cls(
            position={s: p.copy() for s, p in feet.items()},
            ground={s: float(p[2]) for s, p in feet.items()},
            yaw={s: float(headings.get(name, 0.0)) for s, name in SIDE_NAME.items()},
        )
        pad.selected = selected
        pad.centre = 0.5 * (feet["l"][:2] + feet["r"][:2])
        return pad

    def select(self, side: str) -> None:
        self.selected = side

    def switch(self) -> None:
        self.selected = "l" if self.selected == "r" else "r"

    def move(self, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0) -> None:
        p = self.position[self.selected]
        p += (dx, dy, dz)
        p[:2] = np.clip(p[:2], self.centre - REACH, self.centre + REACH)
        p[2] = float(np.clip(p[2], self.ground[self.selected] - 0.1, self.ground[self.selected] + 0.5))
        self.raised[self.selected] = p[2] > self.ground[self.selected] + 0.005

    def toggle_raise(self) -> None:
        """Raise the selected pointer LIFT above its ground, or lower it PRESS below."""
        s = self.selected
        up = not self.raised[s]
        self.position[s][2] = self.ground[s] + (LIFT if up else -PRESS)
        self.raised[s] = up

    def turn(self, dyaw: float) -> None:
        y = self.yaw[self.selected] + dyaw
        self.yaw[self.selected] = math.atan2(math.sin(y), math.cos(y))

    def messages(self) -> dict[str, tuple[np.ndarray, float]]:
        """Per side the (position, yaw) to publish."""
        return {s: (self.position[s].copy(), self.yaw[s]) for s in SIDE_NAME}
