"""The robot descriptions (``assets/robots/*.toml``): read strictly, true to their model
files, and what they claim about the stance and the soles holds.

The numbers a description states are checked against what they describe: the stance
against its targets (soles flat on the floor, COM height, width, COM over the soles'
midpoint), the sole rectangles against the URDF's foot collision geometry, the limits
against the URDF's own ``<limit>`` elements. And no robot's name, joint or link appears in
``controller/``.
"""

from __future__ import annotations

import pathlib
import re
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from app.errors import UnknownChoiceError
from app.robots import available_robots, build_mujoco, load_robot
from app.robots.description import read_robot
from app.robots.files import RobotFileError
from app.robots.mujoco_model import COLLISION_GROUP
from app.robots.stance import solve_stance, stance_configuration
from controller.errors import ModelError
from controller.model import ModelErrors
from controller.robot import CELL_CORNERS, SIDES, Frame, Leg, RobotSpec, Sole, build_model

ROBOTS = ("biped", "g1", "talos")
ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_the_three_robots_ship() -> None:
    assert set(ROBOTS) <= set(available_robots())
    for name in ROBOTS:  # the paper's model errors, as the controller's default today
        assert load_robot(name).errors == ModelErrors(seed=0, mass_error=0.01, com_error=0.05)
    with pytest.raises(UnknownChoiceError, match="choose one of"):
        load_robot("asimo")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t.replace("[posture]", "[posture]\nl_knee_typo = 0.1\n[posture_]"), "unknown keys"),
        (lambda t: t + "\nextra = 1\n", "unknown keys"),
        (lambda t: t.replace("width = 0.24\n", ""), "'width' is missing"),
        (lambda t: t.replace('"l_ankle_roll"]', "]", 1), "six joints per leg"),
        (lambda t: t.replace("kv = 800.0", "kv = -800.0"), "not negative"),
        (lambda t: t.replace('"r_elbow",\n]', "]"), "exactly one"),
        (lambda t: t.replace("xyz = [0.0, 0.0, -0.08]", "xyz = [0.0, -0.08]", 1), "expected 3 numbers"),
        (lambda t: t.replace("length = 0.30", 'length = "long"'), "expected"),
        (lambda t: t.replace('format = "mjcf"', 'format = "sdf"'), "choose 'urdf' or 'mjcf'"),
        (lambda t: t.replace('file = "biped.xml"', 'file = "nothere.xml"'), "not found"),
        (lambda t: t + "[", "not valid TOML"),
    ],
)
def test_a_malformed_description_is_refused_with_a_message(tmp_path: pathlib.Path, edit, message: str) -> None:
    """Every key is read (an unknown one is an error, so no field is silently ignored)."""
    path = tmp_path / "robot.toml"
    path.write_text(edit((ROOT / "assets/robots/biped.toml").read_text()))
    with pytest.raises((RobotFileError, ModelError), match=message):
        read_robot(path)


@pytest.mark.parametrize("name", ROBOTS)
def test_the_stance_meets_its_targets(name: str) -> None:
    """Soles flat and level on the floor, ``width`` apart, the COM ``com_height`` above the
    floor and above the soles' midpoint; angles and posture within the joint ranges."""
    desc = load_robot(name)
    r = desc.robot
    model = build_model(r)
    data = model.createData()
    q = stance_configuration(desc, model, np.array(r.stance))
    pin.framesForwardKinematics(model, data, q)
    soles = [data.oMf[model.getFrameId(r.leg(s).sole.frame.name)] for s in SIDES]
    for M in soles:
        assert abs(M.translation[2]) < 1e-6
        np.testing.assert_allclose(M.rotation, np.eye(3), atol=1e-5)
    assert np.linalg.norm(soles[0].translation - soles[1].translation) == pytest.approx(desc.stance.width, abs=1e-4)
    com = pin.centerOfMass(model, data, q)
    assert com[2] == pytest.approx(desc.stance.com_height, abs=1e-4)
    np.testing.assert_allclose(com[:2], 0.5 * (soles[0].translation + soles[1].translation)[:2], atol=1e-4)
    for j, angle in zip(r.joint_names, r.q_nominal(), strict=True):
        lim = desc.limits[j]
        assert lim.lower <= angle <= lim.upper, j
    assert min(r.stance[3], r.stance[9]) > 0.0, "knees bent: a crouch"


