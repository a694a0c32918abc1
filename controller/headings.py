"""Headings of the references R_B_ref and R_S_ref (``Deviations.turning``; the paper: I)."""

from __future__ import annotations

from controller.modes import Mode
from controller.rotations import mean_yaw, sat_scalar, wrap_angle


class Headings:
    """What each sole's heading should be, from what the operator asked and where it landed.

    A grounded sole's heading is the one it had at its touchdown (at the first step after a
    reset): a sole that pivots on the ground afterwards must not turn the torso, or the torso
    turns it further. R_B_ref: the mean of the soles' headings (the swing sole's as it turns,
    in single support); R_S_ref: the swing pointer's yaw, or without one the heading last
    asked for that foot, within ``swing_yaw_max`` [rad] of the support sole's (in D/TL/TR
    the "S" sole's own).
    """

    def __init__(self, swing_yaw_max: float) -> None:
        self.swing_yaw_max = swing_yaw_max
        self._kept: dict[str, float | None] = {"l": None, "r": None}  # heading last asked [rad]
        self._landed: dict[str, float] = {}  # each sole's heading at its last touchdown [rad]

    def ask(self, side: str, yaw: float) -> None:
        """The operator asked for heading ``yaw`` [rad] of that foot."""
        self._kept[side] = yaw

    def touched_down(self, side: str, yaw: float) -> None:
        """That sole has just landed with heading ``yaw`` [rad]."""
        self._landed[side] = yaw

    def refs(self, mode: Mode, yaw: dict[str, float], asked: float | None) -> tuple[float, float, float]:
        """Headings [rad] of R_B_ref, R_S_ref and the support sole, from the soles' current
        headings ``yaw`` and the swing pointer's ``asked`` heading (None: none)."""
        kept, landed = self._kept, self._landed
        if len(landed) < 2 or None in kept.values():
            for side, k in kept.items():
                if k is None:  # nothing asked yet: the heading the foot has after the reset
                    kept[side] = yaw[side]
                if side not in landed:
                    landed[side] = yaw[side]
        yaw_sup = landed[mode.support]
        if mode.single:
            rel = wrap_angle((kept[mode.other] if asked is None else asked) - yaw_sup)
            yaw_s = wrap_angle(yaw_sup + sat_scalar(self.swing_yaw_max, rel))  # within +-swing_yaw_max
            return mean_yaw(yaw_sup, yaw[mode.other]), yaw_s, yaw_sup  # the torso follows the turning sole
        return mean_yaw(landed["l"], landed["r"]), yaw[mode.other], yaw_sup
