"""Constrained momentum Jacobians, eq. (8)-(13), from Pinocchio's centroidal map.

With the support foot grounded (10), the base velocity is eliminated through the foot's
contact constraint ``J_c v = 0``: ``v_base = K qdot_legs`` with
``K = -J_c,base^-1 J_c,legs`` (11). A task Jacobian ``J`` (COM velocity, angular momentum,
torso or swing-foot velocity) then becomes ``J_legs + J_base K`` (12)-(13): the linear rows
of the centroidal map divided by the mass give ``M_hat_G^*``, its angular rows ``H_G^*``.
This avoids the sign questions of (9) (see ERRATA.md) and is tested by finite differences.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from controller.linalg import solve
from controller.model import RobotModel

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Kinematics:
    """All kinematic quantities of one control step, computed once from a configuration."""

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        # The leg joints are contiguous in v (RobotModel checks it): a slice, not a gather.
        self._legs = slice(int(robot.leg_v[0]), int(robot.leg_v[-1]) + 1)

    def update(self, q: np.ndarray) -> None:
        """Forward kinematics, frame Jacobians and the centroidal map at ``q`` (base at 0)."""
        m, d = self.robot.model, self.robot.data
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        pin.computeCentroidalMap(m, d, q)
        pin.centerOfMass(m, d, q, False)
        self.com = d.com[0].copy()
        self.ag = d.Ag

    def placement(self, frame: str) -> pin.SE3:
        return self.robot.data.oMf[self.robot.frame[frame]]

    def frame_jacobian(self, frame: str) -> np.ndarray:
        """6 x nv Jacobian (linear rows first) in the LOCAL_WORLD_ALIGNED frame."""
        r = self.robot
        return pin.getFrameJacobian(r.model, r.data, r.frame[frame], LWA)

    def constraint_map(self, support: str) -> np.ndarray:
        """``K`` of (11): base velocity (Pinocchio's, 6) per leg joint velocity (12)."""
        jc = self.frame_jacobian(f"{support}_sole")
        return -solve(jc[:, :6], jc[:, self._legs])

    def constrained(self, rows: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Task rows (``n x nv``) as functions of the 12 leg velocities under (10)."""
        return rows[:, self._legs] + rows[:, :6] @ k

    def momentum_rows(self) -> np.ndarray:
        """``[M_hat_G; H_G]`` rows of (3): COM velocity (3) and angular momentum (3)."""
        ag = self.ag.copy()
        ag[:3] /= self.robot.mass
        return ag
