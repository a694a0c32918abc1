"""MuJoCo simulation of a described robot: 1 ms physics, velocity servos, the paper's sensors.

Sensors (section V-A), which are all the controller sees:
- joint encoders: exact joint angles;
- four load cells per sole, 1000 N full scale, Gaussian noise of 0.5 % of full scale
  (sigma = 5 N), clipped to full scale. A reading is the mean over the control period's
  five physics steps (an amplifier's anti-alias filter): a landing foot's contact force is
  an impulse of 1 ms, which a bare sample would catch or miss at random. The sole is a
  rigid plate on four equal cells, so the cells share the sole's normal force and moments
  by the plate's statics wherever the contact is (on a block's edge too);
- torso IMU: gyro with white noise (sigma 0.005 rad/s) and an attitude estimate whose
  error is a slowly wandering rotation (first-order Gauss-Markov, sigma 0.002 rad per axis,
  correlation time 1 s), as the output of a fused AHRS behaves.
All noise comes from one seeded generator, so the same seed and inputs give bitwise the
same trajectory.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from app.robots import RobotDescription, build_mujoco, load_robot
from app.robots.sizes import size_scale
from app.sim.terrain import Block, add_terrain
from controller.rotations import clip, yaw_of
from controller.sensors import SensorReading


@dataclass(frozen=True)
class SimConfig:
    """Simulation settings: ``terrain`` name (None: a track's own, else flat), noise
    ``seed``, ``substeps`` physics steps (1 ms each) per control period (5 ms), load-cell
    full scale [N] and noise [fraction of full scale], gyro noise [rad/s], attitude noise
    [rad]. ``noise=False`` makes every sensor exact (for tests of the sensor model itself)."""

    terrain: str | None = None
    seed: int = 0
    substeps: int = 5
    cell_full_scale: float = 1000.0
    cell_noise: float = 0.005
    gyro_noise: float = 0.005
    attitude_noise: float = 0.002
    attitude_tau: float = 1.0
    noise: bool = True


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a.tolist()
    w2, x2, y2, z2 = b.tolist()
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


class Simulation:
    """The simulated robot; ``step(u)`` holds the leg velocity command for one control period.

    ``robot``: its description (default: the paper's biped), built by
    :func:`app.robots.build_mujoco`; ``names`` says what the model calls what is read here.
    """

    def __init__(self, cfg: SimConfig | None = None, robot: RobotDescription | None = None) -> None:
        self.cfg = cfg or SimConfig()
        self.robot = robot if robot is not None else load_robot()
        spec, self.names = build_mujoco(self.robot)
        names = self.names
        self.blocks: tuple[Block, ...] = add_terrain(spec, self.cfg.terrain or "flat", size_scale(self.robot.name))
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.dt = m.opt.timestep * self.cfg.substeps
        jnt = [m.joint(n).id for n in names.joints]
        self.q_adr = np.array([m.jnt_qposadr[j] for j in jnt])
        self.v_adr = np.array([m.jnt_dofadr[j] for j in jnt])
        self.pos_act = np.array([m.actuator(a).id for a in names.leg_position_actuators])
        self.vel_act = np.array([m.actuator(a).id for a in names.leg_velocity_actuators])
        self.sole_geom = {s: m.geom(names.sole_geoms[s]).id for s in ("l", "r")}
        self.sole_site = {s: m.site(names.sole_sites[s]).id for s in ("l", "r")}
        self.foot_body = {s: m.body(names.foot_bodies[s]).id for s in ("l", "r")}
        self._sole_ids = set(self.sole_geom.values())
        self._root = m.body_rootid[self.foot_body["l"]]
        self.base_body = int(m.jnt_bodyid[m.joint(names.root_joint).id])
        self.cell_site = {s: [m.site(c).id for c in names.cell_sites[s]] for s in ("l", "r")}
        self._cell_sites_of = {
            sides: np.array([i for s in sides for i in self.cell_site[s]]) for sides in (("l",), ("r",), ("l", "r"))
        }
        half = m.geom_size[self.sole_geom["l"]]
        self.sole_half = (float(half[0]), float(half[1]))
        a, b = self.sole_half  # plate statics: cell share per unit moment
        self._cell_x = np.array([a, a, -a, -a]) / (4 * a * a)
        self._cell_y = np.array([b, -b, b, -b]) / (4 * b * b)
        phi = math.exp(-self.dt / self.cfg.attitude_tau)
        self._att_phi, self._att_drive = phi, self.cfg.attitude_noise * math.sqrt(1.0 - phi * phi)
        self.robot_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] != 0}
        self.world_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] == 0}
        self.imu_site = m.site(names.imu_site).id
        self._gyro_adr = m.sensor_adr[m.sensor(names.gyro_sensor).id]
        self._quat_adr = m.sensor_adr[m.sensor(names.attitude_sensor).id]
        self._keyframe = m.key(names.keyframe).id
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._keyframe)
        mujoco.mj_forward(self.model, self.data)
        self._mean_wrench = self.sole_wrenches()
        self.rng = np.random.default_rng(self.cfg.seed)
        self.attitude_error = self.rng.normal(0.0, self.cfg.attitude_noise, 3) if self.cfg.noise else np.zeros(3)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def state_sha256(self) -> str:
        """Digest of the full physical state (time, qpos, qvel, act)."""
        d = self.data
        h = hashlib.sha256()
        for arr in (np.array([d.time]), d.qpos, d.qvel, d.act):
            h.update(np.ascontiguousarray(arr, dtype=np.float64).tobytes())
        return h.hexdigest()

    # ------------------------------------------------------------------ actuation
    def step(self, u: np.ndarray) -> None:
        """Send leg joint velocity commands ``u`` (12) [rad/s] and advance one control period."""
        d = self.data
        d.ctrl[self.pos_act] = u
        d.ctrl[self.vel_act] = u
        n = self.cfg.substeps
        acc = [0.0] * 6  # both soles' wrenches summed over the substeps, as plain floats
        for _ in range(n):
            mujoco.mj_step(self.model, d)
            w = self._wrench_floats()
            acc = [a + b for a, b in zip(acc, w, strict=True)]
        self._mean_wrench = {"l": np.array(acc[:3]) / n, "r": np.array(acc[3:]) / n}

    # ------------------------------------------------------------------ sensing
    def sole_wrenches(self) -> dict[str, np.ndarray]:
        """Per sole: normal force [N] and moments about the sole centre's x, y [N m], in the
        sole frame, from MuJoCo's contact forces now."""
        w = self._wrench_floats()
        return {"l": np.array(w[:3]), "r": np.array(w[3:])}

    def _wrench_floats(self) -> tuple[float, ...]:
        """:meth:`sole_wrenches` as six plain floats, left sole then right: numpy costs more
        than the arithmetic here. ``cfrc_ext`` (filled by ``mj_rnePostConstraint``) is the
        contact wrench on each foot body about the root subtree's COM; only the soles collide."""
        m, d = self.model, self.data
        mujoco.mj_rnePostConstraint(m, d)
        cx, cy, cz = d.subtree_com[self._root].tolist()
        out: list[float] = []
        for side in ("l", "r"):
            tx, ty, tz, fx, fy, fz = d.cfrc_ext[self.foot_body[side]].tolist()
            px, py, pz = d.site_xpos[self.sole_site[side]].tolist()
            rx, ry, rz = cx - px, cy - py, cz - pz
            mx, my, mz = tx + ry * fz - rz * fy, ty + rz * fx - rx * fz, tz + rx * fy - ry * fx
            r = d.site_xmat[self.sole_site[side]].tolist()  # row-major 3x3; local = R^T world
            out += (
                r[2] * fx + r[5] * fy + r[8] * fz,
                r[0] * mx + r[3] * my + r[6] * mz,
                r[1] * mx + r[4] * my + r[7] * mz,
            )
        return tuple(out)

    def sole_wrench(self, side: str) -> tuple[float, float, float]:
        """Normal force [N] and moments about the sole centre's x, y [N m] of one sole now."""
        fz, mx, my = self.sole_wrenches()[side]
        return float(fz), float(mx), float(my)

    def mean_wrench(self, side: str) -> np.ndarray:
        """The sole's [normal force, moment x, moment y] averaged over the last period."""
        return self._mean_wrench[side]

    def load_cells(self, side: str, noisy: bool = True, noise: np.ndarray | None = None) -> np.ndarray:
        """The four cell forces [N] (fl, fr, rl, rr) of a rigid sole plate on equal cells,
        averaged over the last control period; ``noise``: four standard normal draws (drawn
        here when None and ``noisy``)."""
        fz, mx, my = self._mean_wrench[side]
        cells = fz * 0.25 - my * self._cell_x + mx * self._cell_y
        if noisy and self.cfg.noise:
            z = self.rng.standard_normal(4) if noise is None else noise
            cells = cells + z * (self.cfg.cell_noise * self.cfg.cell_full_scale)
        return clip(cells, self.cfg.cell_full_scale)

    def sensors(self) -> SensorReading:
        d, c = self.data, self.cfg
        z = self.rng.standard_normal(14) if c.noise else None  # cells 8, gyro 3, attitude 3
        left = self.load_cells("l", noise=None if z is None else z[0:4])
        right = self.load_cells("r", noise=None if z is None else z[4:8])
        gyro = d.sensordata[self._gyro_adr : self._gyro_adr + 3].copy()
        quat = d.sensordata[self._quat_adr : self._quat_adr + 4].copy()
        if z is not None:
            gyro += z[8:11] * c.gyro_noise
            self.attitude_error = self._att_phi * self.attitude_error + z[11:14] * self._att_drive
            ex, ey, ez = (0.5 * self.attitude_error).tolist()
            n = math.sqrt(1.0 + ex * ex + ey * ey + ez * ez)
            quat = _quat_mul(quat, np.array([1.0 / n, ex / n, ey / n, ez / n]))
        return SensorReading(
            t=self.time,
            q=d.qpos[self.q_adr],  # indexing by an array copies
            cells_left=left,
            cells_right=right,
            imu_quat=quat,
            imu_gyro=gyro,
        )

    # ------------------------------------------------------------------ ground truth
    def com(self) -> np.ndarray:
        return self.data.subtree_com[self.base_body].copy()

    def cell_xy(self, sides: tuple[str, ...]) -> np.ndarray:
        """True world (x, y) of the load cells of ``sides`` (``("l",)``, ``("r",)`` or both), one row each."""
        return self.data.site_xpos[self._cell_sites_of[sides], :2]

    def sole_position(self, side: str) -> np.ndarray:
        return self.data.site_xpos[self.sole_site[side]].copy()

    def heading(self, site: int) -> float:
        """True heading [rad] of a site (a sole's, the IMU's) about the world's z axis."""
        return yaw_of(self.data.site_xmat[site].reshape(3, 3))

    def _contact_pairs(self) -> list[tuple[int, int]]:
        n = self.data.ncon
        con = self.data.contact
        return list(zip(con.geom1[:n].tolist(), con.geom2[:n].tolist(), strict=True))

    def foreign_contacts(self) -> list[tuple[str, str]]:
        """Contacts between the world and a robot geom other than the soles (a fall)."""
        m, world, soles = self.model, self.world_geoms, self._sole_ids
        out = []
        for g1, g2 in self._contact_pairs():
            if (g1 in world) == (g2 in world):
                continue
            if (g2 if g1 in world else g1) not in soles:
                out.append((m.geom(g1).name, m.geom(g2).name))
        return out

    def sole_touches(self, side: str) -> set[str]:
        """Names of the world geoms this sole touches."""
        gid, out = self.sole_geom[side], set()
        for g1, g2 in self._contact_pairs():
            if gid in (g1, g2):
                other = g2 if g1 == gid else g1
                if other in self.world_geoms:
                    out.add(self.model.geom(other).name)
        return out

    def true_zmp(self) -> np.ndarray | None:
        """Centre of pressure of all sole contacts (x, y) from MuJoCo's contact forces."""
        num, den = np.zeros(2), 0.0
        for side in ("l", "r"):
            fz, mx, my = self.sole_wrench(side)
            if fz <= 1e-9:
                continue
            centre = self.data.site_xpos[self.sole_site[side]]
            rot = self.data.site_xmat[self.sole_site[side]].reshape(3, 3)
            cop = centre + rot @ np.array([-my / fz, mx / fz, 0.0])
            num += fz * cop[:2]
            den += fz
        return None if den == 0.0 else num / den
