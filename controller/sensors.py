"""What the controller reads: the robot's sensors, as a real robot provides them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SensorReading:
    """One sample of the robot's sensors at simulation (or hardware) time ``t`` [s].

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
