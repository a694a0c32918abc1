"""A robot's figures, measured on its models: size, mass, stance, limits, and how it stands.

:func:`figures` measures what ``assets/robots/README.md`` lists side by side (through
``scripts/robots_table.py``); :func:`stand` releases the robot at its nominal stance under
its joint servos alone (no controller) and measures how it stood.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from app.robots.description import RobotDescription
from app.robots.mujoco_model import SimNames
from app.robots.stance import stance_configuration
from controller.robot import ANKLE_PITCH, KNEE, SIDES


def _geom_top(m: mujoco.MjModel, d: mujoco.MjData, g: int) -> float:
    """Highest world z of geom ``g``: its vertices for a mesh, its bounding box otherwise."""
    R = d.geom_xmat[g].reshape(3, 3)
    if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
        k = m.geom_dataid[g]
        v = m.mesh_vert[m.mesh_vertadr[k] : m.mesh_vertadr[k] + m.mesh_vertnum[k]]
        return float(np.max(v @ R[2]) + d.geom_xpos[g][2])
    c, half = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
    return float(d.geom_xpos[g][2] + R[2] @ c + np.abs(R[2]) @ half)


def _mj_qpos(m: mujoco.MjModel, names: SimNames, q_pin: np.ndarray) -> np.ndarray:
    """MuJoCo's qpos of a Pinocchio configuration (joints matched by name)."""
    q = m.qpos0.copy()
    root = m.joint(names.root_joint).qposadr[0]
    x, y, z, qx, qy, qz, qw = q_pin[:7]
    q[root : root + 7] = [x, y, z, qw, qx, qy, qz]
    for j, value in zip(names.joints, q_pin[7:], strict=True):
        q[m.joint(j).qposadr[0]] = value
    return q


def figures(desc: RobotDescription, m: mujoco.MjModel, names: SimNames, model: pin.Model) -> dict[str, float]:
    """The robot's key figures: masses [kg], height, COM heights, sole size, stance width,
    leg length [m], the knee and the ankle pitch at the stance and the ankle pitch's
    range [rad], degrees of freedom, leg torque [N m] and velocity [rad/s] limits."""
    r, d = desc.robot, mujoco.MjData(m)
    # Straight legs (all joints at 0 but the held posture), base upright, soles on the floor.
    q0 = stance_configuration(desc, model, np.zeros(12))
    d.qpos[:] = _mj_qpos(m, names, q0)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    drawn = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0 and m.geom_group[g] in names.drawn_groups]
    height = max(_geom_top(m, d, g) for g in drawn)
    com_straight = float(d.subtree_com[1][2])
    data = model.createData()
    pin.framesForwardKinematics(model, data, q0)
    hip, sole = (data.oMf[model.getFrameId(f.name)].translation for f in (r.left.hip, r.left.sole.frame))
    leg = float(np.linalg.norm(hip - sole))
    mujoco.mj_resetDataKeyframe(m, d, m.key(names.keyframe).id)
    mujoco.mj_forward(m, d)
    soles = {s: d.site(names.sole_sites[s]).xpos for s in SIDES}
    lim = [desc.limits[j] for j in r.leg_joints]
    ankle = desc.limits[r.left.joints[ANKLE_PITCH]]
    return {
        "mass_mujoco_kg": float(m.body_mass.sum()),
        "mass_pinocchio_kg": float(sum(i.mass for i in model.inertias)),
        "height_m": height,
        "com_height_stance_m": float(d.subtree_com[1][2]),
        "com_height_straight_m": com_straight,
        "sole_length_m": r.left.sole.length,
        "sole_width_m": r.left.sole.width,
        "stance_width_m": float(np.linalg.norm(soles["l"] - soles["r"])),
        "leg_length_m": leg,
        "knee_stance_rad": r.stance[KNEE],
        "ankle_pitch_stance_rad": r.stance[ANKLE_PITCH],
        "ankle_pitch_lower_rad": ankle.lower,
        "ankle_pitch_upper_rad": ankle.upper,
        "dof_legs": 12,
        "dof_held": len(r.held),
        "dof_total": int(m.nv),
        "leg_torque_min_Nm": min(x.effort for x in lim),
        "leg_torque_max_Nm": max(x.effort for x in lim),
        "leg_velocity_min_rads": min(x.velocity for x in lim),
        "leg_velocity_max_rads": max(x.velocity for x in lim),
    }


