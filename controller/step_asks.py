"""What a pointer asks of its foot, beyond the paper's raise of (14a-b): a late step
(``Deviations.late_step_tol``, ``late_before_clear``) and a pending one
(``Deviations.pending_step``)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from controller.modes import Mode
from controller.rotations import wrap_angle


def pointer_moved(
    pointer: np.ndarray | None,
    yaw_asked: float | None,
    sole_xy: tuple[float, float],
    sole_yaw: float,
    tol: float,
    foot_length: float,
) -> bool:
    """Whether a pointer is more than ``tol`` [m] from its sole's centre ``sole_xy``, or asks
    a heading turned from the sole's by as much at the sole's tip (``late_step_tol``)."""
    if pointer is None:
        return False
    turned = 0.0 if yaw_asked is None else abs(wrap_angle(yaw_asked - sole_yaw)) * 0.5 * foot_length
    return math.hypot(float(pointer[0]) - sole_xy[0], float(pointer[1]) - sole_xy[1]) > tol or turned > tol


def lowered_early(
    pointer: np.ndarray | None, raised: bool, grounded: bool, rising: bool, z_liftoff: float, lift_height: float
) -> bool:
    """Whether a swing foot's pointer, away from its sole (:func:`pointer_moved`), makes the
    step a late one: lowered (not ``raised``) while the sole is still ``grounded`` (its load
    not yet gone), or, while the sole is ``rising`` (not yet clear: ``late_before_clear``),
    to within ``lift_height`` [m] of the level ``z_liftoff`` [m] the sole lifted off from."""
    if grounded and not raised:
        return True
    return rising and pointer is not None and float(pointer[2]) - z_liftoff <= lift_height


class PendingSteps:
    """``Deviations.pending_step``: a pointer raised while its foot carries the robot (any
    mode but D) leaves that foot's step pending; back in D, lowered away from its sole
    (``moved``), it starts the step as a raised pointer does, first; lowered over its sole,
    it is dropped."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.side = {"l": False, "r": False}

    def started(self, side: str) -> None:
        """``side``'s foot is the one to be lifted now: its pending step, if any, began."""
        self.side[side] = False

    def raised(self, mode: Mode, raised_l: bool, raised_r: bool, moved: Callable[[str], bool]) -> tuple[bool, bool]:
        """The pointers' raised flags of (14a-b) (left, right), with a pending step counted as
        raised in D; notes the support foot's raised pointer elsewhere."""
        if mode is not Mode.D:
            if raised_l if mode.support == "l" else raised_r:
                self.side[mode.support] = True
            return raised_l, raised_r
        for side in ("l", "r"):
            if self.side[side] and not (raised_l if side == "l" else raised_r):
                if moved(side):
                    return side == "l", side == "r"
                self.side[side] = False
        return raised_l, raised_r
