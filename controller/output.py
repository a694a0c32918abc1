"""What one control step gives: the command and what a person or a plot wants to see of it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from controller.modes import Mode


@dataclass
class ControlOutput:
    """One control step's command and what a person or a plot wants to see of it.

    ``Controller._output`` builds it with positional arguments (keywords cost more than the
    rest of that method): add a new field at the end."""

    t: float
    u: np.ndarray  # leg joint velocity commands [rad/s] (12)
    mode: Mode
    event: str | None
    status: str
    fell: bool
    zmp: np.ndarray  # measured ZMP (x, y) [m]
    zmp_ref: np.ndarray
    ct_zmp: np.ndarray
    com: np.ndarray
    com_vel: np.ndarray
    a_gd: np.ndarray
    l_gd: np.ndarray
    swing_ref: np.ndarray
    swing: np.ndarray
    sole: dict[str, np.ndarray] = field(default_factory=dict)
    r_lift: float = 0.0
    clamped: bool = False
    v_sd: np.ndarray = field(default_factory=lambda: np.zeros(3))  # swing-foot velocity command of (17c) [m/s]
    yaw_b_ref: float = 0.0  # heading of R_B_ref [rad] (Deviations.turning)
    yaw_s_ref: float = 0.0  # heading of R_S_ref [rad], the swing sole's in single support
