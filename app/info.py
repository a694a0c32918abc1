"""What a robot is: dimensions, masses, joints, servos, sensors, as the models see them.

``robot_info(robot, seed)`` gathers the numbers of a described robot (``assets/robots/``)
from its MuJoCo model (as the simulator sees it), its Pinocchio model with the model errors
of ``seed`` (as the controller sees it), and the controller's size-tied parameters as the
rules of ``controller/config.py`` set them for it. Everything in the returned dict is plain
JSON; ``format_info`` renders it for people. ``biped-teleop info [--robot NAME]`` prints one
or the other, ``scripts/robot_table.py`` builds the biped's tables of ``assets/README.md``,
and a track for a robot can be written from its ``feet``, ``stance_width_m`` and
``leg_m`` (``app.tracks.generator.Stance``).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from app.robots import build_mujoco, load_robot
from app.robots.sizes import robot_dimensions
from app.sim.simulation import SimConfig
from controller import ControllerConfig
from controller.model import CELL_NAMES, ModelErrors, RobotModel
from controller.robot import ANKLE_PITCH, KNEE

# The step used to judge the legs' reach, as a fraction of the leg (0.20 m on the paper's robot).
REACH_STEP = 0.25


def _v(a: np.ndarray) -> list[float]:
    return [float(x) for x in a]


def _geom_z_extent(m: mujoco.MjModel, d: mujoco.MjData, g: int) -> tuple[float, float]:
    """Lowest and highest world z of geom ``g`` (exact for primitives and meshes)."""
    p, R, s = d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3), m.geom_size[g]
    t = m.geom_type[g]
    if t == mujoco.mjtGeom.mjGEOM_MESH:
        k = m.geom_dataid[g]
        z = m.mesh_vert[m.mesh_vertadr[k] : m.mesh_vertadr[k] + m.mesh_vertnum[k]] @ R[2] + p[2]
        return float(z.min()), float(z.max())
    if t == mujoco.mjtGeom.mjGEOM_SPHERE:
        h = s[0]
    elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:
        h = abs(R[2, 2]) * s[1] + s[0]
    elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:
        h = abs(R[2, 2]) * s[1] + s[0] * math.sqrt(max(0.0, 1.0 - R[2, 2] ** 2))
    elif t == mujoco.mjtGeom.mjGEOM_BOX:
        h = float(np.abs(R[2, :]) @ s)
    else:  # ellipsoids and others: MuJoCo's bounding box (conservative)
        c, half = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
        zc = p[2] + R[2, :] @ c
        h = float(np.abs(R[2, :]) @ half)
        return float(zc - h), float(zc + h)
    return float(p[2] - h), float(p[2] + h)


def _contact_solref(m: mujoco.MjModel, key: int, g1: int, g2: int) -> list[float] | None:
    """The solref MuJoCo itself gives a contact between geoms g1 and g2, read from the
    contacts (``mjData.contact``, public) after the robot has settled for 20 ms on its
    nominal keyframe; None if they do not touch then. How MuJoCo mixes the two geoms'
    solref (priority, ``solmix``) is its own business and has changed between releases (4.1
    dropped ``MjModel.geom_solmix``): this asks the engine instead of re-deriving its rule."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, key)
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
    return {"command": command, "actuators": kinds, "kp": float(kp), "kv": float(kv)}


def _controller_parameters(cfg: ControllerConfig) -> dict[str, float]:
    """The size-tied controller parameters as the rules set them (a few, for reading)."""
    d = cfg.dev
    return {
        "h_g_m": cfg.com.h_g,
        "a_lim_m_s2": cfg.com.a_lim,
        "k_p_1_s2": cfg.com.k_p,
        "v_lim_m_s": cfg.p.v_lim,
        "omega_lim_rad_s": cfg.p.omega_lim,
        "lift_height_m": cfg.modes.lift_height,
        "reach_max_m": d.reach_max,
        "swing_height_max_m": d.swing_height_max,
        "swing_reach_ahead_m": d.swing_reach_ahead,
        "swing_reach_behind_m": d.swing_reach_behind,
        "feet_min_apart_m": d.feet_min_apart,
        "swing_yaw_max_rad": d.swing_yaw_max,
    }


