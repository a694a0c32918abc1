"""The controller's robot model: Pinocchio, built from the same MJCF file as the simulator.

The model carries the paper's model errors (section V-A): each link's mass is off by up to
``mass_error`` (1 %) and each link's COM by up to ``com_error`` (5 %) of the link's size
along each axis, drawn once from ``seed``. A link's size is that of the uniform box with the
link's inertia (every body of the file has an explicit ``<inertial>``).
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from controller.errors import ModelError

LEG_JOINT_NAMES = tuple(
    f"{side}_{name}"
    for side in ("l", "r")
    for name in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
)
ARM_JOINT_NAMES = tuple(
    f"{side}_{name}" for side in ("l", "r") for name in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow")
)
CELL_NAMES = ("fl", "fr", "rl", "rr")


@dataclass(frozen=True)
class ModelErrors:
    """Model errors of section V-A: relative mass error and COM error per link size [-]."""

    seed: int | None = 0
    mass_error: float = 0.01
    com_error: float = 0.05

    @classmethod
    def off(cls) -> ModelErrors:
        return cls(seed=None)


def inertia_box_size(mass: float, inertia: np.ndarray) -> np.ndarray:
    """Side lengths [m] of the uniform box with this mass and (diagonal of) inertia."""
    d = np.diag(inertia)
    s2 = 6.0 / mass * np.array([d[1] + d[2] - d[0], d[0] + d[2] - d[1], d[0] + d[1] - d[2]])
    return np.sqrt(np.maximum(s2, 0.0))


class RobotModel:
    """Pinocchio model of the biped plus the names and indices the controller uses."""

    def __init__(self, mjcf: str | pathlib.Path, errors: ModelErrors | None = None) -> None:
        path = pathlib.Path(mjcf)
        if not path.is_file():
            raise ModelError(f"robot file {path} not found: pass the path of assets/biped.xml")
        try:
            self.model: pin.Model = pin.buildModelFromMJCF(str(path))
        except Exception as exc:  # Pinocchio raises plain RuntimeErrors
            raise ModelError(f"Pinocchio cannot read {path}: {exc}") from exc
        names = list(self.model.names)
        missing = [n for n in LEG_JOINT_NAMES + ARM_JOINT_NAMES if n not in names]
        if missing:
            raise ModelError(f"{path} lacks the joints {missing}: use the project's biped.xml")
        self.true_mass = float(sum(i.mass for i in self.model.inertias))
        self.errors = errors if errors is not None else ModelErrors()
        self.mass_scale, self.com_offset = self._apply_errors(self.errors)
        self.data = self.model.createData()
        self.mass = float(sum(i.mass for i in self.model.inertias))
        jid = {n: self.model.getJointId(n) for n in LEG_JOINT_NAMES + ARM_JOINT_NAMES}
        self.leg_v = np.array([self.model.joints[jid[n]].idx_v for n in LEG_JOINT_NAMES])
        self.arm_v = np.array([self.model.joints[jid[n]].idx_v for n in ARM_JOINT_NAMES])
        if not (np.all(np.diff(self.leg_v) == 1) and self.leg_v[0] == 6):
            raise ModelError("leg joints must come first and in order (left, then right leg)")
        self.frame = {n: self._frame(n) for n in ("l_sole", "r_sole", "imu")}
        self.frame["torso"] = self._frame("torso")
        self.frame["l_hip"] = self._frame("l_thigh")
        self.frame["r_hip"] = self._frame("r_thigh")
        for side in ("l", "r"):
            for c in CELL_NAMES:
                self.frame[f"{side}_cell_{c}"] = self._frame(f"{side}_cell_{c}")

    def _frame(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise ModelError(f"the robot file has no frame {name!r}: use the project's biped.xml")
        return self.model.getFrameId(name)

    def _apply_errors(self, e: ModelErrors) -> tuple[np.ndarray, np.ndarray]:
        n = len(self.model.inertias)
        scale, offset = np.ones(n), np.zeros((n, 3))
        if e.seed is None:
            return scale, offset
        rng = np.random.default_rng(e.seed)
        for i in range(1, n):
            inertia = self.model.inertias[i]
            if inertia.mass <= 0.0:
                continue
            size = inertia_box_size(inertia.mass, inertia.inertia)
            scale[i] = 1.0 + rng.uniform(-e.mass_error, e.mass_error)
            offset[i] = rng.uniform(-e.com_error, e.com_error, 3) * size
            self.model.inertias[i] = pin.Inertia(
                inertia.mass * scale[i], inertia.lever + offset[i], inertia.inertia * scale[i]
            )
        return scale, offset

    def q_from_sensors(self, q_joints: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
        """Pinocchio configuration with the base at the origin and the IMU attitude."""
        w, x, y, z = quat_wxyz.tolist()  # plain floats: numpy scalars cost more than the arithmetic
        n = math.sqrt(w * w + x * x + y * y + z * z)
        q = np.empty(self.model.nq)
        q[:7] = (0.0, 0.0, 0.0, x / n, y / n, z / n, w / n)
        q[7:] = q_joints
        return q
