"""Write pointer tracks the way an operator moves: raise, wait for the foot to leave the
ground, carry, lower below the ground, pause. Used for the tracks in ``recordings/``."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.session.sources import PointerSample

RATE_HZ = 50.0  # a handheld device streams at about this rate
NOMINAL = {"l": (0.0, 0.16, 0.0), "r": (0.0, -0.16, 0.0)}


def min_jerk(s: float) -> float:
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


@dataclass
class TrackBuilder:
    """Both pointers, sampled at ``RATE_HZ``; each method advances the track's clock."""

    t: float = 0.0
    pos: dict[str, np.ndarray] = field(default_factory=lambda: {s: np.array(p) for s, p in NOMINAL.items()})
    samples: list[PointerSample] = field(default_factory=list)

    def _emit(self) -> None:
        for s in ("l", "r"):
            self.samples.append(PointerSample(round(self.t, 6), s, tuple(float(v) for v in self.pos[s])))

    def hold(self, duration: float) -> TrackBuilder:
        for _ in range(max(1, round(duration * RATE_HZ))):
            self._emit()
            self.t += 1.0 / RATE_HZ
        return self

    def move(self, side: str, target: tuple[float, float, float], duration: float) -> TrackBuilder:
        start, goal = self.pos[side].copy(), np.array(target, dtype=float)
        n = max(1, round(duration * RATE_HZ))
        for i in range(1, n + 1):
            self.pos[side] = start + (goal - start) * min_jerk(i / n)
            self._emit()
            self.t += 1.0 / RATE_HZ
        return self

    def step(
        self,
        side: str,
        x: float,
        y: float,
        height: float = 0.07,
        wait: float = 0.65,
        carry: float = 0.8,
        lower_to: float = -0.03,
        pause: float = 0.9,
        ground: float = 0.0,
    ) -> TrackBuilder:
        """One step of ``side`` to the sole position (x, y) on ground height ``ground``."""
        p = self.pos[side]
        self.move(side, (p[0], p[1], max(p[2], 0.0) + height), 0.25)
        self.hold(wait)
        self.move(side, (x, y, ground + height), carry)
        self.move(side, (x, y, ground + lower_to), 0.4)
        return self.hold(pause)


def stand(duration: float = 10.0) -> TrackBuilder:
    return TrackBuilder().hold(duration)


def lift_and_hold(hold: float = 3.0) -> TrackBuilder:
    b = TrackBuilder().hold(1.0)
    b.move("r", (0.0, -0.16, 0.07), 0.25).hold(0.65 + hold)
    b.move("r", (0.0, -0.16, -0.03), 0.5)
    return b.hold(1.0)


def steps_in_place(n: int = 4) -> TrackBuilder:
    b = TrackBuilder().hold(1.0)
    for i in range(n):
        side = "r" if i % 2 == 0 else "l"
        b.step(side, *NOMINAL[side][:2])
    return b


def walk_forward(n: int = 6, length: float = 0.2) -> TrackBuilder:
    b = TrackBuilder().hold(1.0)
    for i in range(n):
        side = "r" if i % 2 == 0 else "l"
        b.step(side, length * (i + 1), NOMINAL[side][1])
    return b


def side_steps(n: int = 2, width: float = 0.1) -> TrackBuilder:
    """Side steps to the right: the right foot leads, the left follows."""
    b = TrackBuilder().hold(1.0)
    shift = 0.0
    for i in range(n):
        side = "r" if i % 2 == 0 else "l"
        if side == "r":
            shift += width
        b.step(side, 0.0, NOMINAL[side][1] - shift)
    return b


def oscillate(b: TrackBuilder, side: str, axis: int, amplitude: float, speed: float, duration: float) -> TrackBuilder:
    """Swing a pointer back and forth along ``axis`` with peak speed ``speed`` [m/s]."""
    centre = b.pos[side].copy()
    omega = speed / amplitude
    n = max(1, round(duration * RATE_HZ))
    for i in range(1, n + 1):
        p = centre.copy()
        p[axis] += amplitude * np.sin(omega * i / RATE_HZ)
        b.pos[side] = p
        b._emit()
        b.t += 1.0 / RATE_HZ
    return b


def careless_fast_swing(speed: float = 1.0) -> TrackBuilder:
    """Lift the right foot, swing it fast along x, then along y, then land it."""
    b = TrackBuilder().hold(1.0)
    b.move("r", (0.0, -0.16, 0.08), 0.25).hold(0.65)
    oscillate(b, "r", 0, 0.15, speed, 3.0)
    b.move("r", (0.0, -0.20, 0.08), 0.3)
    oscillate(b, "r", 1, 0.05, speed * 0.5, 2.0)
    b.move("r", (0.0, -0.16, 0.08), 0.3).move("r", (0.0, -0.16, -0.03), 0.4)
    return b.hold(1.0)


def careless_quick_steps(n: int = 4) -> TrackBuilder:
    """Each next pointer raised right after the previous foot touches the ground."""
    b = TrackBuilder().hold(1.0)
    for i in range(n):
        side = "r" if i % 2 == 0 else "l"
        b.step(side, 0.1 * (i + 1), NOMINAL[side][1], wait=0.5, carry=0.5, pause=0.15)
    return b.hold(1.5)


