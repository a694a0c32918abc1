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
    return np.array(_quat_mul_floats(a.tolist(), b.tolist()))


def _quat_mul_floats(a: list[float], b: list[float]) -> tuple[float, float, float, float]:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    )


def _sole_wrench(
    cfrc: list[float], xpos: list[float], xmat: list[float], com: list[float]
) -> tuple[float, float, float]:
    """Normal force and moments about the sole centre's x, y in the sole frame, from the foot
    body's ``cfrc_ext`` (about the root subtree's COM ``com``), the sole site's position and
    its row-major attitude (local = R^T world), as plain floats."""
    tx, ty, tz, fx, fy, fz = cfrc
    (px, py, pz), (cx, cy, cz), r = xpos, com, xmat
    rx, ry, rz = cx - px, cy - py, cz - pz
    mx, my, mz = tx + ry * fz - rz * fy, ty + rz * fx - rx * fz, tz + rx * fy - ry * fx
    return (
        r[2] * fx + r[5] * fy + r[8] * fz,
        r[0] * mx + r[3] * my + r[6] * mz,
        r[1] * mx + r[4] * my + r[7] * mz,
    )


def _index(ids: np.ndarray) -> slice | np.ndarray:
    """``ids`` as a slice when evenly spaced (basic indexing costs a fraction of fancy indexing)."""
    steps = np.diff(ids)
    if len(ids) > 1 and steps[0] > 0 and np.all(steps == steps[0]):
        return slice(int(ids[0]), int(ids[-1]) + 1, int(steps[0]))
    return ids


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
        # What every tick reads, bound once: MjData's arrays never move, so rows of them are
        # live views (a view costs a fraction of MjData's attribute access and indexing).
        d = self.data
        self._q_index, self._pos_index, self._vel_index = _index(self.q_adr), _index(self.pos_act), _index(self.vel_act)
        self._root_com = d.subtree_com[self._root]
        self._ctrl = d.ctrl
        self._wrench_rows = [
            (d.cfrc_ext[self.foot_body[s]], d.site_xpos[self.sole_site[s]], d.site_xmat[self.sole_site[s]])
            for s in ("l", "r")
        ]
        self._gyro = d.sensordata[self._gyro_adr : self._gyro_adr + 3]
        self._quat = d.sensordata[self._quat_adr : self._quat_adr + 4]
        self._sole_xpos = {s: d.site_xpos[self.sole_site[s]] for s in ("l", "r")}
        self._site_xmat = d.site_xmat
        slices = {side: _index(np.array(ids)) for side, ids in self.cell_site.items()}
        self._cell_xy_rows = {side: d.site_xpos[i, :2] for side, i in slices.items() if isinstance(i, slice)}
        self._cell_xl, self._cell_yl = self._cell_x.tolist(), self._cell_y.tolist()
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._keyframe)
        mujoco.mj_forward(self.model, self.data)
        w = self._wrench_floats()
        self._mean_wrench = {"l": w[:3], "r": w[3:]}  # plain floats: numpy costs more than the arithmetic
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
        m, d, ctrl = self.model, self.data, self._ctrl
        ctrl[self._pos_index] = u
        ctrl[self._vel_index] = u
        n = self.cfg.substeps
        step, wrench = mujoco.mj_step, self._wrench_floats
        # Both soles' wrenches summed over the substeps (from 0.0, in order), as plain floats.
        a0 = a1 = a2 = a3 = a4 = a5 = 0.0
        for _ in range(n):
            step(m, d)
            w0, w1, w2, w3, w4, w5 = wrench()
            a0, a1, a2, a3, a4, a5 = a0 + w0, a1 + w1, a2 + w2, a3 + w3, a4 + w4, a5 + w5
        self._mean_wrench = {"l": (a0 / n, a1 / n, a2 / n), "r": (a3 / n, a4 / n, a5 / n)}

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
        mujoco.mj_rnePostConstraint(self.model, self.data)
        com = self._root_com.tolist()
        (cfrc_l, xpos_l, xmat_l), (cfrc_r, xpos_r, xmat_r) = self._wrench_rows
        return (
            *_sole_wrench(cfrc_l.tolist(), xpos_l.tolist(), xmat_l.tolist(), com),
            *_sole_wrench(cfrc_r.tolist(), xpos_r.tolist(), xmat_r.tolist(), com),
        )

    def sole_wrench(self, side: str) -> tuple[float, float, float]:
        """Normal force [N] and moments about the sole centre's x, y [N m] of one sole now."""
        fz, mx, my = self.sole_wrenches()[side]
        return float(fz), float(mx), float(my)

    def mean_wrench(self, side: str) -> np.ndarray:
        """The sole's [normal force, moment x, moment y] averaged over the last period."""
        return np.array(self._mean_wrench[side])

    def mean_normal_force(self, side: str) -> float:
        """The sole's normal force [N] averaged over the last period (``mean_wrench(side)[0]``)."""
        return self._mean_wrench[side][0]

    def load_cells(self, side: str, noisy: bool = True, noise: np.ndarray | None = None) -> np.ndarray:
        """The four cell forces [N] (fl, fr, rl, rr) of a rigid sole plate on equal cells,
        averaged over the last control period; ``noise``: four standard normal draws (drawn
        here when None and ``noisy``)."""
        z = None
        if noisy and self.cfg.noise:
            z = (self.rng.standard_normal(4) if noise is None else noise).tolist()
        return np.array(self._cells(side, z))

    def _cells(self, side: str, z: list[float] | None) -> list[float]:
        """:meth:`load_cells` as plain floats, with the normal draws ``z`` (None: exact); the
        four cells written out (a comprehension's frame costs more than their arithmetic)."""
        fz, mx, my = self._mean_wrench[side]
        (x0, x1, x2, x3), (y0, y1, y2, y3), f = self._cell_xl, self._cell_yl, fz * 0.25
        c0, c1, c2, c3 = f - my * x0 + mx * y0, f - my * x1 + mx * y1, f - my * x2 + mx * y2, f - my * x3 + mx * y3
        if z is not None:
            sigma = self.cfg.cell_noise * self.cfg.cell_full_scale
            c0, c1, c2, c3 = c0 + z[0] * sigma, c1 + z[1] * sigma, c2 + z[2] * sigma, c3 + z[3] * sigma
        full = self.cfg.cell_full_scale  # clipped to full scale
        return [full if c > full else -full if c < -full else c for c in (c0, c1, c2, c3)]

    def sensors(self) -> SensorReading:
        d, c = self.data, self.cfg
        z = self.rng.standard_normal(14).tolist() if c.noise else None  # cells 8, gyro 3, attitude 3
        left = np.array(self._cells("l", None if z is None else z[0:4]))
        right = np.array(self._cells("r", None if z is None else z[4:8]))
        if z is None:
            gyro, quat = self._gyro.copy(), self._quat.copy()
        else:
            gn = c.gyro_noise
            (g0, g1, g2), (e0, e1, e2) = self._gyro.tolist(), self.attitude_error.tolist()
            gyro = np.array([g0 + z[8] * gn, g1 + z[9] * gn, g2 + z[10] * gn])
            phi, drive = self._att_phi, self._att_drive
            ae = [phi * e0 + z[11] * drive, phi * e1 + z[12] * drive, phi * e2 + z[13] * drive]
            self.attitude_error = np.array(ae)
            ex, ey, ez = 0.5 * ae[0], 0.5 * ae[1], 0.5 * ae[2]
            n = math.sqrt(1.0 + ex * ex + ey * ey + ez * ez)
            quat = np.array(_quat_mul_floats(self._quat.tolist(), [1.0 / n, ex / n, ey / n, ez / n]))
        return SensorReading(
            t=float(d.time),
            q=d.qpos[self._q_index].copy(),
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

    def cell_xy_view(self, sides: tuple[str, ...]) -> np.ndarray:
        """The values of :meth:`cell_xy`, for one side a view into MjData where its cells'
        sites are evenly spaced (it follows the simulation: copy it to keep it)."""
        rows = self._cell_xy_rows
        if not all(s in rows for s in sides):
            return self.cell_xy(sides)
        return rows[sides[0]] if len(sides) == 1 else np.concatenate([rows[s] for s in sides])

    def sole_position(self, side: str) -> np.ndarray:
        return self._sole_xpos[side].copy()

    def heading(self, site: int) -> float:
        """True heading [rad] of a site (a sole's, the IMU's) about the world's z axis:
        ``yaw_of`` of its attitude (row-major in MjData: R_10, R_00 are items 3 and 0)."""
        r = self._site_xmat[site]
        return math.atan2(r.item(3), r.item(0))

    def contact_pairs(self) -> list[list[int]]:
        """The geoms ``[geom1, geom2]`` of each contact now."""
        return self.data.contact.geom.tolist() if self.data.ncon else []

    def foreign_contacts(self, pairs: list[list[int]] | None = None) -> list[tuple[str, str]]:
        """Contacts between the world and a robot geom other than the soles (a fall);
        ``pairs``: :meth:`contact_pairs`, if the caller has them already."""
        m, world, soles = self.model, self.world_geoms, self._sole_ids
        out = []
        for g1, g2 in self.contact_pairs() if pairs is None else pairs:
            if (g1 in world) == (g2 in world):
                continue
            if (g2 if g1 in world else g1) not in soles:
                out.append((m.geom(g1).name, m.geom(g2).name))
        return out

    def sole_touches(self, side: str, pairs: list[list[int]] | None = None) -> set[str]:
        """Names of the world geoms this sole touches (``pairs`` as in :meth:`foreign_contacts`)."""
        gid, out = self.sole_geom[side], set()
        for g1, g2 in self.contact_pairs() if pairs is None else pairs:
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
