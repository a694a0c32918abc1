"""Generate ``assets/biped.xml``: the paper's 65 kg, 1.62 m biped (section V-A).

The robot's dimensions, masses, ranges and torque limits live in the tables below, and
the nominal standing posture (COM at H_G = 0.765 m, torso upright, feet flat and level,
COM above the midpoint of the soles) is solved numerically with MuJoCo and written as the
keyframe ``nominal``. Run ``python scripts/build_robot.py`` after changing a number; the
tests check the properties of the file it writes.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass

import mujoco
import numpy as np

OUT = pathlib.Path(__file__).resolve().parents[1] / "assets" / "biped.xml"

H_G = 0.765  # nominal COM height [m], paper section III-C
STANCE_Y = 0.16  # sole centre |y| in the nominal stance [m] (0.32 m between sole centres)
HIP_Y = 0.12  # hip joint |y| [m]
HIP_Z = -0.08  # hip joints below the torso frame origin [m]
THIGH = 0.40  # hip to knee [m]
SHANK = 0.40  # knee to ankle [m]
ANKLE_Z = 0.08  # ankle axes above the sole [m]
FOOT = (0.30, 0.24, 0.03)  # sole length, width, thickness [m] (paper: 0.30 x 0.24)


@dataclass(frozen=True)
class Joint:
    """One leg joint: name suffix, axis, range [rad] and torque limit [N m]."""

    name: str
    axis: str
    lo: float
    hi: float
    torque: float


# Left leg; the right leg mirrors the roll and yaw ranges.
LEG = [
    Joint("hip_yaw", "0 0 1", -0.6, 0.6, 100.0),
    Joint("hip_roll", "1 0 0", -0.7, 0.9, 250.0),
    Joint("hip_pitch", "0 1 0", -1.9, 0.7, 250.0),
    Joint("knee", "0 1 0", 0.0, 2.4, 300.0),
    Joint("ankle_pitch", "0 1 0", -1.0, 0.8, 200.0),
    Joint("ankle_roll", "1 0 0", -0.6, 0.6, 150.0),
]
ARM = [
    Joint("shoulder_pitch", "0 1 0", -2.5, 1.0, 60.0),
    Joint("shoulder_roll", "1 0 0", -0.3, 2.0, 60.0),
    Joint("shoulder_yaw", "0 0 1", -1.5, 1.5, 40.0),
    Joint("elbow", "0 1 0", -2.3, 0.0, 40.0),
]
ARM_POSE = {"shoulder_pitch": 0.1, "shoulder_roll": 0.18, "shoulder_yaw": 0.0, "elbow": -0.35}

# Link masses [kg] (sum 65.0) and the servo gains of the joint velocity servos.
MASS = {
    "torso": 31.0,
    "hip_yaw": 0.9,
    "hip_roll": 1.1,
    "thigh": 5.0,
    "shank": 3.0,
    "ankle": 0.5,
    "foot": 1.5,
    "upper_arm_a": 0.4,
    "upper_arm_b": 0.4,
    "upper_arm": 2.2,
    "forearm": 2.0,
}
SERVO_KP = 4000.0  # integrated-velocity (position) gain [N m/rad]
SERVO_KV = 800.0  # velocity gain [N m s/rad]
ARM_KP, ARM_KV = 400.0, 20.0


def box_inertia(m: float, sx: float, sy: float, sz: float) -> str:
    """Diagonal inertia of a solid box of full sizes sx, sy, sz [kg m^2]."""
    return f"{m * (sy**2 + sz**2) / 12:.6f} {m * (sx**2 + sz**2) / 12:.6f} {m * (sx**2 + sy**2) / 12:.6f}"


def cyl_inertia(m: float, r: float, h: float) -> str:
    """Diagonal inertia of a solid cylinder along z [kg m^2]."""
    ixx = m * (3 * r**2 + h**2) / 12
    return f"{ixx:.6f} {ixx:.6f} {m * r**2 / 2:.6f}"


def joint_xml(side: str, j: Joint) -> str:
    lo, hi = j.lo, j.hi
    if side == "r" and j.name in ("hip_yaw", "hip_roll", "ankle_roll", "shoulder_roll", "shoulder_yaw"):
        lo, hi = -hi, -lo
    return (
        f'<joint name="{side}_{j.name}" axis="{j.axis}" range="{lo:g} {hi:g}" '
        f'actuatorfrcrange="{-j.torque:g} {j.torque:g}"/>'
    )


def leg_xml(side: str) -> str:
    s = 1 if side == "l" else -1
    j = {x.name: joint_xml(side, x) for x in LEG}
    fl, fw, ft = FOOT
    cells = "".join(
        f'<site name="{side}_cell_{n}" pos="{sx * fl / 2:g} {sy * fw / 2:g} {-ANKLE_Z:g}" size="0.008" rgba="1 0.5 0 1"/>'
        for n, sx, sy in (("fl", 1, 1), ("fr", 1, -1), ("rl", -1, 1), ("rr", -1, -1))
    )
    return f"""
    <body name="{side}_hip_yaw_link" pos="0 {s * HIP_Y:g} {HIP_Z:g}">
      {j["hip_yaw"]}
      <inertial pos="0 0 0" mass="{MASS["hip_yaw"]}" diaginertia="{cyl_inertia(MASS["hip_yaw"], 0.05, 0.06)}"/>
      <body name="{side}_hip_roll_link">
        {j["hip_roll"]}
        <inertial pos="0 0 0" mass="{MASS["hip_roll"]}" diaginertia="{box_inertia(MASS["hip_roll"], 0.10, 0.08, 0.08)}"/>
        <geom class="visual" type="box" size="0.05 0.04 0.04"/>
        <body name="{side}_thigh">
          {j["hip_pitch"]}
          <inertial pos="0 0 {-0.16:g}" mass="{MASS["thigh"]}" diaginertia="{cyl_inertia(MASS["thigh"], 0.06, THIGH)}"/>
          <geom class="limb" type="capsule" fromto="0 0 -0.05 0 0 {-THIGH + 0.05:g}" size="0.055"/>
          <body name="{side}_shank" pos="0 0 {-THIGH:g}">
            {j["knee"]}
            <inertial pos="0 0 {-0.15:g}" mass="{MASS["shank"]}" diaginertia="{cyl_inertia(MASS["shank"], 0.045, SHANK)}"/>
            <geom class="limb" type="capsule" fromto="0 0 -0.04 0 0 {-SHANK + 0.06:g}" size="0.045"/>
            <body name="{side}_ankle_link" pos="0 0 {-SHANK:g}">
              {j["ankle_pitch"]}
              <inertial pos="0 0 0" mass="{MASS["ankle"]}" diaginertia="{box_inertia(MASS["ankle"], 0.06, 0.06, 0.06)}"/>
              <body name="{side}_foot">
                {j["ankle_roll"]}
                <inertial pos="0 0 {-ANKLE_Z + 0.03:g}" mass="{MASS["foot"]}" diaginertia="{box_inertia(MASS["foot"], fl, fw, 0.06)}"/>
                <geom class="visual" type="box" pos="0 0 -0.03" size="0.05 0.04 0.035"/>
                <geom name="{side}_sole" class="sole" type="box" size="{fl / 2:g} {fw / 2:g} {ft / 2:g}" pos="0 0 {-ANKLE_Z + ft / 2:g}"/>
                <site name="{side}_sole" pos="0 0 {-ANKLE_Z:g}" size="0.01" rgba="0 1 0 1"/>
                {cells}
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>"""


def arm_xml(side: str) -> str:
    s = 1 if side == "l" else -1
    j = {x.name: joint_xml(side, x) for x in ARM}
    return f"""
    <body name="{side}_upper_arm_a" pos="0 {s * 0.21:g} 0.40">
      {j["shoulder_pitch"]}
      <inertial pos="0 0 0" mass="{MASS["upper_arm_a"]}" diaginertia="0.0004 0.0004 0.0004"/>
      <body name="{side}_upper_arm_b">
        {j["shoulder_roll"]}
        <inertial pos="0 0 0" mass="{MASS["upper_arm_b"]}" diaginertia="0.0004 0.0004 0.0004"/>
        <body name="{side}_upper_arm">
          {j["shoulder_yaw"]}
          <inertial pos="0 0 -0.13" mass="{MASS["upper_arm"]}" diaginertia="{cyl_inertia(MASS["upper_arm"], 0.04, 0.28)}"/>
          <geom class="limb_nocol" type="capsule" fromto="0 0 -0.02 0 0 -0.26" size="0.04"/>
          <body name="{side}_forearm" pos="0 0 -0.28">
            {j["elbow"]}
            <inertial pos="0 0 -0.14" mass="{MASS["forearm"]}" diaginertia="{cyl_inertia(MASS["forearm"], 0.035, 0.30)}"/>
            <geom class="limb_nocol" type="capsule" fromto="0 0 -0.02 0 0 -0.24" size="0.035"/>
            <geom class="limb_nocol" type="sphere" pos="0 0 -0.28" size="0.045"/>
          </body>
        </body>
      </body>
    </body>"""


def actuators_xml() -> str:
    out = []
    for side in ("l", "r"):
        for j in LEG:
            n = f"{side}_{j.name}"
            out.append(f'<intvelocity name="{n}_pos" joint="{n}" kp="{SERVO_KP:g}" actrange="-3.2 3.2"/>')
            out.append(f'<velocity name="{n}_vel" joint="{n}" kv="{SERVO_KV:g}"/>')
    for side in ("l", "r"):
        for j in ARM:
            n = f"{side}_{j.name}"
            out.append(f'<position name="{n}_pos" joint="{n}" kp="{ARM_KP:g}" kv="{ARM_KV:g}"/>')
    return "\n    ".join(out)


def document(keyframe: str = "") -> str:
    return f"""<!-- Generated by scripts/build_robot.py: edit that file, not this one. -->
