"""The nominal stance of a robot, solved: a crouch with both soles flat on the ground.

:func:`solve_stance` finds the 12 leg angles for which, with the floating base upright and
the other joints at their held posture, both soles lie flat and level on the ground plane
``z = 0`` at ``(0, +-width/2)``, and the COM is at ``(0, 0, com_height)``: above the
midpoint of the soles. Unknowns: the 12 leg angles and the base position (15); equations:
two sole poses and the COM (15). Damped Gauss-Newton on Pinocchio's frame and COM
Jacobians from the description's stance as the first guess. ``scripts/robots_table.py
--stance NAME`` prints the result for the description's ``[stance.joints]``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from app.robots.description import RobotDescription
from controller.robot import SIDES, build_model

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class StanceError(RuntimeError):
    """The solver did not converge (the targets are out of the legs' reach or ranges)."""


def stance_configuration(desc: RobotDescription, model: pin.Model, legs: np.ndarray) -> np.ndarray:
    """Pinocchio's ``q`` with the legs at ``legs``, the held posture, the base upright and
    placed so that the soles' midpoint is at the origin (on the ground)."""
    data = model.createData()
    q = pin.neutral(model)
    q[7:] = np.concatenate([legs, desc.robot.q_nominal()[12:]])
    pin.framesForwardKinematics(model, data, q)
    soles = [data.oMf[model.getFrameId(desc.robot.leg(s).sole.frame.name)].translation for s in SIDES]
    q[:3] = -0.5 * (soles[0] + soles[1])
    return q


def solve_stance(desc: RobotDescription, com_height: float, width: float, iterations: int = 100) -> np.ndarray:
    """The 12 leg angles [rad] of the stance (see the module's docstring)."""
    model = build_model(desc.robot)
    data = model.createData()
    q = stance_configuration(desc, model, np.array(desc.robot.stance))
    cols = np.r_[0:3, 6:18]  # base translation (the base stays upright) and the legs
    frames = {s: model.getFrameId(desc.robot.leg(s).sole.frame.name) for s in SIDES}
    targets = {"l": np.array([0.0, width / 2, 0.0]), "r": np.array([0.0, -width / 2, 0.0])}
    lo, hi = model.lowerPositionLimit[7:19], model.upperPositionLimit[7:19]
    for _ in range(iterations):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        err, jac = [], []
        for s in SIDES:
            M = data.oMf[frames[s]]
            err += [targets[s] - M.translation, -pin.log3(M.rotation)]
            jac.append(pin.getFrameJacobian(model, data, frames[s], LWA))
        com = pin.centerOfMass(model, data, q)
        err.append(np.array([0.0, 0.0, com_height]) - com)
        jac.append(pin.jacobianCenterOfMass(model, data, q))
        e, J = np.concatenate(err), np.vstack(jac)
        if np.linalg.norm(e) < 1e-12:
            legs = q[7:19].copy()
            if np.any(legs < lo) or np.any(legs > hi):
                raise StanceError(f"{desc.name}: the stance needs leg angles outside the joint ranges: {legs}")
            return legs
        dv = np.zeros(model.nv)
        dv[cols] = np.linalg.lstsq(J[:, cols], e, rcond=None)[0]
        q = pin.integrate(model, q, dv)
    raise StanceError(f"{desc.name}: no stance with the COM at {com_height} m and the soles {width} m apart")
