"""What the controller reads: the robot's sensors, as a real robot provides them."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class SensorReading(NamedTuple):
    """One sample of the robot's sensors at simulation (or hardware) time ``t`` [s] (a named
    tuple: one is built every control step, and a frozen dataclass costs several times more).

    ``q``: all joint angles in model order (12 leg joints, then the 8 arm joints) [rad].
    ``cells_left``, ``cells_right``: normal forces of the four load cells of each sole,
    in the order front-left, front-right, rear-left, rear-right [N].
    ``imu_quat``: torso attitude ``[w, x, y, z]`` in the world frame.
    ``imu_gyro``: torso angular velocity in the torso frame [rad/s].
    """

    t: float
    q: np.ndarray
    cells_left: np.ndarray
    cells_right: np.ndarray
    imu_quat: np.ndarray
    imu_gyro: np.ndarray