def free_inertia(m: mujoco.MjModel, names: SimNames) -> dict[str, float]:
    """Per actuated joint, the inertia [kg m^2] its servo drives when nothing touches the
    robot, at the keyframe ``nominal``: ``1 / (M^-1)_ii`` of MuJoCo's mass matrix, the
    armature included. A servo whose torque clamps chatters once ``kv dt / I > 2``."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(names.keyframe).id)
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    inv = np.linalg.inv(M)
    return {j: float(1.0 / inv[m.joint(j).dofadr[0], m.joint(j).dofadr[0]]) for j in names.joints}


@dataclass(frozen=True)
class Standing:
    """How a robot stood under its servos alone: ``com_drift`` [m] (horizontal, from the
    start), ``com_margin`` [m] (the least distance, over the run, from the COM's ground
    projection inward to the edge of the support polygon; negative: outside), ``tilt``
    [rad] (worst base tilt from upright), ``sole_tilt`` [rad] (worst sole tilt),
    ``sole_lift`` [m] (highest sole above the floor), ``foreign`` (names of the geom pairs,
    other than a sole on the floor, that ever touched) and ``min_sole_force`` [N] (the
    least normal force seen on a sole after the first 0.5 s)."""

    com_drift: float
    com_margin: float
    tilt: float
    sole_tilt: float
    sole_lift: float
    foreign: tuple[tuple[str, str], ...]
    min_sole_force: float


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2D points, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(map(tuple, points))

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2:
                (ax, ay), (bx, by) = out[-2], out[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 0:
                    break
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(half(pts) + half(pts[::-1]))


def support_margin(p: np.ndarray, corners: np.ndarray) -> float:
    """Signed distance [m] from ``p`` inward to the edge of the convex hull of ``corners``
    (2D; negative outside)."""
    hull = _hull(corners)
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1) / np.linalg.norm(edges, axis=1)[:, None]
    return float(np.min(np.einsum("ij,ij->i", normals, p - hull)))


def stand(m: mujoco.MjModel, names: SimNames, seconds: float, sample: float = 0.005) -> Standing:
    """Release the robot at the keyframe ``nominal`` (zero velocity commands: the servos
    hold the stance) and measure how it stands for ``seconds``, every ``sample`` seconds
    (the control period: numpy on every 1 ms step would cost more than the physics)."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(names.keyframe).id)
    mujoco.mj_forward(m, d)
    soles = np.array([m.geom(names.sole_geoms[s]).id for s in SIDES])
    floor = m.geom(names.floor).id
    foot = [m.body(names.foot_bodies[s]).id for s in SIDES]
    sites = [m.site(names.sole_sites[s]).id for s in SIDES]
    cells = [m.site(c).id for s in SIDES for c in names.cell_sites[s]]
    start = d.subtree_com[1][:2].copy()
    drift = tilt = sole_tilt = lift = 0.0
    margin, min_force = np.inf, np.inf
    foreign: set[tuple[str, str]] = set()
    every = max(1, round(sample / m.opt.timestep))
    for k in range(1, round(seconds / m.opt.timestep) + 1):
        mujoco.mj_step(m, d)
        if k % every:
            continue
        pairs = d.contact.geom[: d.ncon]
        sole_on_floor = np.isin(pairs, soles).any(axis=1) & (pairs == floor).any(axis=1)
        for g1, g2 in pairs[~sole_on_floor]:
            foreign.add((m.geom(g1).name or str(g1), m.geom(g2).name or str(g2)))
        com = d.subtree_com[1]
        drift = max(drift, float(np.linalg.norm(com[:2] - start)))
        tilt = max(tilt, float(np.arccos(np.clip(d.xmat[1][8], -1.0, 1.0))))
        sole_tilt = max(sole_tilt, *(float(np.arccos(np.clip(d.site_xmat[s][8], -1.0, 1.0))) for s in sites))
        lift = max(lift, *(float(d.site_xpos[s][2]) for s in sites))
        margin = min(margin, support_margin(com[:2], d.site_xpos[cells][:, :2]))
        if k * m.opt.timestep >= 0.5:
            mujoco.mj_rnePostConstraint(m, d)
            min_force = min(min_force, *(float(d.cfrc_ext[b][5]) for b in foot))
    return Standing(drift, margin, tilt, sole_tilt, lift, tuple(sorted(foreign)), min_force)