<mujoco model="biped">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <visual><global offwidth="1280" offheight="960"/></visual>
  <default>
    <joint damping="0.5" armature="0.05"/>
    <!-- Robot geoms collide with the world (bit 1) but not with each other; the soles
         also collide with each other (bit 4) so that the feet cannot pass through. -->
    <geom contype="2" conaffinity="1" friction="1.0 0.02 0.001" rgba="0.75 0.78 0.82 1" density="0"/>
    <default class="visual"><geom contype="0" conaffinity="0"/></default>
    <default class="limb"><geom rgba="0.55 0.6 0.68 1"/></default>
    <default class="limb_nocol"><geom contype="0" conaffinity="0" rgba="0.55 0.6 0.68 1"/></default>
    <default class="sole"><geom contype="6" conaffinity="5" solref="0.004 1" rgba="0.2 0.22 0.25 1"/></default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.85 0.87 0.9" rgb2="0.75 0.78 0.82" width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light pos="0 -2 4" dir="0 0.4 -1" directional="true"/>
    <geom name="floor" type="plane" size="20 20 0.1" material="grid" contype="1" conaffinity="2"/>
    <body name="torso" pos="0 0 1.0">
      <freejoint name="root"/>
      <inertial pos="0 0 0.15" mass="{MASS["torso"]}" diaginertia="1.10 0.95 0.35"/>
      <geom name="pelvis" type="box" size="0.10 0.17 0.07" rgba="0.35 0.4 0.5 1"/>
      <geom name="chest" type="box" pos="0 0 0.27" size="0.11 0.17 0.17" rgba="0.35 0.4 0.5 1"/>
      <geom name="head" type="sphere" pos="0 0 0.57" size="0.09" rgba="0.8 0.82 0.85 1"/>
      <geom class="visual" type="capsule" fromto="0 0 0.44 0 0 0.49" size="0.04"/>
      <site name="imu" pos="0 0 0.20" size="0.02" rgba="1 0 0 1"/>
      {leg_xml("l")}
      {leg_xml("r")}
      {arm_xml("l")}
      {arm_xml("r")}
    </body>
  </worldbody>
  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
  </sensor>
  <actuator>
    {actuators_xml()}
  </actuator>
  {keyframe}
