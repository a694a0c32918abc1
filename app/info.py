"""What the robot is: dimensions, masses, joints, servos, sensors, read from the model files.

``robot_info(seed)`` gathers the numbers from ``assets/biped.xml`` (through MuJoCo, as the
simulator sees it) and from the controller's Pinocchio model with the model errors of
``seed`` (as the controller sees it). Everything in the returned dict is plain JSON (floats,
ints, strings, lists, dicts); ``format_info`` renders it for people. ``biped-teleop info``
prints one or the other, and ``scripts/robot_table.py`` builds the tables of
``assets/README.md`` from it.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from app.paths import ROBOT_XML
from app.sim.simulation import SimConfig
from controller.model import ARM_JOINT_NAMES, CELL_NAMES, LEG_JOINT_NAMES, ModelErrors, RobotModel

# The swing step used to judge the reach of the legs (the stance / hip-width choice).
REACH_STEP_M = 0.20


def _f(x: float) -> float:
    return float(x)


def _v(a: np.ndarray) -> list[float]:
    return [float(x) for x in a]


def _geom_z_extent(m: mujoco.MjModel, d: mujoco.MjData, g: int) -> tuple[float, float]:
    """Lowest and highest world z of geom ``g`` (exact for the primitive shapes)."""
    p, R, s = d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3), m.geom_size[g]
    t = m.geom_type[g]
    if t == mujoco.mjtGeom.mjGEOM_SPHERE:
        h = s[0]
    elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:
        h = abs(R[2, 2]) * s[1] + s[0]
    elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:
        h = abs(R[2, 2]) * s[1] + s[0] * math.sqrt(max(0.0, 1.0 - R[2, 2] ** 2))
    elif t == mujoco.mjtGeom.mjGEOM_BOX:
        h = float(np.abs(R[2, :]) @ s)
    elif t == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        h = float(np.linalg.norm(R[2, :] * s))
    else:  # meshes and others: MuJoCo's bounding box (conservative)
        c, half = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
        zc = p[2] + R[2, :] @ c
        h = float(np.abs(R[2, :]) @ half)
        return float(zc - h), float(zc + h)
    return float(p[2] - h), float(p[2] + h)


def _robot_extent(m: mujoco.MjModel, d: mujoco.MjData) -> tuple[float, float]:
    lo, hi = math.inf, -math.inf
    for g in range(m.ngeom):
        if m.geom_bodyid[g] == 0:
            continue
        a, b = _geom_z_extent(m, d, g)
        lo, hi = min(lo, a), max(hi, b)
    return lo, hi


def _contact_solref(m: mujoco.MjModel, g1: int, g2: int) -> list[float] | None:
    """The solref MuJoCo itself gives a contact between geoms g1 and g2, read from the
    contacts (``mjData.contact``, public) after the robot has settled for 20 ms on its
    nominal keyframe; None if they do not touch then. How MuJoCo mixes the two geoms'
    solref (priority, ``solmix``) is its own business and has changed between releases (4.1
    dropped ``MjModel.geom_solmix``): this asks the engine instead of re-deriving its rule."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("nominal").id)
    for _ in range(20):
        mujoco.mj_step(m, d)
    pair = {g1, g2}
    for i in range(d.ncon):
        if {int(d.contact.geom1[i]), int(d.contact.geom2[i])} == pair:
            return _v(d.contact.solref[i])
    return None


def _servo(m: mujoco.MjModel, joint_id: int) -> dict[str, Any]:
    """The actuators driving one joint, summarised as a servo."""
    kp = kv = 0.0
    kinds = []
    for a in range(m.nu):
        if m.actuator_trnid[a, 0] != joint_id or m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            continue
        dyn, gain = m.actuator_dyntype[a], m.actuator_gainprm[a, 0]
        if dyn == mujoco.mjtDyn.mjDYN_INTEGRATOR:
            kinds.append("intvelocity")
            kp += gain
        elif m.actuator_biasprm[a, 1] != 0.0:  # position servo: bias -kp q - kv qdot
            kinds.append("position")
            kp += gain
            kv += -m.actuator_biasprm[a, 2]
        else:  # velocity servo: gain kv, bias -kv qdot
            kinds.append("velocity")
            kv += gain
    command = "velocity" if "intvelocity" in kinds else "position"
    return {"command": command, "actuators": kinds, "kp": _f(kp), "kv": _f(kv)}


