"""The pointer track builder: both pointers sampled at a device's rate, moved the way an
operator's hand moves (minimum jerk), for the paper's robot or another stance."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.session.pushes import Push
from app.session.sources import PointerSample

RATE_HZ = 50.0  # a handheld device streams at about this rate
PAPER_LEG_M = 0.80  # the paper's robot's leg, hip to ankle: the tracks below are written for it (app.robots.sizes)


@dataclass(frozen=True)
class Stance:
    """Where a robot's soles stand and how big its steps are: the sole centres at
    ``(0, +-half_width)`` [m], and every length of a track (steps, lifts, reaches) times
    ``scale`` (the robot's leg against the paper robot's :data:`PAPER_LEG_M`). Times stay: an
    operator's pace is a person's, whatever the robot. The default is the paper's robot."""

    half_width: float = 0.16
    scale: float = 1.0

    @classmethod
    def of(cls, info: dict) -> Stance:
        """The stance of ``biped-teleop info --json``'s output (its ``feet`` and ``leg_m``)."""
        half = 0.5 * (info["feet"]["left"][1] - info["feet"]["right"][1])
        return cls(half, info["leg_m"]["hip_to_ankle_straight"] / PAPER_LEG_M)

    def nominal(self, side: str) -> tuple[float, float, float]:
        """The sole centre of ``side`` at the stance (on the ground)."""
        return (0.0, self.half_width if side == "l" else -self.half_width, 0.0)

    def y(self, side: str, out: float = 0.0) -> float:
        """The y of ``side``'s sole ``out`` [m of the paper's robot] further out than the stance."""
        return (self.half_width + out * self.scale) * (1.0 if side == "l" else -1.0)


PAPER = Stance()
NOMINAL = {s: PAPER.nominal(s) for s in ("l", "r")}


def min_jerk(s: float) -> float:
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


@dataclass
class TrackBuilder:
    """Both pointers, sampled at ``RATE_HZ``; each method advances the track's clock.

    ``yaw[side]`` is the heading the pointer asks for that foot [rad], None (the samples then
    carry no yaw) until a move gives one. ``stance``: the robot's (the pointers start at its
    soles; :meth:`step`'s default heights follow its ``scale``)."""

    t: float = 0.0
    stance: Stance = PAPER
    pos: dict[str, np.ndarray] = field(default_factory=dict)
    samples: list[PointerSample] = field(default_factory=list)
    yaw: dict[str, float | None] = field(default_factory=lambda: {"l": None, "r": None})
    pushes: list[Push] = field(default_factory=list)

    def __post_init__(self) -> None:
        for side in ("l", "r"):
            self.pos.setdefault(side, np.array(self.stance.nominal(side)))

    def _emit(self) -> None:
        for s in ("l", "r"):
            yaw = self.yaw[s]
            self.samples.append(
                PointerSample(round(self.t, 6), s, tuple(float(v) for v in self.pos[s]), None if yaw is None else yaw)
            )

    def push(self, force: tuple[float, float, float], duration: float) -> TrackBuilder:
        """A push on the robot's base from now: ``force`` [N], world frame, for ``duration``
        [s] (the track's ``/push`` channel; the clock does not advance)."""
        self.pushes.append(Push(force, duration, round(self.t, 6)))
        return self

    def hold(self, duration: float) -> TrackBuilder:
        for _ in range(max(1, round(duration * RATE_HZ))):
            self._emit()
            self.t += 1.0 / RATE_HZ
        return self

    def move(
        self, side: str, target: tuple[float, float, float], duration: float, yaw: float | None = None
    ) -> TrackBuilder:
        """Carry ``side``'s pointer to ``target`` in ``duration`` [s] (minimum jerk); with
        ``yaw`` [rad] its heading turns along from where it was (0 if it had none)."""
        start, goal = self.pos[side].copy(), np.array(target, dtype=float)
        yaw0 = self.yaw[side] or 0.0
        n = max(1, round(duration * RATE_HZ))
        for i in range(1, n + 1):
            self.pos[side] = start + (goal - start) * min_jerk(i / n)
            if yaw is not None:
                self.yaw[side] = yaw0 + (yaw - yaw0) * min_jerk(i / n)
            self._emit()
            self.t += 1.0 / RATE_HZ
        return self

    def step(
        self,
        side: str,
        x: float,
        y: float,
        height: float | None = None,
        wait: float = 0.65,
        carry: float = 0.8,
        lower_to: float | None = None,
        pause: float = 0.9,
        ground: float = 0.0,
        yaw: float | None = None,
        lower: float = 0.4,
    ) -> TrackBuilder:
        """One step of ``side`` to the sole position (x, y) on ground height ``ground``,
        raised ``height`` above the ground (0.07 m x the stance's scale) and lowered to
        ``lower_to`` (-0.03 m x scale) in ``lower`` [s]; with ``yaw`` [rad] the foot is turned
        to that heading while it is carried (``carry`` [s])."""
        k = self.stance.scale
        height = 0.07 * k if height is None else height
        lower_to = -0.03 * k if lower_to is None else lower_to
        p = self.pos[side]
        self.move(side, (p[0], p[1], max(p[2], 0.0) + height), 0.25)
        self.hold(wait)
        self.move(side, (x, y, ground + height), carry, yaw)
        self.move(side, (x, y, ground + lower_to), lower)
        return self.hold(pause)