</mujoco>
"""


def solve_nominal(model: mujoco.MjModel) -> np.ndarray:
    """Torso height and x, and leg angles with feet flat at (0, +-STANCE_Y), COM z = H_G."""
    data = mujoco.MjData(model)

    def jid(n: str) -> int:
        return model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)]

    def qpos_of(x: np.ndarray) -> np.ndarray:
        px, pz, bend, roll = x
        q = model.qpos0.copy()
        q[0:3] = [px, 0.0, pz]
        q[3:7] = [1, 0, 0, 0]
        for side in ("l", "r"):
            for name, val in ARM_POSE.items():
                sgn = -1 if side == "r" and name in ("shoulder_roll", "shoulder_yaw") else 1
                q[jid(f"{side}_{name}")] = sgn * val
        return q, px, pz, bend, roll

    def legs_ik(q: np.ndarray) -> np.ndarray:
        # Damped Gauss-Newton on both soles: position (0, +-STANCE_Y, 0), orientation identity.
        for _ in range(100):
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            err, jac = [], []
            for side, y in (("l", STANCE_Y), ("r", -STANCE_Y)):
                sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{side}_sole")
                jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
                mujoco.mj_jacSite(model, data, jp, jr, sid)
                R = data.site_xmat[sid].reshape(3, 3)
                err.append(np.array([0.0, y, 0.0]) - data.site_xpos[sid])
                err.append(-0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]))
                jac += [jp, jr]
            e, J = np.concatenate(err), np.vstack(jac)[:, 6:18]
            if np.linalg.norm(e) < 1e-13:
                break
            dq = np.linalg.lstsq(J, e, rcond=None)[0]
            q[7:19] += dq
        return q

    # Solve torso x and z so that the COM is at (0, 0, H_G); feet placed by IK.
    x = np.array([0.0, 0.80])
    for _ in range(60):
        q = model.qpos0.copy()
        q, *_ = qpos_of(np.array([x[0], x[1], 0.0, 0.0]))
        # bent-knee initial guess for the IK
        for side in ("l", "r"):
            q[jid(f"{side}_hip_pitch")] = -0.6
            q[jid(f"{side}_knee")] = 1.2
            q[jid(f"{side}_ankle_pitch")] = -0.6
        q = legs_ik(q)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        com = data.subtree_com[1]
        r = np.array([com[0], com[2] - H_G])
        if np.linalg.norm(r) < 1e-12:
            break
        x = x - r  # the COM moves one for one with the torso here (legs adjust)
    return q


def main() -> None:
    model = mujoco.MjModel.from_xml_string(document())
    q = solve_nominal(model)
    nu_act = 12  # one integrated-velocity state per leg joint
    act = []
    for i in range(model.nu):
        if model.actuator_dyntype[i] == mujoco.mjtDyn.mjDYN_INTEGRATOR:
            act.append(q[model.jnt_qposadr[model.actuator_trnid[i, 0]]])
    assert len(act) == nu_act
    ctrl = np.zeros(model.nu)
    for i in range(model.nu):
        if (
            model.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_FIXED
            and model.actuator_biastype[i] == mujoco.mjtBias.mjBIAS_AFFINE
            and model.actuator_dyntype[i] == mujoco.mjtDyn.mjDYN_NONE
            and model.actuator_biasprm[i, 1] != 0
        ):
            ctrl[i] = q[model.jnt_qposadr[model.actuator_trnid[i, 0]]]
    fmt = lambda v: " ".join(f"{x:.12g}" for x in v)  # noqa: E731
    key = f'<keyframe>\n    <key name="nominal" qpos="{fmt(q)}" act="{fmt(act)}" ctrl="{fmt(ctrl)}"/>\n  </keyframe>'
    OUT.write_text(document(key))
    model = mujoco.MjModel.from_xml_path(str(OUT))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    print(f"wrote {OUT}: mass {sum(model.body_mass):.3f} kg, COM {data.subtree_com[1].round(4)}")
    for n in ("l_hip_pitch", "l_knee", "l_ankle_pitch", "l_hip_roll"):
        print(n, round(float(q[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)]]), 4))


if __name__ == "__main__":
    main()