def robot_info(robot: str = "biped", seed: int | None = 0) -> dict[str, Any]:
    """The robot's description as plain JSON data; ``seed`` selects the controller's model
    errors (``None``: no model error)."""
    desc = load_robot(robot)
    spec = desc.robot
    mj_spec, names = build_mujoco(desc)
    m = mj_spec.compile()
    d = mujoco.MjData(m)
    key = m.key(names.keyframe).id
    base = int(m.jnt_bodyid[m.joint(names.root_joint).id])
    drawn = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0 and m.geom_group[g] in names.drawn_groups]
    model = RobotModel(spec, ModelErrors(seed=seed) if seed is not None else ModelErrors.off())
    body = model.dimensions

    # Height: straight legs (leg joints at 0), torso upright, the held posture, soles on the ground.
    mujoco.mj_resetDataKeyframe(m, d, key)
    legs_q = [m.joint(j).qposadr[0] for j in spec.leg_joints]
    d.qpos[legs_q] = 0.0
    d.qpos[m.joint(names.root_joint).qposadr[0] + 3 : m.joint(names.root_joint).qposadr[0] + 7] = [1, 0, 0, 0]
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    sole_z = min(float(d.site(names.sole_sites[s]).xpos[2]) for s in "lr")
    top = max(_geom_z_extent(m, d, g)[1] for g in drawn)
    com_q0 = float(d.subtree_com[base][2] - sole_z)

    # The nominal keyframe: the stance.
    mujoco.mj_resetDataKeyframe(m, d, key)
    mujoco.mj_forward(m, d)
    feet = {name: _v(d.site(names.sole_sites[s]).xpos) for name, s in (("left", "l"), ("right", "r"))}
    ground = float(np.mean([feet["left"][2], feet["right"][2]]))
    com = d.subtree_com[base].copy()
    data = model.model.createData()
    q = pin.neutral(model.model)
    q[7:] = spec.q_nominal()
    pin.framesForwardKinematics(model.model, data, q)
    hips = {s: data.oMf[model.frame[f"{s}_hip"]].translation.copy() for s in "lr"}
    soles = {s: data.oMf[model.frame[f"{s}_sole"]].translation.copy() for s in "lr"}
    joint_at = {n: data.oMi[model.model.getJointId(n)].translation.copy() for n in spec.left.joints}
    left = spec.left.joints
    thigh = float(np.linalg.norm(joint_at[left[KNEE]] - joint_at[left[2]]))
    shank = float(np.linalg.norm(joint_at[left[ANKLE_PITCH]] - joint_at[left[KNEE]]))

    # Reach: pelvis centred over the support (left) sole at the stance's hip height, the
    # swing (right) ankle REACH_STEP of the leg ahead, at the stance width.
    hip_z = float(hips["l"][2] - soles["l"][2])
    hip_out = float(hips["l"][1] - 0.5 * (hips["l"][1] + hips["r"][1]))
    stance = float(feet["left"][1] - feet["right"][1])
    step = REACH_STEP * body.leg_length
    swing_hip = np.array([0.0, feet["left"][1] - hip_out, hip_z])
    target = np.array([step, feet["right"][1], body.ankle_height])
    reach = float(np.linalg.norm(target - swing_hip))

    groups = {j: g for g, joints in desc.groups.items() for j in joints}
    joints = []
    for n in spec.joint_names:
        j = m.joint(n)
        lim = desc.limits[n]
        joints.append(
            {
                "name": n,
                "group": groups[n],
                "axis": _v(j.axis),
                "range_rad": _v(j.range),
                "torque_limit_Nm": float(m.jnt_actfrcrange[j.id][1]) if m.jnt_actfrclimited[j.id] else None,
                "velocity_limit_rad_s": lim.velocity if math.isfinite(lim.velocity) else None,
                "nominal_rad": float(d.qpos[j.qposadr[0]]),
                "damping": float(m.dof_damping[j.dofadr[0]]),
                "armature": float(m.dof_armature[j.dofadr[0]]),
                "servo": _servo(m, j.id),
            }
        )

    links = []  # every MuJoCo body; the controller's mass and COM error where Pinocchio has it as a joint's body
    for b in range(1, m.nbody):
        name, jid = m.body(b).name, m.body_jntadr[b]
        own = model.model.existFrame(name, pin.BODY)
        frame = model.model.frames[model.model.getFrameId(name, pin.BODY)] if own else None
        pj = frame.parentJoint if frame is not None and not frame.placement.translation.any() else None
        links.append(
            {
                "name": name,
                "joint": m.joint(jid).name if jid >= 0 else "",
                "mass_kg": float(m.body_mass[b]),
                "com_m": _v(m.body_ipos[b]),
                "inertia_kgm2": _v(m.body_inertia[b]),
                # Pinocchio merges fixed links into their joint's body: None for those
                "controller_mass_kg": None if pj is None else float(model.model.inertias[pj].mass),
                "controller_com_offset_m": None if pj is None else _v(model.com_offset[pj]),
            }
        )

    cfg = SimConfig()
    sole_geom = m.geom(names.sole_geoms["l"]).id
    floor = m.geom(names.floor).id
    sole = m.geom_size[sole_geom]
    controller = ControllerConfig.default().sized_for(robot_dimensions(robot), robot)
    return {
        "robot": desc.name,
        "title": desc.title,
        "model_file": str(spec.model_file),
        "description_file": str(desc.source),
        "mass_kg": float(m.body_mass.sum()),
        "height_m": top - sole_z,
        "com_height_m": float(com[2] - ground),
        "com_height_straight_legs_m": com_q0,
        "com_nominal_m": _v(com - np.array([0.0, 0.0, ground])),
        "foot_size_m": [float(2 * sole[0]), float(2 * sole[1])],
        "sole_thickness_m": float(2 * sole[2]),
        "dof": {"legs": 12, "held": len(spec.held), "base": 6, "total": int(m.nv)},
        "groups": {g: list(j) for g, j in desc.groups.items()},
        "feet": feet,
        "stance_width_m": stance,
        "hip_width_m": float(np.linalg.norm(hips["l"] - hips["r"])),
        "hip_height_m": hip_z,
        "leg_m": {
            "thigh": thigh,
            "shank": shank,
            "ankle_height": body.ankle_height,
            "hip_to_ankle_straight": body.leg_length,
        },
        "reach": {
            "step_m": step,
            "hip_to_ankle_m": reach,
            "leg_m": body.leg_length,
            "fraction": reach / body.leg_length,
            "assumes": f"pelvis centred over the support sole at the stance's hip height, swing ankle {step:.3f} m "
            f"({REACH_STEP:g} of the leg) ahead at the stance width",
        },
        "load_cells": {
            "per_sole": len(CELL_NAMES),
            "order": list(CELL_NAMES),
            "positions_in_sole_m": {c: list(f.xyz) for c, f in zip(CELL_NAMES, spec.left.sole.cells, strict=True)},
            "full_scale_N": cfg.cell_full_scale,
            "noise_sigma_N": cfg.cell_noise * cfg.cell_full_scale,
            "model": "rigid sole plate on four equal cells (statics of the sole's contact wrench)",
        },
        "imu": {
            "site": names.imu_site,
            "on": spec.base,
            "position_in_base_m": list(spec.imu.xyz),
            "gyro_noise_sigma_rad_s": cfg.gyro_noise,
            "attitude_noise_sigma_rad": cfg.attitude_noise,
            "attitude_noise_tau_s": cfg.attitude_tau,
        },
        "encoders": "exact joint angles",
        "timing": {
            "physics_dt_s": float(m.opt.timestep),
            "control_dt_s": float(m.opt.timestep * cfg.substeps),
            "integrator": mujoco.mjtIntegrator(m.opt.integrator).name.removeprefix("mjINT_").lower(),
        },
        "contact": {
            "sole_solref": _v(m.geom_solref[sole_geom]),
            "floor_solref": _v(m.geom_solref[floor]),
            "sole_floor_solref": _contact_solref(m, key, sole_geom, floor),
            "sole_floor_solref_from": f"MuJoCo {mujoco.__version__}'s contacts (its mixing rule is version-dependent)",
            "sole_solimp": _v(m.geom_solimp[sole_geom][:3]),
            "friction": _v(m.geom_friction[sole_geom]),
        },
        "controller": _controller_parameters(controller),
        "joints": joints,
        "links": links,
        "model_error": {
            "seed": seed,
            "mass_error": model.errors.mass_error,
            "com_error": model.errors.com_error,
            "true_mass_kg": model.true_mass,
            "controller_mass_kg": model.mass,
        },
    }


