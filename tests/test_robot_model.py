"""The controller's Pinocchio model against MuJoCo's, the model errors, and the robot's description.

Both libraries read ``assets/biped.xml``; with the model errors off they must agree on every
quantity the controller uses (mass, COM, sole and load-cell frames, COM Jacobian, centroidal
momentum) for arbitrary configurations, base poses and velocities.
"""

from __future__ import annotations

import importlib.util
import json

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from app.info import format_info, robot_info
from app.paths import ROOT
from app.robots import load_robot
from controller.model import CELL_NAMES, ModelErrors, RobotModel, inertia_box_size

TOL = 1e-9
BIPED = load_robot("biped").robot
SITES = ["l_sole", "r_sole", "imu"] + [f"{s}_cell_{c}" for s in "lr" for c in CELL_NAMES]


@pytest.fixture(scope="module")
def mj_model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(BIPED.model_file))


@pytest.fixture(scope="module")
def exact() -> RobotModel:
    return RobotModel(BIPED, ModelErrors.off())


def random_state(m: mujoco.MjModel, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A MuJoCo qpos (random base pose, joints anywhere in their ranges) and qvel."""
    q = m.qpos0.copy()
    q[0:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    for j in range(1, m.njnt):
        lo, hi = m.jnt_range[j]
        q[m.jnt_qposadr[j]] = rng.uniform(lo, hi)
    return q, rng.normal(0.0, 1.0, m.nv)


def mj_to_pin(q_mj: np.ndarray, v_mj: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pinocchio q, v and the map T with v_pin = T v_mj (library-facts.md conventions)."""
    q = q_mj.copy()
    w, x, y, z = q_mj[3:7]
    q[3:7] = [x, y, z, w]
    R = pin.Quaternion(w, x, y, z).toRotationMatrix()
    T = np.eye(len(v_mj))
    T[0:3, 0:3] = R.T
    return q, T @ v_mj, T


@pytest.mark.parametrize("seed", range(6))
def test_mujoco_and_pinocchio_agree(mj_model: mujoco.MjModel, exact: RobotModel, seed: int) -> None:
    m, d = mj_model, mujoco.MjData(mj_model)
    pm, pd = exact.model, exact.model.createData()
    q_mj, v_mj = random_state(m, np.random.default_rng(seed))
    d.qpos[:], d.qvel[:] = q_mj, v_mj
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    q, v, T = mj_to_pin(q_mj, v_mj)

    # Mass and COM.
    assert sum(i.mass for i in pm.inertias) == pytest.approx(m.body_mass.sum(), abs=TOL)
    com = pin.centerOfMass(pm, pd, q, False)
    np.testing.assert_allclose(com, d.subtree_com[1], atol=TOL)

    # Sole, load-cell and IMU frames: position and orientation.
    pin.framesForwardKinematics(pm, pd, q)
    for name in SITES:
        oMf = pd.oMf[pm.getFrameId(name)]
        np.testing.assert_allclose(oMf.translation, d.site(name).xpos, atol=TOL, err_msg=name)
        np.testing.assert_allclose(oMf.rotation, d.site(name).xmat.reshape(3, 3), atol=TOL, err_msg=name)

    # COM Jacobian: J_mj v_mj = J_pin v_pin for all v, so J_mj = J_pin T.
    jac_mj = np.zeros((3, m.nv))
    mujoco.mj_jacSubtreeCom(m, d, jac_mj, 1)
    jac_pin = pin.jacobianCenterOfMass(pm, pd, q, False)
    np.testing.assert_allclose(jac_pin @ T, jac_mj, atol=TOL)

    # Centroidal momentum: Pinocchio's Ag v against MuJoCo's subtree momentum about the COM.
    ag = pin.computeCentroidalMap(pm, pd, q)
    h = ag @ v
    np.testing.assert_allclose(h[:3], m.body_mass.sum() * d.subtree_linvel[1], atol=TOL)
    np.testing.assert_allclose(h[3:], d.subtree_angmom[1], atol=TOL)
    hg = pin.computeCentroidalMomentum(pm, pd, q, v)
    np.testing.assert_allclose(hg.linear, h[:3], atol=TOL)
    np.testing.assert_allclose(hg.angular, d.subtree_angmom[1], atol=TOL)


def test_sole_frame_jacobians_agree(mj_model: mujoco.MjModel, exact: RobotModel) -> None:
    """The support-constraint Jacobian of the controller (LOCAL_WORLD_ALIGNED) is MuJoCo's."""
    m, d = mj_model, mujoco.MjData(mj_model)
    pm, pd = exact.model, exact.model.createData()
    q_mj, v_mj = random_state(m, np.random.default_rng(42))
    d.qpos[:] = q_mj
    mujoco.mj_forward(m, d)
    q, _, T = mj_to_pin(q_mj, v_mj)
    pin.computeJointJacobians(pm, pd, q)
    pin.updateFramePlacements(pm, pd)
    for name in ("l_sole", "r_sole"):
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jp, jr, d.site(name).id)
        j = pin.getFrameJacobian(pm, pd, pm.getFrameId(name), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(j @ T, np.vstack([jp, jr]), atol=TOL, err_msg=name)


# ---------------------------------------------------------------------------- model errors
def link_errors(robot: RobotModel, exact: RobotModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per link: mass ratio, COM offset [m] and the link's size [m] (from the exact model)."""
    ratio, offset, size = [], [], []
    for i in range(1, exact.model.njoints):
        a, b = exact.model.inertias[i], robot.model.inertias[i]
        ratio.append(b.mass / a.mass)
        offset.append(b.lever - a.lever)
        size.append(inertia_box_size(a.mass, a.inertia))
    return np.array(ratio), np.array(offset), np.array(size)


@pytest.mark.parametrize("seed", [0, 1, 7, 12345])
def test_model_errors_within_bounds(exact: RobotModel, seed: int) -> None:
    robot = RobotModel(BIPED, ModelErrors(seed=seed))
    ratio, offset, size = link_errors(robot, exact)
    assert len(ratio) == 21
    assert np.all(np.abs(ratio - 1.0) <= 0.01 + 1e-12)
    assert np.all(np.abs(offset) <= 0.05 * size + 1e-12)
    assert np.any(np.abs(ratio - 1.0) > 1e-4), "the errors are drawn, not zero"
    assert np.any(np.abs(offset) > 1e-4)
    # The inertia about the COM scales with the mass; the attributes report what was applied.
    for i in range(1, exact.model.njoints):
        np.testing.assert_allclose(
            robot.model.inertias[i].inertia, exact.model.inertias[i].inertia * robot.mass_scale[i], rtol=1e-12
        )
    np.testing.assert_allclose(robot.mass_scale[1:], ratio, rtol=1e-12)
    np.testing.assert_allclose(robot.com_offset[1:], offset, atol=1e-15)
    assert robot.true_mass == pytest.approx(65.0, abs=1e-12)
    assert abs(robot.mass - 65.0) <= 0.65
    assert robot.mass != robot.true_mass


def test_model_errors_reproducible_and_seeded(exact: RobotModel) -> None:
    a = link_errors(RobotModel(BIPED, ModelErrors(seed=3)), exact)
    b = link_errors(RobotModel(BIPED, ModelErrors(seed=3)), exact)
    c = link_errors(RobotModel(BIPED, ModelErrors(seed=4)), exact)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[0], c[0])
    assert not np.array_equal(a[1], c[1])


def test_model_errors_off(mj_model: mujoco.MjModel, exact: RobotModel) -> None:
    assert ModelErrors.off().seed is None
    np.testing.assert_array_equal(exact.mass_scale, 1.0)
    np.testing.assert_array_equal(exact.com_offset, 0.0)
    for i in range(1, exact.model.njoints):
        b = mj_model.body(i)
        assert exact.model.inertias[i].mass == pytest.approx(b.mass[0], abs=1e-15)
    assert exact.mass == exact.true_mass == pytest.approx(65.0, abs=1e-12)


# ---------------------------------------------------------------------------- description
@pytest.fixture(scope="module")
def info() -> dict:
    return robot_info(seed=0)


def test_robot_info_numbers(info: dict) -> None:
    assert info["mass_kg"] == pytest.approx(65.0, abs=1e-9)
    assert info["height_m"] == pytest.approx(1.62, abs=1e-9)
    assert info["com_height_m"] == pytest.approx(0.765, abs=1e-6)
    assert info["foot_size_m"] == pytest.approx([0.30, 0.24], abs=1e-12)
    assert info["dof"]["legs"] == 12 and info["dof"]["held"] == 8 and len(info["groups"]["arms"]) == 8
    assert info["feet"]["left"] == pytest.approx([0.0, 0.16, 0.0], abs=1e-9)
    assert info["feet"]["right"] == pytest.approx([0.0, -0.16, 0.0], abs=1e-9)
    assert info["stance_width_m"] == pytest.approx(0.32, abs=1e-9)
    assert info["hip_width_m"] == pytest.approx(0.24, abs=1e-12)
    assert info["leg_m"]["thigh"] == pytest.approx(0.40) and info["leg_m"]["shank"] == pytest.approx(0.40)
    assert 0.0 < info["reach"]["fraction"] < 0.9, "a 0.2 m step must leave the knee bent"
    me = info["model_error"]
    assert (me["seed"], me["mass_error"], me["com_error"]) == (0, 0.01, 0.05)
    assert me["controller_mass_kg"] == pytest.approx(RobotModel(BIPED, ModelErrors(seed=0)).mass, abs=1e-12)
    assert abs(me["controller_mass_kg"] - 65.0) <= 0.65
    assert len(info["joints"]) == 20 and len(info["links"]) == 21
    knee = next(j for j in info["joints"] if j["name"] == "l_knee")
    assert knee["torque_limit_Nm"] == 300.0 and knee["servo"] == {
        "command": "velocity",
        "actuators": ["intvelocity", "velocity"],
        "kp": 4000.0,
        "kv": 800.0,
    }
    assert sum(link["mass_kg"] for link in info["links"]) == pytest.approx(65.0, abs=1e-9)
    assert sum(link["controller_mass_kg"] for link in info["links"]) == pytest.approx(me["controller_mass_kg"])


def test_robot_info_is_json_and_seeded(info: dict) -> None:
    assert json.loads(json.dumps(info)) == info
    other = robot_info(seed=1)
    assert other["model_error"]["controller_mass_kg"] != info["model_error"]["controller_mass_kg"]
    assert robot_info(seed=None)["model_error"]["controller_mass_kg"] == pytest.approx(65.0, abs=1e-12)
    text = format_info(info)
    for needle in ("65.00 kg", "1.620 m", "0.765 m", "0.30 x 0.24 m", "12 legs + 8 arms", "l_knee"):
        assert needle in text


def test_assets_readme_tables_match_the_model(info: dict) -> None:
    spec = importlib.util.spec_from_file_location("robot_table", ROOT / "scripts" / "robot_table.py")
    assert spec is not None and spec.loader is not None
    table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(table)
    readme = (ROOT / "assets" / "README.md").read_text()
    expected = f"{table.BEGIN}\n{table.markdown(info)}\n{table.END}"
    assert expected in readme, "assets/README.md is stale: run python scripts/robot_table.py --update"


@pytest.mark.parametrize("robot", ["g1", "talos"])
def test_info_of_every_robot_is_its_own(robot: str) -> None:
    """``info --robot NAME --json``: the robot's own numbers, read from its models, enough to
    write a track for it (its feet, stance and leg)."""
    info = robot_info(robot, seed=None)
    assert json.loads(json.dumps(info)) == info and info["robot"] == robot
    spec = load_robot(robot).robot
    assert [j["name"] for j in info["joints"]] == list(spec.joint_names)
    assert info["mass_kg"] == pytest.approx(sum(link["mass_kg"] for link in info["links"]), abs=1e-9)
    assert info["mass_kg"] == pytest.approx(info["model_error"]["controller_mass_kg"], abs=1e-6)
    left, right = info["feet"]["left"], info["feet"]["right"]
    assert left[1] == pytest.approx(-right[1], abs=1e-6) and info["stance_width_m"] == pytest.approx(2 * left[1])
    assert left[2] == pytest.approx(0.0, abs=1e-6)  # the stance stands on the ground
    assert 0.5 < info["com_height_m"] / info["com_height_straight_legs_m"] < 1.0  # a crouch
    assert info["height_m"] > info["com_height_straight_legs_m"] > info["leg_m"]["hip_to_ankle_straight"] / 2
    assert info["controller"]["h_g_m"] == pytest.approx(info["com_height_m"], abs=1e-6)
    legs = [j for j in info["joints"] if j["group"] == "legs"]
    assert len(legs) == 12 and all(j["servo"]["command"] == "velocity" for j in legs)
    assert all(j["servo"]["command"] == "position" for j in info["joints"] if j["group"] != "legs")