def robot_info(seed: int | None = 0) -> dict[str, Any]:
    """The robot's description as plain JSON data; ``seed`` selects the controller's model
    errors (``None``: no model error)."""
    m = mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    d = mujoco.MjData(m)
    key = m.key("nominal").id

    # Height: straight legs (q = 0), torso upright, soles on the ground.
    d.qpos[:] = m.qpos0
    d.qpos[3:7] = [1.0, 0.0, 0.0, 0.0]
    mujoco.mj_kinematics(m, d)
    lo, hi = _robot_extent(m, d)
    hip_to_sole = float(d.body("l_thigh").xpos[2] - d.site("l_sole").xpos[2])
    mujoco.mj_comPos(m, d)
    com_q0 = float(d.subtree_com[1][2] - lo)

    # Nominal keyframe.
    mujoco.mj_resetDataKeyframe(m, d, key)
    mujoco.mj_forward(m, d)
    feet = {name: _v(d.site(f"{s}_sole").xpos) for name, s in (("left", "l"), ("right", "r"))}
    ground = float(np.mean([feet["left"][2], feet["right"][2]]))
    com = d.subtree_com[1].copy()
    hips = {s: d.body(f"{s}_hip_yaw_link").xpos.copy() for s in "lr"}
    sole = m.geom("l_sole")
    cell_pos = {c: _v(m.site(f"l_cell_{c}").pos) for c in CELL_NAMES}

    # Leg segments from the body offsets (joint centres).
    thigh = float(np.linalg.norm(m.body("l_shank").pos))
    shank = float(np.linalg.norm(m.body("l_ankle_link").pos))
    ankle_h = float(-m.site("l_sole").pos[2])

    # Reach: pelvis centred over the support (left) sole at the nominal hip height, the
    # swing (right) ankle at REACH_STEP_M ahead, at the nominal stance width.
    hip_y = float(abs(hips["l"][1] - d.xpos[1][1]))
    stance = float(feet["left"][1] - feet["right"][1])
    hip_z = float(hips["l"][2] - ground)
    swing_hip = np.array([0.0, feet["left"][1] - hip_y, hip_z])
    target = np.array([REACH_STEP_M, feet["right"][1], ankle_h])
    reach = float(np.linalg.norm(target - swing_hip))

    joints = []
    for n in LEG_JOINT_NAMES + ARM_JOINT_NAMES:
        j = m.joint(n)
        joints.append(
            {
                "name": n,
                "group": "leg" if n in LEG_JOINT_NAMES else "arm",
                "axis": _v(j.axis),
                "range_rad": _v(j.range),
                "torque_limit_Nm": _f(m.jnt_actfrcrange[j.id][1]) if m.jnt_actfrclimited[j.id] else None,
                "nominal_rad": _f(d.qpos[j.qposadr[0]]),
                "damping": _f(m.dof_damping[j.dofadr[0]]),
                "armature": _f(m.dof_armature[j.dofadr[0]]),
                "servo": _servo(m, j.id),
            }
        )

    robot = RobotModel(ROBOT_XML, ModelErrors(seed=seed))
    links = []
    for b in range(1, m.nbody):
        parent_joint = m.body_jntadr[b]
        jname = m.joint(parent_joint).name if parent_joint >= 0 else ""
        pj = int(robot.model.getJointId(jname))
        links.append(
            {
                "name": m.body(b).name,
                "joint": jname,
                "mass_kg": _f(m.body_mass[b]),
                "com_m": _v(m.body_ipos[b]),
                "inertia_kgm2": _v(m.body_inertia[b]),
                "controller_mass_kg": _f(robot.model.inertias[pj].mass),
                "controller_com_offset_m": _v(robot.com_offset[pj]),
            }
        )

    cfg = SimConfig()
    sole_geom = m.geom("l_sole").id
    floor = m.geom("floor").id
    return {
        "robot_xml": str(ROBOT_XML),
        "mass_kg": _f(m.body_mass.sum()),
        "height_m": hi - lo,
        "com_height_m": _f(com[2] - ground),
        "com_height_straight_legs_m": com_q0,
        "com_nominal_m": _v(com - np.array([0.0, 0.0, ground])),
        "foot_size_m": [_f(2 * sole.size[0]), _f(2 * sole.size[1])],
        "sole_thickness_m": _f(2 * sole.size[2]),
        "dof": {"legs": len(LEG_JOINT_NAMES), "arms": len(ARM_JOINT_NAMES), "base": 6, "total": int(m.nv)},
        "feet": feet,
        "stance_width_m": stance,
        "hip_width_m": _f(np.linalg.norm(hips["l"] - hips["r"])),
        "hip_height_m": hip_z,
        "hip_below_torso_m": _f(-m.body("l_hip_yaw_link").pos[2]),
        "leg_m": {
            "thigh": thigh,
            "shank": shank,
            "ankle_height": ankle_h,
            "hip_to_sole_straight": hip_to_sole,
        },
        "reach": {
            "step_m": REACH_STEP_M,
            "hip_to_ankle_m": reach,
            "leg_m": thigh + shank,
            "fraction": reach / (thigh + shank),
            "assumes": "pelvis centred over the support sole at the nominal hip height, swing ankle "
            f"{REACH_STEP_M:g} m ahead at the nominal stance width",
        },
        "load_cells": {
            "per_sole": len(CELL_NAMES),
            "order": list(CELL_NAMES),
            "positions_in_sole_m": cell_pos,
            "full_scale_N": cfg.cell_full_scale,
            "noise_sigma_N": cfg.cell_noise * cfg.cell_full_scale,
            "model": "rigid sole plate on four equal cells (statics of the sole's contact wrench)",
        },
        "imu": {
            "site": "imu",
            "position_in_torso_m": _v(m.site("imu").pos),
            "gyro_noise_sigma_rad_s": cfg.gyro_noise,
            "attitude_noise_sigma_rad": cfg.attitude_noise,
            "attitude_noise_tau_s": cfg.attitude_tau,
        },
        "encoders": "exact joint angles",
        "timing": {
            "physics_dt_s": _f(m.opt.timestep),
            "control_dt_s": _f(m.opt.timestep * cfg.substeps),
            "integrator": mujoco.mjtIntegrator(m.opt.integrator).name.removeprefix("mjINT_").lower(),
        },
        "contact": {
            "sole_solref": _v(m.geom_solref[sole_geom]),
            "floor_solref": _v(m.geom_solref[floor]),
            "sole_floor_solref": _contact_solref(m, sole_geom, floor),
            "sole_floor_solref_from": f"MuJoCo {mujoco.__version__}'s contacts (its mixing rule is version-dependent)",
            "sole_solimp": _v(m.geom_solimp[sole_geom][:3]),
            "friction": _v(m.geom_friction[sole_geom]),
        },
        "joints": joints,
        "links": links,
        "model_error": {
            "seed": seed,
            "mass_error": robot.errors.mass_error,
            "com_error": robot.errors.com_error,
            "true_mass_kg": robot.true_mass,
            "controller_mass_kg": robot.mass,
        },
    }