@pytest.mark.parametrize("name", ROBOTS)
def test_the_stance_is_what_the_solver_finds(name: str) -> None:
    """The angles written in the description are the solver's for its targets (the biped's
    are build_robot.py's keyframe, solved the same way independently)."""
    desc = load_robot(name)
    legs = solve_stance(desc, desc.stance.com_height, desc.stance.width)
    np.testing.assert_allclose(legs, desc.robot.stance, atol=1e-5)


@pytest.mark.parametrize("name", ROBOTS)
def test_load_cells_sit_at_the_corners_and_frames_on_the_robot(name: str) -> None:
    r = load_robot(name).robot
    for side in SIDES:
        sole = r.leg(side).sole
        R, c = sole.frame.placement.rotation, np.array(sole.frame.xyz)
        for corner, cell in zip(CELL_CORNERS, sole.cells, strict=True):
            local = R.T @ (np.array(cell.xyz) - c)
            sx, sy = (1 if corner[0] == "f" else -1), (1 if corner[1] == "l" else -1)
            np.testing.assert_allclose(local, [sx * sole.length / 2, sy * sole.width / 2, 0.0], atol=1e-12)
            assert cell.parent == sole.frame.parent and cell.name == f"{side}_cell_{corner}"
    model = build_model(r)
    imu = model.frames[model.getFrameId(r.imu.name)]
    assert imu.parentJoint == 1, "the IMU is on the floating base"
    hips = [model.frames[model.getFrameId(r.leg(s).hip.name)] for s in SIDES]
    assert all(h.parentJoint == 1 for h in hips), "the hips are fixed in the base, not moved by the legs"


@pytest.mark.parametrize("name", ["g1", "talos"])
def test_the_soles_are_the_bottom_of_the_urdf_foot_collision_geometry(name: str) -> None:
    """The sole plane is the lowest point of the foot link's collision geoms, and the sole
    rectangle lies within the bottom of that geometry (its points within 2 mm of the lowest)
    and covers most of it."""
    desc = load_robot(name)
    m = build_mujoco(desc)[0].compile()
    for side in SIDES:
        sole = desc.robot.leg(side).sole
        body = m.body(sole.frame.parent).id
        points = []
        for g in range(m.ngeom):
            if m.geom_bodyid[g] != body or m.geom_group[g] != COLLISION_GROUP:
                continue
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, m.geom_quat[g])
            if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE:
                points.append(m.geom_pos[g] - [0.0, 0.0, m.geom_size[g][0]])
            else:
                k = m.geom_dataid[g]
                verts = m.mesh_vert[m.mesh_vertadr[k] : m.mesh_vertadr[k] + m.mesh_vertnum[k]]
                points += list(verts @ R.reshape(3, 3).T + m.geom_pos[g])
        p = np.array(points)
        bottom = p[p[:, 2] < p[:, 2].min() + 0.002]
        x, y, z = sole.frame.xyz
        assert z == pytest.approx(p[:, 2].min(), abs=5e-4)
        lo, hi = bottom[:, :2].min(axis=0), bottom[:, :2].max(axis=0)
        half = np.array([sole.length, sole.width]) / 2
        assert np.all(np.array([x, y]) - half >= lo - 1e-3) and np.all(np.array([x, y]) + half <= hi + 1e-3)
        assert sole.length >= 0.95 * (hi - lo)[0] and sole.width >= 0.8 * (hi - lo)[1]


@pytest.mark.parametrize("name", ["g1", "talos"])
def test_limits_are_the_urdf_own(name: str) -> None:
    desc = load_robot(name)
    root = ET.parse(desc.robot.model_file).getroot()
    joints = {j.get("name"): j.find("limit") for j in root.iter("joint") if j.get("type") == "revolute"}
    assert set(joints) == set(desc.robot.joint_names)
    for j, limit in joints.items():
        lim = desc.limits[j]
        assert (lim.lower, lim.upper) == (float(limit.get("lower")), float(limit.get("upper")))
        assert (lim.effort, lim.velocity) == (float(limit.get("effort")), float(limit.get("velocity")))