def format_info(d: dict[str, Any]) -> str:
    """``robot_info``'s dict as a few lines of text for people."""
    me = d["model_error"]
    legs = d["leg_m"]
    r = d["reach"]
    fl, fr = d["feet"]["left"], d["feet"]["right"]
    held = ", ".join(f"{len(j)} {g}" for g, j in d["groups"].items() if g != "legs")
    lines = [
        f"{d['title']} (--robot {d['robot']})",
        f"  mass            {d['mass_kg']:.2f} kg, height {d['height_m']:.3f} m (straight legs)",
        f"  COM height      {d['com_height_m']:.3f} m (nominal crouch; "
        f"{d['com_height_straight_legs_m']:.3f} m with straight legs)",
        f"  DoF             {d['dof']['legs']} legs + {held or 'nothing'} held (+ 6 floating base)",
        f"  soles           {d['foot_size_m'][0]:.2f} x {d['foot_size_m'][1]:.2f} m, "
        f"centres ({fl[0]:+.3f}, {fl[1]:+.3f}) and ({fr[0]:+.3f}, {fr[1]:+.3f}) m",
        f"  stance width    {d['stance_width_m']:.3f} m between sole centres; hips {d['hip_width_m']:.3f} m apart",
        f"  legs            thigh {legs['thigh']:.2f} m + shank {legs['shank']:.2f} m, "
        f"ankle {legs['ankle_height']:.3f} m above the sole",
        f"  reach           a {r['step_m']:.2f} m step needs {r['hip_to_ankle_m']:.3f} m of "
        f"{r['leg_m']:.2f} m ({100 * r['fraction']:.0f} %)",
        f"  load cells      {d['load_cells']['per_sole']} per sole, {d['load_cells']['full_scale_N']:g} N "
        f"full scale, noise {d['load_cells']['noise_sigma_N']:g} N",
        f"  IMU             on {d['imu']['on']}: gyro noise {d['imu']['gyro_noise_sigma_rad_s']:g} rad/s, attitude "
        f"{d['imu']['attitude_noise_sigma_rad']:g} rad (tau {d['imu']['attitude_noise_tau_s']:g} s)",
        f"  timing          physics {1000 * d['timing']['physics_dt_s']:g} ms ({d['timing']['integrator']}), "
        f"control {1000 * d['timing']['control_dt_s']:g} ms",
        f"  model error     seed {me['seed']}: mass +-{100 * me['mass_error']:g} %, COM +-"
        f"{100 * me['com_error']:g} % of link size; controller mass {me['controller_mass_kg']:.3f} kg",
        f"  sole contact    solref {d['contact']['sole_solref'][0]:g} on the sole, "
        f"{(d['contact']['sole_floor_solref'] or [float('nan')])[0]:g} in effect against the floor",
        "Joints (range rad, torque N m, servo kp / kv, nominal rad)",
    ]
    for j in d["joints"]:
        lo, hi = j["range_rad"]
        tau = "-" if j["torque_limit_Nm"] is None else f"{j['torque_limit_Nm']:g}"
        s = j["servo"]
        lines.append(
            f"  {j['name']:<26} [{lo:+.2f}, {hi:+.2f}]  {tau:>4}  {s['command']:<8} "
            f"{s['kp']:g} / {s['kv']:g}  {j['nominal_rad']:+.3f}"
        )
    return "\n".join(lines)