def careless_out_of_reach() -> TrackBuilder:
    """Drag the right pointer far out of reach, forward then sideways, and land it there."""
    b = TrackBuilder().hold(1.0)
    b.move("r", (0.0, -0.16, 0.08), 0.25).hold(0.65)
    b.move("r", (1.5, -0.16, 0.10), 1.0).hold(1.0)
    b.move("r", (0.3, -1.2, 0.10), 1.0).hold(1.0)
    b.move("r", (1.0, -0.16, 0.10), 1.0)
    b.move("r", (1.0, -0.16, -0.05), 0.5).hold(1.5)
    return b


def careless_high_pointer() -> TrackBuilder:
    """Drag the right pointer high: forward and up, then behind and up, then land it."""
    b = TrackBuilder().hold(1.0)
    b.move("r", (0.0, -0.16, 0.08), 0.25).hold(0.65)
    b.move("r", (0.4, -0.16, 0.6), 1.0).hold(3.0)
    b.move("r", (-0.2, -0.16, 0.3), 1.0).hold(2.0)
    b.move("r", (0.0, -0.16, 0.08), 1.0).move("r", (0.0, -0.16, -0.03), 0.4)
    return b.hold(1.0)


def scenario1_obstacle() -> TrackBuilder:
    """Fig. 7 (terrain ``scenario1``): the right foot stepped right-forward, around the
    blocks' end; the left foot raised, brought up to full height on its way forward, carried
    over the blocks and lowered; then the right foot re-aligned beside it. Each trailing
    foot is raised only a little before it moves forward: raising a flat sole high behind
    the body takes more ankle dorsiflexion than the leg has."""
    b = TrackBuilder().hold(1.0).move("r", (0.0, -0.16, 0.06), 0.25).hold(0.65)
    b.move("r", (0.0, -0.24, 0.06), 0.4).move("r", (0.22, -0.24, 0.06), 0.6)
    b.move("r", (0.22, -0.24, -0.03), 0.4).hold(0.9)
    b.move("l", (0.0, 0.16, 0.05), 0.25).hold(0.7)
    b.move("l", (0.08, 0.16, 0.15), 0.5).move("l", (0.44, 0.16, 0.15), 1.0)
    b.move("l", (0.44, 0.16, -0.03), 0.5).hold(0.9)
    b.move("r", (0.22, -0.24, 0.04), 0.25).hold(0.65).move("r", (0.30, -0.24, 0.11), 0.4)
    b.move("r", (0.46, -0.16, 0.11), 0.6)  # inward only once past the blocks
    return b.move("r", (0.46, -0.16, -0.03), 0.4).hold(0.9)


def scenario2_lift(t_raise: float = 0.57) -> TrackBuilder:
    """Figs. 9-10: from D, the right pointer crosses the lift threshold at ``t_raise``."""
    b = TrackBuilder().hold(t_raise - 0.1)
    return b.move("r", (0.0, -0.16, 0.07), 0.25).hold(3.0)


def scenario3_switch(t_raise_left: float) -> TrackBuilder:
    """Figs. 11-12: SL, the right foot lowered (e_SDL), then the left pointer raised so that
    it crosses the lift threshold at about ``t_raise_left``."""
    b = TrackBuilder().hold(0.1).move("r", (0.0, -0.16, 0.07), 0.25)
    b.hold(max(0.0, 0.75 - b.t)).move("r", (0.0, -0.16, -0.03), 0.25)
    b.hold(max(0.0, t_raise_left - 0.1 - b.t)).move("l", (0.0, 0.16, 0.07), 0.25)
    return b.hold(4.5 - b.t)


def scenario4_fast_swing(axis: int) -> TrackBuilder:
    """Figs. 13-14: the lifted right foot swung fast back and forth along x (axis 0, 1 m/s)
    or y (axis 1, 0.5 m/s, away from the support foot), then held."""
    b = TrackBuilder().hold(1.0)
    b.move("r", (0.0, -0.16 if axis == 0 else -0.22, 0.08), 0.25).hold(1.2)
    oscillate(b, "r", axis, 0.15 if axis == 0 else 0.06, 1.0 if axis == 0 else 0.5, 3.0)
    return b.hold(0.5)


SCENARIO_TRACKS = {
    "scenario1_obstacle": scenario1_obstacle,
    "scenario2_lift": scenario2_lift,
    "scenario3_switch_1.2s": lambda: scenario3_switch(1.2),
    "scenario3_switch_1.7s": lambda: scenario3_switch(1.7),
    "scenario3_switch_2.2s": lambda: scenario3_switch(2.2),
    "scenario4_swing_x": lambda: scenario4_fast_swing(0),
    "scenario4_swing_y": lambda: scenario4_fast_swing(1),
}
TRACK_TERRAIN = {"scenario1_obstacle": "scenario1"}  # the others are written for flat ground
SCENARIO4_WINDOW = (2.75, 5.45)  # [s]: the fast swing, after its first 0.3 s

SHIPPED = {
    "stand_10s": stand,
    "lift_hold_right": lift_and_hold,
    "steps_in_place_4": steps_in_place,
    "walk_forward_6": walk_forward,
    "side_steps_2": side_steps,
    "careless_fast_swing": careless_fast_swing,
    "careless_quick_steps": careless_quick_steps,
    "careless_out_of_reach": careless_out_of_reach,
    "careless_high_pointer": careless_high_pointer,
    **SCENARIO_TRACKS,
}
