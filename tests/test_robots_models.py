"""MuJoCo and Pinocchio agree on each robot, built from its description.

Both models come from one file per robot (the biped's MJCF, the G1's and Talos' URDF):
MuJoCo's through ``app.robots.build_mujoco`` (MjSpec), Pinocchio's through
``controller.robot.build_model``. At the nominal stance and at random configurations and
velocities they must agree on what the controller uses: total mass, COM, the sole, load-cell
and IMU frames, the sole and COM Jacobians and the centroidal momentum. Velocities follow
library-facts.md: MuJoCo's free joint has the world-frame linear velocity of the base origin,
Pinocchio the base-frame one (``v_pin[:3] = R^T v_mj[:3]``); angular velocities are both in
the base frame; joints are matched by name (MuJoCo orders the Talos' joints differently).
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from app.robots import build_mujoco, load_robot
from app.robots.description import RobotDescriptionError
from app.robots.files import resolve_uris
from app.robots.mujoco_model import SimNames, check_model, nominal_qpos, quat_of_rpy
from controller.robot import SIDES, Frame, build_model, leg_velocity_slice

ROBOTS = ("biped", "g1", "talos")
TOL = 1e-9
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_BUILT: dict[str, tuple] = {}


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> tuple[str, mujoco.MjModel, SimNames, pin.Model]:
    """Each robot's two models, built once per module."""
    name = request.param
    if name not in _BUILT:
        spec, names = build_mujoco(load_robot(name))
        _BUILT[name] = (name, spec.compile(), names, build_model(load_robot(name).robot))
    return _BUILT[name]


class Pair:
    """One MuJoCo state and the same state in Pinocchio's coordinates."""

    def __init__(self, m: mujoco.MjModel, names: SimNames, model: pin.Model, q_mj: np.ndarray, v_mj: np.ndarray):
        self.m, self.d = m, mujoco.MjData(m)
        self.d.qpos[:], self.d.qvel[:] = q_mj, v_mj
        mujoco.mj_forward(m, self.d)
        mujoco.mj_subtreeVel(m, self.d)
        # v_mj = T v_pin: base rotation on the linear part, joints matched by name.
        w, x, y, z = q_mj[3:7]
        R = pin.Quaternion(w, x, y, z).toRotationMatrix()
        self.T = np.zeros((m.nv, model.nv))
        self.T[0:3, 0:3], self.T[3:6, 3:6] = R, np.eye(3)
        q = np.empty(model.nq)
        q[:3], q[3:7] = q_mj[:3], [x, y, z, w]
        for k, j in enumerate(names.joints):
            self.T[m.joint(j).dofadr[0], 6 + k] = 1.0
            q[7 + k] = q_mj[m.joint(j).qposadr[0]]
        self.q, self.v = q, np.linalg.lstsq(self.T, v_mj, rcond=None)[0]
        self.model, self.data = model, model.createData()
        pin.computeJointJacobians(model, self.data, self.q)
        pin.updateFramePlacements(model, self.data)