def test_a_spec_the_file_disagrees_with_is_refused() -> None:
    from dataclasses import replace

    r = load_robot("biped").robot
    with pytest.raises(ModelError, match="no link"):
        build_model(replace(r, imu=Frame("imu2", "nowhere")))
    with pytest.raises(ModelError, match="not where the description puts it"):
        build_model(replace(r, imu=Frame("imu", "torso", (0.0, 0.0, 0.3))))
    with pytest.raises(ModelError, match="IMU"):
        build_model(replace(r, imu=Frame("imu_on_foot", "l_foot")))
    with pytest.raises(ModelError, match="in the order Pinocchio reads them"):
        build_model(replace(r, held=r.held[::-1]))


def _robot_words() -> set[str]:
    """Names of particular robots: the robots', their files', joints' and links'. ``torso``
    (the paper's word for the upper body) and ``biped`` (a kind of robot) are not."""
    words: set[str] = set()
    for name in ROBOTS:
        r = load_robot(name).robot
        words |= {name, r.model_file.name, r.base, *r.joint_names, *(f.parent for f in r.frames)}
    return words - {"torso", "biped"}


@pytest.mark.parametrize("path", sorted((ROOT / "controller").glob("*.py")), ids=lambda p: p.name)
def test_controller_code_names_no_robot(path: pathlib.Path) -> None:
    text = path.read_text()
    found = sorted(w for w in _robot_words() if re.search(rf"(?<![\w.]){re.escape(w)}(?![\w])", text))
    assert not found, f"{path.name} names {found}: put them in the robot's description"


def _two_leg_urdf(knee_axis: str) -> str:
    """A minimal URDF: a base and two legs of six joints about z, x, y, ``knee_axis``, y, x."""
    axes = ("0 0 1", "1 0 0", "0 1 0", knee_axis, "0 1 0", "1 0 0")
    inertia = '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>'
    inertial = f'<inertial><mass value="1"/>{inertia}</inertial>'
    out = [f'<robot name="two_legs"><link name="base">{inertial}</link>']
    for side, y in (("l", 0.1), ("r", -0.1)):
        parent = "base"
        for k, axis in enumerate(axes):
            link = f"{side}_link{k}"
            z = -0.2 if k in (3, 4) else 0.0
            out.append(f'<link name="{link}">{inertial}</link>')
            out.append(
                f'<joint name="{side}_j{k}" type="revolute"><parent link="{parent}"/><child link="{link}"/>'
                f'<origin xyz="0 {y if k == 0 else 0} {z}"/><axis xyz="{axis}"/>'
                '<limit lower="-1" upper="1" effort="10" velocity="1"/></joint>'
            )
            parent, y = link, 0.0
    return "".join(out) + "</robot>"


@pytest.mark.parametrize(("knee_axis", "ok"), [("0 1 0", True), ("1 0 0", False)])
def test_a_leg_must_be_hip_knee_ankle(tmp_path: pathlib.Path, knee_axis: str, ok: bool) -> None:
    """Any URDF with two six-joint legs builds; a knee that does not turn about y is refused."""
    path = tmp_path / "two_legs.urdf"
    path.write_text(_two_leg_urdf(knee_axis))

    def leg(side: str) -> Leg:
        f = Frame(f"{side}_sole", f"{side}_link5", (0.0, 0.0, -0.05))
        cells = tuple(Frame(f"{side}_cell_{c}", f"{side}_link5") for c in CELL_CORNERS)
        return Leg(tuple(f"{side}_j{k}" for k in range(6)), Sole(f, 0.2, 0.1, cells), Frame(f"{side}_hip", "base"))

    spec = RobotSpec(path, "urdf", (), "base", leg("l"), leg("r"), Frame("imu", "base"), (), (0.0,) * 12)
    if ok:
        assert build_model(spec).nv == 18
    else:
        with pytest.raises(ModelError, match="three hip joints"):
            build_model(spec)
