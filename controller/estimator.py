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
from controller.rotations import low_pass_alpha, min2, quat_wxyz_to_matrix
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
    sole_xyz: dict[str, list[float]]  # ``sole`` as plain floats (scalar arithmetic is faster on them)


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
        self._cells = {side: tuple(f"{side}_cell_{c}" for c in CELL_NAMES) for side in ("l", "r")}
        self._prev_q: list[float] | None = None
        self._qdot = [0.0] * 12
        self._zmp = (0.0, 0.0)
        self._zmp_f: tuple[float, float] | None = None

    def reset(self, anchor_side: str = "l", anchor: np.ndarray | None = None) -> None:
        """Forget the past; ``anchor`` is the world position of that sole (None: the first
        reading defines the world frame with the midpoint of the soles at the origin)."""
        self.anchor_side, self.anchor = anchor_side, anchor
        self._prev_q, self._zmp_f = None, None
        self._qdot = [0.0] * 12

    def update(self, s: SensorReading, support: str | None) -> Estimate:
        """``support``: the anchor sole in single support, None in double support (the
        more loaded sole is then taken)."""
        robot, kin = self.robot, self.kin
        # Plain floats for the 2- and 3-vectors: numpy's per-call cost is many times the arithmetic.
        fl, fr = sum(s.cells_left.tolist()), sum(s.cells_right.tolist())  # numpy's order of the sum
        if support is None:
            current, other = (fl, fr) if self.anchor_side == "l" else (fr, fl)
            flip = other > ANCHOR_HYSTERESIS * (MIN_FOOT_FORCE if current < MIN_FOOT_FORCE else current)
            support = ("r" if self.anchor_side == "l" else "l") if flip else self.anchor_side
        q = robot.q_from_sensors(s.q, s.imu_quat)
        kin.update(q)
        at = {"l": kin.position("l_sole").tolist(), "r": kin.position("r_sole").tolist()}  # Pinocchio's origin
        if self.anchor is None:
            (lx, ly, lz), (rx, ry, rz) = at["l"], at["r"]
            mx, my = 0.5 * (lx + rx), 0.5 * (ly + ry)
            ax, ay, az = at[self.anchor_side]
            self.anchor = np.array([ax - mx, ay - my, az - min2(lz, rz)])
        (ax, ay, az), (kx, ky, kz) = self.anchor.tolist(), at[self.anchor_side]
        ox, oy, oz = ax - kx, ay - ky, az - kz
        if support != self.anchor_side:  # re-anchor where the old anchor puts the new one
            self.anchor_side = support
            kx, ky, kz = at[support]
            self.anchor = np.array([kx + ox, ky + oy, kz + oz])
        (lx, ly, lz), (rx, ry, rz) = at["l"], at["r"]
        left, right = [lx + ox, ly + oy, lz + oz], [rx + ox, ry + oy, rz + oz]
        cx, cy, cz = kin.com.tolist()

        q_legs = s.q[:12].tolist()
        if self._prev_q is not None:
            a, dt = self.vel_alpha, self.dt
            self._qdot = [v + a * ((x - p) / dt - v) for v, x, p in zip(self._qdot, q_legs, self._prev_q, strict=True)]
        self._prev_q = q_legs

        num_x = num_y = den = 0.0
        for cells, names, f in ((s.cells_left, self._cells["l"], fl), (s.cells_right, self._cells["r"], fr)):
            if f < MIN_FOOT_FORCE:
                continue
            px, py = cells.dot(kin.positions(names, xy=True)).tolist()  # .dot: the values of @
            num_x += px + f * ox
            num_y += py + f * oy
            den += f
        if den > 0.0:
            self._zmp = (num_x / den, num_y / den)
        zx, zy = self._zmp
        if self._zmp_f is None:
            self._zmp_f = self._zmp
        else:
            fx, fy = self._zmp_f
            a = self.zmp_alpha
            self._zmp_f = (fx + a * (zx - fx), fy + a * (zy - fy))
        return Estimate(
            q=q,
            offset=np.array([ox, oy, oz]),
            R_B=quat_wxyz_to_matrix(s.imu_quat),
            com=np.array([cx + ox, cy + oy, cz + oz]),
            qdot_legs=np.array(self._qdot),
            sole={"l": np.array(left), "r": np.array(right)},
            sole_R={"l": kin.rotation("l_sole"), "r": kin.rotation("r_sole")},
            force={"l": fl, "r": fr},
            zmp=np.array(self._zmp),
            zmp_filtered=np.array(self._zmp_f),
            sole_xyz={"l": left, "r": right},
        )