def random_state(m: mujoco.MjModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    q = m.qpos0.copy()
    q[0:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    for j in range(1, m.njnt):
        q[m.jnt_qposadr[j]] = rng.uniform(*m.jnt_range[j])
    return q, rng.normal(0.0, 1.0, m.nv)


def states(name: str, m: mujoco.MjModel, names: SimNames, model: pin.Model) -> list[Pair]:
    """The nominal stance at rest and at random velocities, and three random states."""
    rng = np.random.default_rng(7)
    q0 = nominal_qpos(m, load_robot(name))
    out = [Pair(m, names, model, q0, np.zeros(m.nv)), Pair(m, names, model, q0, rng.normal(0.0, 1.0, m.nv))]
    return out + [Pair(m, names, model, *random_state(m, rng)) for _ in range(3)]


def test_mass_com_and_momentum_agree(robot) -> None:
    name, m, names, model = robot
    mass = sum(i.mass for i in model.inertias)
    assert m.body_mass.sum() == pytest.approx(mass, abs=TOL)
    for s in states(name, m, names, model):
        np.testing.assert_allclose(pin.centerOfMass(model, s.data, s.q), s.d.subtree_com[1], atol=TOL)
        hg = pin.computeCentroidalMomentum(model, s.data, s.q, s.v)
        np.testing.assert_allclose(hg.linear, mass * s.d.subtree_linvel[1], atol=1e-8)
        np.testing.assert_allclose(hg.angular, s.d.subtree_angmom[1], atol=1e-8)


def test_sole_cell_and_imu_frames_agree(robot) -> None:
    name, m, names, model = robot
    sites = [names.imu_site] + [n for s in SIDES for n in (names.sole_sites[s], *names.cell_sites[s])]
    for s in states(name, m, names, model):
        for site in sites:
            oMf = s.data.oMf[model.getFrameId(site)]
            np.testing.assert_allclose(oMf.translation, s.d.site(site).xpos, atol=TOL, err_msg=site)
            np.testing.assert_allclose(oMf.rotation, s.d.site(site).xmat.reshape(3, 3), atol=TOL, err_msg=site)


def test_sole_and_com_jacobians_agree(robot) -> None:
    """The Jacobians of the controller (sole frames in LOCAL_WORLD_ALIGNED, the COM) are
    MuJoCo's times T: the same velocity of each point whatever the coordinates."""
    name, m, names, model = robot
    for s in states(name, m, names, model):
        for side in SIDES:
            site = names.sole_sites[side]
            jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, s.d, jp, jr, m.site(site).id)
            J = pin.getFrameJacobian(model, s.data, model.getFrameId(site), LWA)
            np.testing.assert_allclose(J, np.vstack([jp, jr]) @ s.T, atol=TOL, err_msg=site)
        jc = np.zeros((3, m.nv))
        mujoco.mj_jacSubtreeCom(m, s.d, jc, 1)
        np.testing.assert_allclose(pin.jacobianCenterOfMass(model, s.data, s.q), jc @ s.T, atol=TOL)


def test_legs_come_first_and_contiguous_in_the_velocity(robot) -> None:
    name, m, names, model = robot
    spec = load_robot(name).robot
    assert leg_velocity_slice(model, spec) == slice(6, 18)
    assert tuple(model.names[2:]) == spec.joint_names == names.joints
    assert model.nv == m.nv and model.nq == m.nq


def test_model_matches_its_description(robot) -> None:
    """Servos, armature, damping, torque and velocity limits, contact, frames and the
    keyframe are what the description says (the biped's file is only checked, not built)."""
    name, m, names, _ = robot
    desc = load_robot(name)
    check_model(m, desc)
    c = desc.contact
    for side in SIDES:
        g = m.geom(names.sole_geoms[side])
        np.testing.assert_allclose(g.solref, c.solref)
        np.testing.assert_allclose(g.solimp[:3], c.solimp)
        np.testing.assert_allclose(g.friction, c.friction)
        assert m.geom_bodyid[g.id] == m.body(names.foot_bodies[side]).id
    for j in names.legs:
        lim, pos, vel = desc.limits[j], m.actuator(f"{j}_pos"), m.actuator(f"{j}_vel")
        assert m.actuator_dyntype[pos.id] == mujoco.mjtDyn.mjDYN_INTEGRATOR
        if np.isfinite(lim.velocity):  # the command is capped at the URDF velocity limit
            np.testing.assert_allclose(pos.ctrlrange, [-lim.velocity, lim.velocity])
            np.testing.assert_allclose(vel.ctrlrange, [-lim.velocity, lim.velocity])
            np.testing.assert_allclose(pos.actrange, [lim.lower, lim.upper])
    assert m.opt.timestep == 0.001
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.nsensor == 2 and m.sensor(names.gyro_sensor).type == mujoco.mjtSensor.mjSENS_GYRO
    assert m.sensor(names.attitude_sensor).type == mujoco.mjtSensor.mjSENS_FRAMEQUAT


def test_a_description_that_disagrees_with_the_file_is_refused(robot) -> None:
    name, m, _, _ = robot
    desc = load_robot(name)
    leg = desc.robot.left
    longer = replace(leg, sole=replace(leg.sole, length=leg.sole.length + 0.01))
    with pytest.raises(RobotDescriptionError, match="l_sole size"):
        check_model(m, replace(desc, robot=replace(desc.robot, left=longer)))


def test_the_g1_urdf_imported_raw_loses_its_pelvis() -> None:
    """Why MuJoCo said 29.5 kg and Pinocchio 33.3 kg for the G1 URDF.

    A URDF has no floating joint: MuJoCo's import makes the root link (``pelvis``) a child of
    the world without a joint, and ``fusestatic`` (on for URDF) merges every jointless body
    into its parent, here the world, whose mass no one counts. What disappears is exactly
    the inertia of Pinocchio's root joint: the pelvis (3.813 kg) and what is fixed to it
    (``pelvis_contour_link``, 0.001 kg; the IMU and camera links have no mass). A free joint
    added to the base with MjSpec before compiling keeps the body, and the masses agree."""
    desc = load_robot("g1")
    text = resolve_uris(desc.robot.model_file.read_text(), desc.robot.package_dirs)
    head = text.index(">", text.index("<robot")) + 1
    raw = mujoco.MjModel.from_xml_string(text[:head] + '<mujoco><compiler strippath="false"/></mujoco>' + text[head:])
    model = build_model(desc.robot)
    mass = sum(i.mass for i in model.inertias)
    assert raw.nq == 29 and mass == pytest.approx(33.34, abs=0.01)
    assert raw.body_mass.sum() == pytest.approx(mass - model.inertias[1].mass, abs=TOL)
    assert model.inertias[1].mass == pytest.approx(3.813 + 0.001, abs=TOL)
    spec, _ = build_mujoco(desc)
    assert spec.compile().body_mass.sum() == pytest.approx(mass, abs=TOL)


@pytest.mark.parametrize("seed", range(3))
def test_frames_turn_the_same_way_in_both_libraries(seed: int) -> None:
    """A frame's roll-pitch-yaw (URDF's convention) gives MuJoCo's site the rotation it gives
    Pinocchio's frame (every shipped frame is unrotated, so the stance alone cannot tell)."""
    rpy = tuple(np.random.default_rng(seed).uniform(-np.pi, np.pi, 3))
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.array(quat_of_rpy(rpy)))
    np.testing.assert_allclose(R.reshape(3, 3), Frame("f", "base", rpy=rpy).placement.rotation, atol=1e-12)