def format_info(d: dict[str, Any]) -> str:
    """``robot_info``'s dict as a few lines of text for people."""
    me = d["model_error"]
    legs = d["leg_m"]
    r = d["reach"]
    fl, fr = d["feet"]["left"], d["feet"]["right"]
    lines = [
        "Biped robot",
        f"  mass            {d['mass_kg']:.2f} kg, height {d['height_m']:.3f} m (straight legs)",
        f"  COM height      {d['com_height_m']:.3f} m (nominal crouch; "
        f"{d['com_height_straight_legs_m']:.3f} m with straight legs)",
        f"  DoF             {d['dof']['legs']} legs + {d['dof']['arms']} arms (+ 6 floating base)",
        f"  soles           {d['foot_size_m'][0]:.2f} x {d['foot_size_m'][1]:.2f} m, "
        f"centres ({fl[0]:+.3f}, {fl[1]:+.3f}) and ({fr[0]:+.3f}, {fr[1]:+.3f}) m",
        f"  stance width    {d['stance_width_m']:.3f} m between sole centres; hips {d['hip_width_m']:.3f} m apart",
        f"  legs            thigh {legs['thigh']:.2f} m + shank {legs['shank']:.2f} m, "
        f"ankle {legs['ankle_height']:.2f} m above the sole",
        f"  reach           a {r['step_m']:.2f} m step needs {r['hip_to_ankle_m']:.3f} m of "
        f"{r['leg_m']:.2f} m ({100 * r['fraction']:.0f} %)",
        f"  load cells      {d['load_cells']['per_sole']} per sole, {d['load_cells']['full_scale_N']:g} N "
        f"full scale, noise {d['load_cells']['noise_sigma_N']:g} N",
        f"  IMU             gyro noise {d['imu']['gyro_noise_sigma_rad_s']:g} rad/s, attitude "
        f"{d['imu']['attitude_noise_sigma_rad']:g} rad (tau {d['imu']['attitude_noise_tau_s']:g} s)",
        f"  timing          physics {1000 * d['timing']['physics_dt_s']:g} ms ({d['timing']['integrator']}), "
        f"control {1000 * d['timing']['control_dt_s']:g} ms",
        f"  model error     seed {me['seed']}: mass +-{100 * me['mass_error']:g} %, COM +-"
        f"{100 * me['com_error']:g} % of link size; controller mass {me['controller_mass_kg']:.3f} kg",
        f"  sole contact    solref {d['contact']['sole_solref'][0]:g} on the sole, "
        f"{d['contact']['sole_floor_solref'][0]:g} in effect against the floor",
        "Joints (range rad, torque N m, servo kp / kv, nominal rad)",
    ]
    for j in d["joints"]:
        lo, hi = j["range_rad"]
        tau = "-" if j["torque_limit_Nm"] is None else f"{j['torque_limit_Nm']:g}"
        s = j["servo"]
        lines.append(
            f"  {j['name']:<17} [{lo:+.2f}, {hi:+.2f}]  {tau:>4}  {s['command']:<8} "
            f"{s['kp']:g} / {s['kv']:g}  {j['nominal_rad']:+.3f}"
        )
    return "\n".join(lines)
