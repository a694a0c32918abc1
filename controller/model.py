"""The controller's robot model: Pinocchio, built from the robot's file and description.

The model carries the paper's model errors (section V-A): each link's mass is off by up to
``mass_error`` (1 %) and each link's COM by up to ``com_error`` (5 %) of the link's size
along each axis, drawn once from ``seed``. A link's size is that of the uniform box with the
link's inertia.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from controller.errors import ModelError
from controller.robot import CELL_CORNERS, SIDES, RobotSpec, body_dimensions, build_model, leg_velocity_slice

CELL_NAMES = CELL_CORNERS  # front-left, front-right, rear-left, rear-right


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
    """Pinocchio model of a robot (:class:`~controller.robot.RobotSpec`) with the model
    errors, and the frames and indices the controller uses.

    Frames are looked up by role, whatever the robot names them: ``"l_sole"``, ``"r_sole"``,
    ``"{side}_cell_{fl,fr,rl,rr}"``, ``"l_hip"``, ``"r_hip"``, ``"imu"`` and ``"torso"`` (the
    floating base). ``dimensions`` are measured before the model errors are applied.
    """

    def __init__(self, spec: RobotSpec, errors: ModelErrors | None = None) -> None:
        self.spec = spec
        self.model: pin.Model = build_model(spec)
        self.dimensions = body_dimensions(self.model, spec)
        self.true_mass = float(sum(i.mass for i in self.model.inertias))
        self.errors = errors if errors is not None else ModelErrors()
        self.mass_scale, self.com_offset = self._apply_errors(self.errors)
        self.data = self.model.createData()
        self.mass = float(sum(i.mass for i in self.model.inertias))
        jid = [self.model.getJointId(n) for n in spec.joint_names]
        v = np.array([self.model.joints[j].idx_v for j in jid])
        self.leg_v, self.held_v = v[:12], v[12:]
        legs = leg_velocity_slice(self.model, spec)  # raises unless the legs come first, in order
        assert self.leg_v[0] == legs.start
        frames = {"torso": spec.base, "imu": spec.imu.name}
        for side in SIDES:
            leg = spec.leg(side)
            frames[f"{side}_sole"] = leg.sole.frame.name
            frames[f"{side}_hip"] = leg.hip.name
            for corner, cell in zip(CELL_NAMES, leg.sole.cells, strict=True):
                frames[f"{side}_cell_{corner}"] = cell.name
        self.frame = {role: self._frame(name) for role, name in frames.items()}

    def _frame(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise ModelError(f"the robot model has no frame {name!r}: check the robot description")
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
        q[7:] = q_joints
        q[0] = q[1] = q[2] = 0.0  # item by item: a slice from a tuple costs more than four of these
        q[3], q[4], q[5], q[6] = x / n, y / n, z / n, w / n
        return q
