"""What the controller knows of the ground (``Deviations.ground_map``): where the soles have
stood, the ground under a point, and the level the COM height of (15b) stands on
(``Deviations.com_height_follows_ground``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from controller.rotations import max2, min2, sat_scalar


@dataclass(frozen=True)
class Footprint:
    """Where a sole has stood: its centre [m] (world, leg odometry) and heading [rad]."""

    centre: np.ndarray
    yaw: float

    @cached_property
    def frame(self) -> tuple[float, float, float, float, float]:
        """``(x, y, z, cos yaw, sin yaw)`` as plain floats, computed once (a long walk asks
        every footprint about every swing target)."""
        x, y, z = self.centre.tolist()
        return x, y, z, math.cos(self.yaw), math.sin(self.yaw)


def ground_under(
    point: np.ndarray, footprints: list[Footprint], length: float, width: float, margin: float
) -> float | None:
    """Height [m] of the ground under ``point`` (x, y) as known from where the soles have
    stood: the level of the newest footprint whose ``length`` x ``width`` [m] rectangle,
    grown by ``margin`` [m] on every side, contains the point; None (unknown) if none does."""
    px, py = float(point[0]), float(point[1])
    half_length, half_width = 0.5 * length + margin, 0.5 * width + margin
    for f in reversed(footprints):
        x, y, z, c, s = f.frame
        dx, dy = px - x, py - y
        if abs(c * dx + s * dy) <= half_length and abs(-s * dx + c * dy) <= half_width:
            return z
    return None


class GroundMap:
    """Where the soles have stood (leg odometry), oldest first, at most ``MAX_FOOTPRINTS``
    (beyond, the oldest that is no sole's current footprint is dropped).

    Both soles get a footprint at the first update, a sole that has just landed a new one;
    in double support each sole's footprint follows its current estimate (it settles after
    touchdown). Those updates are kept pending and written when the footprints are next
    read or changed: most steps nobody reads them."""

    MAX_FOOTPRINTS = 64

    def __init__(self) -> None:
        self._footprints: list[Footprint] = []
        self._pending: dict[str, tuple[np.ndarray, float]] = {}  # D updates not yet written
        self._of: dict[str, int] = {}  # index of each sole's current footprint

    def update(self, sole: dict[str, np.ndarray], yaw: dict[str, float], landed: str | None, grounded: bool) -> None:
        """``sole``, ``yaw``: the soles' estimated centres [m] and headings [rad];
        ``landed``: the side that has just touched down (None: none); ``grounded``: both
        soles are on the ground (mode D)."""
        of = self._of
        if landed is not None or len(of) < 2:
            self._flush()
            for side in ("l", "r"):
                if side not in of or side == landed:
                    self._footprints.append(Footprint(sole[side].copy(), yaw[side]))
                    of[side] = len(self._footprints) - 1
                elif grounded:
                    self._pending[side] = (sole[side], yaw[side])
            while len(self._footprints) > self.MAX_FOOTPRINTS:  # the oldest that is no sole's current one
                drop = next(i for i in range(len(self._footprints)) if i not in of.values())
                del self._footprints[drop]
                of = self._of = {side: i - (i > drop) for side, i in of.items()}
        elif grounded:
            self._pending["l"] = (sole["l"], yaw["l"])
            self._pending["r"] = (sole["r"], yaw["r"])

    def _flush(self) -> None:
        if self._pending:
            for side, (centre, yaw) in self._pending.items():
                self._footprints[self._of[side]] = Footprint(centre.copy(), yaw)
            self._pending.clear()

    @property
    def footprints(self) -> list[Footprint]:
        self._flush()
        return self._footprints

    def ground_under(self, point: np.ndarray, length: float, width: float, margin: float) -> float | None:
        """:func:`ground_under` over these footprints."""
        return ground_under(point, self.footprints, length, width, margin)


class SupportLevel:
    """The level [m] the COM height of (15b) stands on, reached at ``rate`` [m/s]: in single
    support the support sole's, or the level the swing sole lifted off from if higher; held
    through D, TL and TR, but within the levels of the two soles (the mean of the soles'
    before the first step)."""

    def __init__(self, rate: float) -> None:
        self.rate = rate
        self.level: float | None = None
        self._target = 0.0

    def update(self, z_l: float, z_r: float, support_z: float | None, z_liftoff: float, dt: float) -> float:
        """``z_l``, ``z_r``: the soles' heights [m]; ``support_z``: the support sole's in
        single support (None in D, TL, TR); ``z_liftoff``: where the swing sole lifted off."""
        if self.level is None:
            self.level = self._target = 0.5 * (z_l + z_r)
        if support_z is not None:  # not below where the swing sole lifted off: stepping down, the COM stays up
            self._target = max2(support_z, z_liftoff)
        else:  # held, but within the levels of the two soles (both on one tread: that tread's)
            self._target = min2(max2(self._target, min2(z_l, z_r)), max2(z_l, z_r))
        step = self.rate * dt
        self.level += sat_scalar(step, self._target - self.level)  # clipped to +-step
        return self.level
