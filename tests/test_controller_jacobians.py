"""Constrained momentum Jacobians (12)-(13) against finite differences and against MuJoCo."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from app.robots import load_robot
from controller.jacobians import Kinematics
from controller.model import ModelErrors, RobotModel


@pytest.fixture(scope="module")
def setup():
    robot = RobotModel(load_robot().robot, ModelErrors.off())
    m = mujoco.MjModel.from_xml_path(str(load_robot().robot.model_file))
    return robot, Kinematics(robot), m, mujoco.MjData(m)


def _configuration(m: mujoco.MjModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    q0 = m.key("nominal").qpos[7:]
    quat = np.array([1.0, *rng.normal(0, 0.1, 3)])
    return q0 + rng.normal(0, 0.15, q0.size), quat / np.linalg.norm(quat)


@pytest.mark.parametrize("support", ["l", "r"])
def test_constrained_jacobians_match_finite_differences(setup, support: str) -> None:
    robot, kin, m, _ = setup
    rng = np.random.default_rng(3)
    other = "r" if support == "l" else "l"
    for _ in range(5):
        qj, quat = _configuration(m, rng)
        q = robot.q_from_sensors(qj, quat)
        kin.update(q)
        k = kin.constraint_map(support)
        j_com = kin.constrained(kin.momentum_rows()[0:3], k)
        j_torso = kin.constrained(kin.frame_jacobian("torso")[3:6], k)
        j_swing = kin.constrained(kin.frame_jacobian(f"{other}_sole"), k)
        u = rng.normal(size=12)
        v = np.zeros(robot.model.nv)
        v[6:18], v[:6] = u, k @ u
        eps = 1e-7

        def snap(qq):
            kin.update(qq)
            return (
                kin.com.copy(),
                kin.placement(f"{support}_sole").copy(),
                kin.placement("torso").copy(),
                kin.placement(f"{other}_sole").copy(),
            )

        c0, s0, b0, w0 = snap(pin.integrate(robot.model, q, -v * eps))
        c1, s1, b1, w1 = snap(pin.integrate(robot.model, q, v * eps))
        assert np.linalg.norm(pin.log6(s1.actInv(s0)).vector) / (2 * eps) < 1e-6  # support foot fixed (10)
        assert np.allclose((c1 - c0) / (2 * eps), j_com @ u, atol=1e-6)
        assert np.allclose(pin.log3(b1.rotation @ b0.rotation.T) / (2 * eps), j_torso @ u, atol=1e-6)
        assert np.allclose((w1.translation - w0.translation) / (2 * eps), j_swing[:3] @ u, atol=1e-6)
        assert np.allclose(pin.log3(w1.rotation @ w0.rotation.T) / (2 * eps), j_swing[3:] @ u, atol=1e-6)


def test_constrained_momentum_matches_the_simulated_robot(setup) -> None:
    """COM velocity and angular momentum of MuJoCo's robot moving with the left sole fixed."""
    robot, kin, m, d = setup
    rng = np.random.default_rng(4)
    for _ in range(5):
        qj, quat = _configuration(m, rng)
        q = robot.q_from_sensors(qj, quat)
        kin.update(q)
        k = kin.constraint_map("l")
        rows = kin.constrained(kin.momentum_rows(), k)
        u = rng.normal(size=12)
        v = np.zeros(robot.model.nv)
        v[6:18], v[:6] = u, k @ u
        d.qpos[:] = np.concatenate([[0, 0, 0], quat, qj])
        rot = kin.placement("torso").rotation
        d.qvel[:] = np.concatenate([rot @ v[:3], v[3:6], v[6:]])
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        jac_p, jac_r = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jac_p, jac_r, m.site("l_sole").id)
        assert np.allclose(jac_p @ d.qvel, 0, atol=1e-9) and np.allclose(jac_r @ d.qvel, 0, atol=1e-9)
        assert np.allclose(d.subtree_linvel[1], rows[0:3] @ u, atol=1e-9)
        assert np.allclose(d.subtree_angmom[1], rows[3:6] @ u, atol=1e-9)


@pytest.mark.parametrize("name", ["biped", "g1", "talos"])
def test_one_pass_gives_the_joint_jacobians_of_compute_joint_jacobians(name: str) -> None:
    """``Kinematics.update`` leaves the joint Jacobians to ``computeCentroidalMap`` (one
    forward pass for both): the frame Jacobians and placements are the floats that
    ``computeJointJacobians`` + ``updateFramePlacements`` give, for every frame."""
    robot = RobotModel(load_robot(name).robot)
    kin, m = Kinematics(robot), robot.model
    ref = m.createData()
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = pin.neutral(m)
        q[7:] += rng.normal(0.0, 0.4, m.nq - 7)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        kin.update(q)
        pin.computeJointJacobians(m, ref, q)
        pin.updateFramePlacements(m, ref)
        assert np.array_equal(robot.data.J, ref.J)
        for f in range(m.nframes):
            assert np.array_equal(robot.data.oMf[f].homogeneous, ref.oMf[f].homogeneous)
            lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            assert np.array_equal(pin.getFrameJacobian(m, robot.data, f, lwa), pin.getFrameJacobian(m, ref, f, lwa))
