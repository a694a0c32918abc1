"""Each robot stands under its joint servos alone, and its servos do what the description says.

No controller runs here: the robot is released at its keyframe ``nominal`` with zero
velocity commands, so the integrated-velocity servos hold the stance and the position
servos the posture. For 5 s it must keep both soles flat on the floor, its COM over the
support polygon and its base upright, touching the floor with nothing but the soles.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from app.robots import build_mujoco, load_robot
from app.robots.measure import free_inertia, stand
from app.robots.mujoco_model import SimNames
from controller.robot import SIDES

ROBOTS = ("biped", "g1", "talos")
_BUILT: dict[str, tuple[mujoco.MjModel, SimNames]] = {}


def built(name: str) -> tuple[mujoco.MjModel, SimNames]:
    """Each robot's MuJoCo model, built once per module."""
    if name not in _BUILT:
        spec, names = build_mujoco(load_robot(name))
        _BUILT[name] = (spec.compile(), names)
    return _BUILT[name]


@pytest.mark.parametrize("name", ROBOTS)
def test_stands_five_seconds_under_its_servos(name: str) -> None:
    m, names = built(name)
    sole = load_robot(name).robot.left.sole
    s = stand(m, names, 5.0)
    assert s.foreign == (), "only the soles touch the floor, and nothing else touches anything"
    assert s.sole_lift < 1e-3 and s.sole_tilt < 0.01, "soles flat on the floor"
    assert s.min_sole_force > 0.2 * 9.81 * m.body_mass.sum() / 2, "both soles carry weight"
    assert s.com_margin > 0.25 * sole.length, "COM well inside the support polygon"
    assert s.com_drift < 0.05 * sole.length, f"COM drifted {1000 * s.com_drift:.1f} mm"
    assert s.tilt < 0.03, f"base tilted {s.tilt:.3f} rad"


def test_stand_sees_a_fall() -> None:
    """The measurement itself: the G1 released with its knees limp falls, and stand says so."""
    m, names = built("g1")
    limp = copy.copy(m)
    for a in names.leg_position_actuators + names.leg_velocity_actuators:
        limp.actuator_gainprm[limp.actuator(a).id, 0] = 0.0
        limp.actuator_biasprm[limp.actuator(a).id, :3] = 0.0
    s = stand(limp, names, 1.5)
    assert s.foreign != () or s.tilt > 0.3 or s.com_margin < 0.0


def lifted(m: mujoco.MjModel, names: SimNames) -> mujoco.MjData:
    """The robot 1.5 m up, in free fall: no contact, no gravity torque at the joints."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(names.keyframe).id)
    d.qpos[m.joint(names.root_joint).qposadr[0] + 2] += 1.5
    mujoco.mj_forward(m, d)
    return d


def command(
    m: mujoco.MjModel, names: SimNames, d: mujoco.MjData, joint: str, u: float, seconds: float
) -> tuple[np.ndarray, np.ndarray]:
    """Hold the velocity command ``u`` on one leg joint; the joint's velocity [rad/s] and
    actuator torque [N m] after every 1 ms step."""
    k = names.legs.index(joint)
    pos, vel = m.actuator(names.leg_position_actuators[k]).id, m.actuator(names.leg_velocity_actuators[k]).id
    dof = m.joint(joint).dofadr[0]
    v, torque = [], []
    for _ in range(round(seconds / m.opt.timestep)):
        d.ctrl[pos] = d.ctrl[vel] = u
        mujoco.mj_step(m, d)
        assert d.ncon == 0, "still in the air"
        v.append(d.qvel[dof])
        torque.append(d.qfrc_actuator[dof])
    return np.array(v), np.array(torque)


@pytest.mark.parametrize("name", ["g1", "talos"])
def test_no_servo_can_chatter_when_its_torque_clamps(name: str) -> None:
    """A servo whose torque clamps loses MuJoCo's implicit damping and chatters at 500 Hz
    once kv dt / I > 2 (I: the inertia it drives). The biped's ankles are the known
    exception (kv 800, assets/README.md); the G1's and Talos' gains are chosen below it."""
    m, names = built(name)
    desc = load_robot(name)
    for joint, inertia in free_inertia(m, names).items():
        servo, i = desc.servo_of(joint)
        assert servo.kv[i] * m.opt.timestep / inertia < 2.0, joint


@pytest.mark.parametrize("name", ["g1", "talos"])
def test_every_free_leg_joint_tracks_a_velocity_step(name: str) -> None:
    m, names = built(name)
    for joint in names.legs[:6]:
        v, _ = command(m, names, lifted(m, names), joint, 0.5, 0.1)
        assert np.abs(v[20:] - 0.5).max() < 0.1 * 0.5, f"{joint}: within 10 % after 20 ms"
        assert np.abs(np.diff(v[20:])).max() < 0.01, f"{joint}: no chatter"


@pytest.mark.parametrize("name", ["g1", "talos"])
def test_leg_commands_and_torques_stay_within_the_urdf_limits(name: str) -> None:
    """A command beyond the joint's URDF velocity limit is executed at the limit (the
    integrated target moves at it), and the servo torque never exceeds the effort limit."""
    m, names = built(name)
    desc = load_robot(name)
    for joint in (names.legs[3], names.legs[4]):  # the knee and the ankle pitch
        lim = desc.limits[joint]
        d = lifted(m, names)
        act = m.actuator_actadr[m.actuator(f"{joint}_pos").id]
        d.qpos[m.joint(joint).qposadr[0]] = d.act[act] = lim.lower + 0.1
        seconds = 0.01
        v, torque = command(m, names, d, joint, 10 * lim.velocity, seconds)
        assert d.act[act] - (lim.lower + 0.1) == pytest.approx(lim.velocity * seconds, rel=1e-9)
        assert v.max() < 1.25 * lim.velocity
        # actuatorfrcrange clamps the sum of the joint's actuators (qfrc_actuator), not each one.
        assert np.abs(torque).max() == pytest.approx(lim.effort, rel=1e-9)


@pytest.mark.parametrize("name", ROBOTS)
def test_the_keyframe_is_the_stance_with_the_soles_on_the_floor(name: str) -> None:
    m, names = built(name)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(names.keyframe).id)
    mujoco.mj_forward(m, d)
    r = load_robot(name).robot
    for side in SIDES:
        site = d.site(names.sole_sites[side])
        assert abs(site.xpos[2]) < 1e-6  # the stance's angles are given to 1e-6 rad
        np.testing.assert_allclose(site.xmat.reshape(3, 3), np.eye(3), atol=1e-5)
    q = [d.qpos[m.joint(j).qposadr[0]] for j in names.joints]
    np.testing.assert_allclose(q, r.q_nominal(), atol=1e-9)
    held = {m.actuator(a).id: angle for a, (_, angle) in zip(names.held_actuators, r.held, strict=True)}
    np.testing.assert_allclose([d.ctrl[a] for a in held], list(held.values()))
    integrated = [d.act[m.actuator_actadr[m.actuator(a).id]] for a in names.leg_position_actuators]
    np.testing.assert_allclose(integrated, r.stance, atol=1e-9)
