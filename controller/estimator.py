"""State estimation from the robot's sensors only: joint encoders, load cells, torso IMU.

The torso attitude is the IMU's; the base position follows from leg kinematics with one
sole, the anchor, held at its last known world position (leg odometry). In single support
the anchor is the support sole; in double support it is the sole the load cells see
carrying more (with hysteresis), because a sole that has just touched down, or is being
unloaded, may still slide or rise. When the anchor changes, the new one is placed where
the old anchor puts it, so the estimate stays continuous. The measured ZMP is the centre of
pressure of the load cells of the soles that carry weight, as on the real robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controller.jacobians import Kinematics
from controller.model import CELL_NAMES, RobotModel
from controller.rotations import low_pass_alpha, quat_wxyz_to_matrix
from controller.sensors import SensorReading

MIN_FOOT_FORCE = 20.0  # a sole carrying less than this [N] is left out of the ZMP
ANCHOR_HYSTERESIS = 1.5  # in double support the anchor moves to a sole carrying 1.5x more


@dataclass
class Estimate:
    """The estimated state of one control step (world frame, metres, seconds)."""

    q: np.ndarray  # Pinocchio configuration (base at the origin)
    offset: np.ndarray  # world position of the Pinocchio origin
    R_B: np.ndarray  # torso attitude
    com: np.ndarray
    qdot_legs: np.ndarray  # leg joint velocities from encoder differences [rad/s]
    sole: dict[str, np.ndarray]  # "l"/"r" -> sole centre
    sole_R: dict[str, np.ndarray]
    force: dict[str, float]  # "l"/"r" -> total normal force of the sole [N]
    zmp: np.ndarray  # measured ZMP (x, y) from the load cells
    zmp_filtered: np.ndarray


class Estimator:
    """Turns a :class:`SensorReading` into an :class:`Estimate`."""

    def __init__(self, robot: RobotModel, kin: Kinematics, dt: float, zmp_tau: float, vel_tau: float) -> None:
        """``zmp_tau``, ``vel_tau`` [s]: low-pass time constants of the ZMP and of the
        encoder-difference joint velocities."""
        self.robot, self.kin, self.dt = robot, kin, dt
        self.zmp_alpha = low_pass_alpha(dt, zmp_tau)
        self.vel_alpha = low_pass_alpha(dt, vel_tau)
        self.anchor_side = "l"
        self.anchor: np.ndarray | None = None
        self._sole_frame = {side: robot.frame[f"{side}_sole"] for side in ("l", "r")}
        self._cell_frames = {side: [robot.frame[f"{side}_cell_{c}"] for c in CELL_NAMES] for side in ("l", "r")}
        self._prev_q: np.ndarray | None = None
        self._qdot = np.zeros(12)
        self._zmp = np.zeros(2)
        self._zmp_f: np.ndarray | None = None

    def reset(self, anchor_side: str = "l", anchor: np.ndarray | None = None) -> None:
        """Forget the past; ``anchor`` is the world position of that sole (None: the first
        reading defines the world frame with the midpoint of the soles at the origin)."""
        self.anchor_side, self.anchor = anchor_side, anchor
        self._prev_q, self._zmp_f = None, None
        self._qdot[:] = 0.0

    def update(self, s: SensorReading, support: str | None) -> Estimate:
        """``support``: the anchor sole in single support, None in double support (the
        more loaded sole is then taken)."""
        robot, kin = self.robot, self.kin
        force = {"l": float(s.cells_left.sum()), "r": float(s.cells_right.sum())}
        if support is None:
            fl, fr = force["l"], force["r"]
            current = fl if self.anchor_side == "l" else fr
            other = fr if self.anchor_side == "l" else fl
            flip = other > ANCHOR_HYSTERESIS * max(current, MIN_FOOT_FORCE)
            support = ("r" if self.anchor_side == "l" else "l") if flip else self.anchor_side
        q = robot.q_from_sensors(s.q, s.imu_quat)
        kin.update(q)
        oMf = robot.data.oMf
        sole_M = {side: oMf[frame] for side, frame in self._sole_frame.items()}
        sole_k = {side: M.translation for side, M in sole_M.items()}
        if self.anchor is None:
            mid = 0.5 * (sole_k["l"] + sole_k["r"])
            self.anchor = sole_k[self.anchor_side] - np.array([mid[0], mid[1], min(sole_k["l"][2], sole_k["r"][2])])
        offset = self.anchor - sole_k[self.anchor_side]
        if support != self.anchor_side:  # re-anchor where the old anchor puts the new one
            self.anchor_side = support
            self.anchor = sole_k[support] + offset
        sole = {side: sole_k[side] + offset for side in ("l", "r")}
        sole_R = {side: M.rotation for side, M in sole_M.items()}
        com = kin.com + offset

        q_legs = s.q[:12]
        if self._prev_q is not None:
            self._qdot += self.vel_alpha * ((q_legs - self._prev_q) / self.dt - self._qdot)
        self._prev_q = q_legs.copy()

        num, den = np.zeros(2), 0.0
        for side, cells in (("l", s.cells_left), ("r", s.cells_right)):
            f = force[side]
            if f < MIN_FOOT_FORCE:
                continue
            xy = np.array([oMf[i].translation[:2] for i in self._cell_frames[side]])
            num += cells @ xy + f * offset[:2]
            den += f
        if den > 0.0:
            self._zmp = num / den
        if self._zmp_f is None:
            self._zmp_f = self._zmp.copy()
        else:
            self._zmp_f = self._zmp_f + self.zmp_alpha * (self._zmp - self._zmp_f)
        return Estimate(
            q=q,
            offset=offset,
            R_B=quat_wxyz_to_matrix(s.imu_quat),
            com=com,
            qdot_legs=self._qdot.copy(),
            sole=sole,
            sole_R=sole_R,
            force=force,
            zmp=self._zmp.copy(),
            zmp_filtered=self._zmp_f.copy(),
        )
