"""The whole controller of Fig. 3: sensors and pointers in, leg joint velocities out."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from controller.body_rotator import AngularMomentumIntegrator, rotator_rate_xy, task_weights_floats
from controller.catching import capture_outside, level_rate
from controller.com_shifter import com_shifter_xy
from controller.com_velocity import ComFollow
from controller.config import ControllerConfig
from controller.estimator import Estimate, Estimator
from controller.ground import Footprint, GroundMap, SupportLevel
from controller.headings import Headings
from controller.jacobians import TASK_1, TASK_1_HARD, TASK_2, TASK_COM, Kinematics
from controller.lean import lean_rotation
from controller.model import RobotModel
from controller.modes import Mode, ModeInputs, TouchdownDetector, next_mode
from controller.output import ControlOutput, control_output
from controller.pdik import ChanDubey, pdik_weighted
from controller.preview import PreviewController
from controller.references import References, offset_toward, r_lift_of_stance, swing_reference, zmp_reference_xy
from controller.rotations import (
    log_rotation_xyz,
    low_pass_alpha,
    max2,
    min2,
    rot_z_shared,
    sat_scalar,
    sat_tilt_first,
    sat_xyz,
    yaw_of,
)
from controller.sensors import SensorReading
from controller.step_asks import PendingSteps, lowered_early, pointer_moved
from controller.swing import SwingShaper
from controller.swing_workspace import SwingWorkspace


class Controller:
    """The paper's step-by-step teleoperation controller on simulation (or hardware) time.

    ``step`` takes one :class:`SensorReading` every ``cfg.dt`` seconds and the latest
    pointer positions (world frame, sole centres; None when a pointer has not been seen)
    and returns the leg joint velocity commands to hold until the next step.

    ``pointer[side]`` holds the latest position of each pointer, ``pointer_yaw[side]`` its
    heading [rad] (None: the operator asks for none, and the foot keeps the heading last
    asked for it, or the one it had at the first step after a reset); both are set by
    :meth:`set_pointer`. ``yaw_b_ref`` and ``yaw_s_ref`` are the headings of the
    references R_B_ref and R_S_ref of this step (``Deviations.turning``).
    """

    def __init__(self, robot: RobotModel, cfg: ControllerConfig | None = None) -> None:
        self.robot = robot
        self.cfg = cfg or ControllerConfig.default()
        d = self.cfg.dev
        self.kin = Kinematics(robot)
        self.est = Estimator(robot, self.kin, self.cfg.dt, d.zmp_filter_tau, d.com_velocity_tau)
        td = (
            d.touchdown_hysteresis,
            d.touchdown_arm_n,
            d.touchdown_arm_s,
            d.touchdown_fire_n,
            d.touchdown_fire_samples,
        )
        self.touchdown = {s: TouchdownDetector(*td) for s in ("l", "r")}
        self.momentum = AngularMomentumIntegrator(d)
        self.swing = SwingShaper(d, self.cfg.dt)  # (17c) in single support
        self.pending = PendingSteps()  # steps asked while their foot carried the robot
        self.workspace = SwingWorkspace(d, self.cfg.rotator.foot_length, self.cfg.rotator.foot_width, self.cfg.dt)
        shifter = self.cfg.com_generator != "preview"  # preview control keeps its own state (it withstood less)
        # The follow of the estimated COM's velocity is (37)'s: preview control plans v_Gd from its
        # own cart-table state, which the follow would move v_Gd off unseen (Deviations.com_velocity_follow_tau).
        follow = d if shifter else replace(d, com_velocity_follow_tau=math.inf)
        self.com_follow = ComFollow(follow, self.cfg.dt, shifter)  # the soles' rolling or a push moves the COM
        self.preview = (
            PreviewController(self.cfg.com.h_g, self.cfg.dt, self.cfg.preview_n)
            if self.cfg.com_generator == "preview"
            else None
        )
        self._w_l = (0.0, 0.0)  # W_A,1-2 of the last step, low-passed (Deviations.w_l_tau)
        self._chan_dubey = ChanDubey(self.cfg.q_min, self.cfg.q_max, d.limit_weight_outside, d.limit_weight_max)
        self._omega, self._k_d = self.cfg.com.omega, self.cfg.com.k_d
        self._w_l_alpha = low_pass_alpha(self.cfg.dt, d.w_l_tau)
        self.reset()

    def reset(self, anchor: np.ndarray | None = None) -> None:
        """Back to D at rest; ``anchor``: world position of the left sole (None: the first
        reading puts the midpoint of the soles at the world origin)."""
        self.mode = Mode.D
        self.fell = False
        self.fall_reason = ""
        self.v_gd = np.zeros(2)
        self.u = np.zeros(12)
        self.swing.reset()
        self.workspace.reset()
        self.com_follow.reset()
        self._w_bd = (0.0, 0.0, 0.0)
        self.t_single = -math.inf
        self.catch_side: str | None = None  # the sole a catching step landed on, while D lasts (catch_stance)
        self.pointer: dict[str, np.ndarray | None] = {"l": None, "r": None}
        self.pointer_yaw: dict[str, float | None] = {"l": None, "r": None}
        self.pending.reset()
        self.lowered_away = False  # lowered away from its sole: late, even if the sole then pivots toward it
        self.headings = Headings(self.cfg.dev.swing_yaw_max)
        self.yaw_b_ref, self.yaw_s_ref = 0.0, 0.0
        self.ground = GroundMap()  # where the soles have stood (Deviations.ground_map)
        self.support_level = SupportLevel(self.cfg.dev.ground_level_rate)  # what the COM height follows
        self.momentum.reset()
        self.est.reset("l", anchor)
        for td in self.touchdown.values():
            td.reset()
        if self.preview is not None:
            self.preview.reset(None)

    def declare_fall(self, reason: str) -> None:
        """Stop commanding motion (e.g. the simulator saw a link other than a sole touch)."""
        self.fell = True
        self.fall_reason = reason

    def set_pointer(self, side: str, position: np.ndarray | None, yaw: float | None = None) -> None:
        """Latest pointer position of the ``"l"`` or ``"r"`` hand (world frame) [m] and the
        heading asked for that foot, ``yaw`` [rad] about the world's z axis (None: keep the
        foot's heading; only with ``Deviations.turning``)."""
        self.pointer[side] = None if position is None else np.asarray(position, dtype=float)
        self.pointer_yaw[side] = None if yaw is None else float(yaw)
        if yaw is not None:
            self.headings.ask(side, float(yaw))

    # ------------------------------------------------------------------ one control step
    # The 2- and 3-vectors of a step are plain floats (``e.sole_xyz``, ``e.com.tolist()``): numpy's
    # cost per call is many times their arithmetic. Matrix products stay numpy's (BLAS's sums).
    def step(self, s: SensorReading) -> ControlOutput:
        cfg, dev = self.cfg, self.cfg.dev
        e = self.est.update(s, self.mode.support if self.mode.single else None)
        self.estimate = e
        self._yaw = {"l": yaw_of(e.sole_R["l"]), "r": yaw_of(e.sole_R["r"])}  # the soles' headings [rad]
        com = e.com.tolist()
        if not self.fell:
            tilt = math.acos(max2(-1.0, min2(1.0, float(e.R_B[2, 2]))))
            if tilt > cfg.fall_tilt or com[2] < cfg.fall_com_height:
                self.declare_fall(f"torso tilt {tilt:.2f} rad or COM height {com[2]:.2f} m beyond the limits")
        if self.fell:
            self.u = np.zeros(12)
            status, refs = "fallen: controller stopped", self._refs(e)
            return control_output(s.t, self.u, self.mode, True, e, None, status, refs, (0.0, 0.0), 0.0, self._omega)

        # Events (14) and the mode machine (Fig. 4).
        sole = e.sole_xyz
        r_lift = (
            r_lift_of_stance(sole["l"], sole["r"], cfg.rotator.foot_width / 2.0, dev.r_lift_fraction)
            if dev.r_lift_from_stance
            else cfg.modes.r_lift
        )
        r_ref_now = zmp_reference_xy(self.mode, sole["l"], sole["r"], dev.zmp_inset)
        touchdown_l = touchdown_r = False
        if self.mode.single:
            sw = self.mode.other
            landing = self.touchdown[sw].update(e.force[sw], cfg.dt)
            touchdown_l, touchdown_r = (landing, False) if sw == "l" else (False, landing)
        zx, zy = e.zmp_filtered.tolist()
        zmp_error = math.hypot(zx - r_ref_now[0], zy - r_ref_now[1])
        capture_error, grounded = 0.0, False
        if dev.lift_capture_point and self.mode in (Mode.TL, Mode.TR):  # xi = p_G + v_Gd / omega
            vx, vy = self.v_gd.tolist()
            omega = self._omega
            ex, ey = com[0] + vx / omega - r_ref_now[0], com[1] + vy / omega - r_ref_now[1]
            capture_error = math.hypot(ex, ey)
            if dev.lift_capture_toward_swing is not None:
                past = offset_toward(ex, ey, sole[self.mode.support], sole[self.mode.other])
                if past > dev.lift_capture_toward_swing * r_lift:
                    capture_error = math.inf  # the COM still moves toward the foot to be lifted
        if dev.abort_before_liftoff and self.mode.single:  # the swing sole has not been unloaded yet
            sw = self.mode.other
            grounded = not self.touchdown[sw].armed and e.force[sw] > dev.touchdown_fire_n
        catch = dev.catch_lift and self.mode in (Mode.TL, Mode.TR) and self._capture_outside(e) > 0.0
        if catch:  # a catching step lifts at once: the push loads the support sole
            zmp_error = capture_error = 0.0
        raised_l, raised_r = self._raised("l", e), self._raised("r", e)
        if dev.pending_step and dev.late_step_tol is not None:
            raised_l, raised_r = self.pending.raised(self.mode, raised_l, raised_r, lambda side: self._moved(side, e))
        if self.mode is Mode.D and dev.transfer_settle_speed is not None:  # a transfer starts from (near) rest
            vx, vy = self.v_gd.tolist()
            if vx * vx + vy * vy > dev.transfer_settle_speed**2:
                raised_l = raised_r = False
        moved = dev.late_step_tol is not None and self.mode is not Mode.D and self._moved(self.mode.other, e)
        self.lowered_away |= moved and not (raised_r if self.mode.support == "l" else raised_l)  # stays late
        moved = moved or self.lowered_away
        inputs = ModeInputs(
            raised_l, raised_r, zmp_error, r_lift, touchdown_l, touchdown_r, capture_error, grounded, moved
        )
        tr = next_mode(self.mode, inputs, dev.abort_transfer, dev.abort_before_liftoff)
        # Every way out of single support (e_SDL, e_SDR, an abort before lift-off) ends with the
        # swing sole down where it is now: it has just landed.
        landed = self.mode.other if self.mode.single and tr.mode is not self.mode else None
        if tr.mode is not self.mode:
            self.mode = tr.mode
            self.swing.mode_changed()
            if tr.mode in (Mode.TL, Mode.TR):  # a pending step of the foot to be lifted began
                self.pending.started(tr.mode.other)
            if tr.mode.single:
                self.t_single = s.t
                self.swing.lifted_off(sole[tr.mode.other][2], catch)
                (sx, sy, _), (lx, ly, _) = sole[tr.mode.support], sole[tr.mode.other]
                r_sup = e.sole_R[tr.mode.support]
                behind = -(float(r_sup[0, 0]) * (lx - sx) + float(r_sup[1, 0]) * (ly - sy))
                self.workspace.lifted_off(behind)
                self.touchdown[tr.mode.other].reset()
        if self.mode.single and moved:  # lowered away before the sole left the floor (or rose clear): late
            p, up, shaper = self.pointer[self.mode.other], raised_r if self.mode is Mode.SL else raised_l, self.swing
            rising = dev.late_before_clear and not shaper.cleared_at(sole[self.mode.other][2])
            shaper.late |= lowered_early(p, up, grounded, rising, shaper.z_liftoff, cfg.modes.lift_height)
        if landed is not None:
            self.headings.touched_down(landed, self._yaw[landed])
            if dev.catch_stance and self.swing.catching:
                self.catch_side = landed
        self.lowered_away &= self.mode is not Mode.D
        if self.mode is not Mode.D:
            self.catch_side = None
        if dev.ground_map:
            self.ground.update(e.sole, self._yaw, landed, self.mode is Mode.D)
        refs = self._refs(e)
        rx, ry = refs.r_ref.tolist()

        # Constrained Jacobians (12)-(13) of this step's support foot: every task row in one product.
        sw, sup = self.mode.other, self.mode.support
        stance = self.catch_side is not None and dev.grounded_foot_hard
        if stance:  # after a catching step: the landed sole is the constraint (10)
            sup, sw = self.catch_side, "l" if self.catch_side == "r" else "r"
        rows = self.kin.task_rows(sup, sw)
        com_vel = rows[TASK_COM].dot(e.qdot_legs)  # measured COM velocity: encoders through (12)

        # COM shifter (37) or preview control, integrated into v_Gd.
        dt = cfg.dt
        ax, ay = self._com_acceleration(refs.r_ref, com, com_vel)
        v_gd = self.v_gd
        vx, vy = v_gd.tolist()
        v_gd[0], v_gd[1] = vx + ax * dt, vy + ay * dt
        v_gz = sat_scalar(cfg.p.v_lim, cfg.p.k_v * (refs.p_gz_ref - com[2]))  # (17a)

        # Body rotator (39) and the weights W_A.
        rot = cfg.rotator
        rate = (0.0, 0.0)
        saturated = dev.rotator_unsaturated_only and max2(abs(ax), abs(ay)) >= 0.999 * cfg.com.a_lim
        rotating = rot.enabled and self.mode.single and s.t - self.t_single >= dev.rotator_delay
        if rotating and not saturated:
            w2 = self._omega * self._omega
            zmp_src = (com[0] - ax / w2, com[1] - ay / w2) if dev.rotator_zmp == "ct" else (zx, zy)  # CT-ZMP (26)
            r0, r1 = rotator_rate_xy(self.robot.mass, (rx, ry), zmp_src)
            rate = (dev.rotator_gain * r0, dev.rotator_gain * r1)
        l_x, l_y = self.momentum.update_xy(rate, dt)
        yielding = rotating and s.t - self.t_single >= dev.rotator_swing_delay
        w_a = list(task_weights_floats(rot, dev, self.mode.single, (rx - zx, ry - zy), rotating, yielding, tilt))
        (w0, w1), alpha = self._w_l, self._w_l_alpha  # W_A,1-2 low-passed from the last step's
        w_a[0], w_a[1] = w0 + alpha * (w_a[0] - w0), w1 + alpha * (w_a[1] - w1)
        if yielding and dev.rotator_swing_weight is not None and dev.rotator_swing_hold_height is not None:
            known = dev.ground_map and self.workspace.ground_target is not None
            level = self.workspace.ground_target if known else sole[sup][2]
            held = 1.0 - (sole[sw][2] - level) / dev.rotator_swing_hold_height
            if held > 0.0:  # landing: the swing foot's x, y rows back toward w_S1
                w_s1 = rot.w_s1 if dev.w_s1 is None else dev.w_s1
                k = min2(held, 1.0)
                w_a[5], w_a[6] = w_a[5] + k * (w_s1 - w_a[5]), w_a[6] + k * (w_s1 - w_a[6])
        self._w_l = (w_a[0], w_a[1])

        # Saturated P controllers (17b-d): R_B_ref = Rz(yaw_b_ref), R_S_ref = Rz(yaw_s_ref) (paper: I).
        # .dot: the values of @, at less cost per call.
        r_b_err = rot_z_shared(refs.yaw_b_ref).dot(e.R_B.T) if dev.turning else e.R_B.T
        if dev.torso_lean:  # R_B_ref tipped toward the sole the COM moves onto
            r_b_err = lean_rotation(np.array(e.com[:2]), e.sole["l"], e.sole["r"], dev.torso_lean) @ r_b_err
        k_w, w_lim = cfg.p.k_omega, cfg.p.omega_lim
        bx, by, bz = log_rotation_xyz(r_b_err)
        w_bd = sat_xyz(w_lim, k_w * bx, k_w * by, k_w * bz)
        if dev.torso_acc_max is not None:  # no jump when the torso weight returns at touchdown
            px, py, pz = self._w_bd
            dx, dy, dz = sat_xyz(dev.torso_acc_max * dt, w_bd[0] - px, w_bd[1] - py, w_bd[2] - pz)
            w_bd = (px + dx, py + dy, pz + dz)
        self._w_bd = w_bd
        hard = dev.grounded_foot_hard and not self.mode.single
        if hard:  # a grounded foot is a contact: it keeps its position and attitude (17c-d unused)
            self.swing.idle()
            v_sd, w_sd = np.zeros(3), (0.0, 0.0, 0.0)
            if stance:  # the other grounded sole levelled against it, its centre held
                w_sd = level_rate(e.sole_R[sw], self._yaw[sw], dev.catch_level_gain, cfg.p.omega_lim)
        else:
            (sx, sy, sz), z_sup = sole[sw], sole[sup][2]
            (tx, ty, tz), k_v = refs.p_s_ref.tolist(), cfg.p.k_v
            v_sd = self.swing.shape(
                sat_xyz(cfg.p.v_lim, k_v * (tx - sx), k_v * (ty - sy), k_v * (tz - sz)),  # (17c)
                self.mode.single,
                sz,
                z_sup,
                e.force[sw],
                self.touchdown[sw].armed,
                self.workspace.ground_target if dev.ground_map else z_sup,
                self._yaw[sw],
                refs.yaw_s_ref if dev.turning else self._yaw[sw],  # R_S_ref = I: no heading to wait for
                math.hypot(tx - sx, ty - sy),
            )
            r_s_err = rot_z_shared(refs.yaw_s_ref).dot(e.sole_R[sw].T) if dev.turning else e.sole_R[sw].T
            ox, oy, oz = log_rotation_xyz(r_s_err)
            sat_w = sat_tilt_first if dev.swing_tilt_first else sat_xyz
            w_sd = sat_w(w_lim, k_w * ox, k_w * oy, k_w * oz)  # (17d)

        # PDIK (19)-(23).
        v_s = v_sd.tolist()
        v1 = np.array([*v_gd.tolist(), v_gz, *w_sd, *(v_s if hard else ())])
        v2 = np.array([l_x, l_y, *w_bd, *v_s])
        w_a2 = np.array([*w_a[:5], 0.0, 0.0, 0.0] if hard else w_a)  # the foot's rows: already a hard constraint
        q_legs = s.q[:12]
        s_b = self._chan_dubey.inv_sqrt_weights(q_legs, self.u)  # W_B^-1/2
        rows_w = rows * s_b  # (22a-b) for every task row at once
        u = pdik_weighted(rows_w[TASK_1_HARD if hard else TASK_1], v1, rows_w[TASK_2], v2, w_a2, s_b, cfg.pdik.damping)
        if not all(map(math.isfinite, u.tolist())):
            u = np.zeros(12)
        self.u = u
        a, l_gd = (ax, ay), self.momentum.value
        return control_output(
            s.t, u, self.mode, self.fell, e, tr.event, tr.status, refs, a, r_lift, self._omega, l_gd, com_vel, v_sd
        )

    # ------------------------------------------------------------------ helpers
    @property
    def footprints(self) -> list[Footprint]:
        """Where the soles have stood (``Deviations.ground_map``), oldest first."""
        return self.ground.footprints

    def _ground(self, p: np.ndarray | list[float]) -> float | None:
        rot = self.cfg.rotator
        return self.ground.ground_under(p, rot.foot_length, rot.foot_width, self.cfg.dev.ground_known_margin)

    def _raised(self, side: str, e: Estimate) -> bool:
        p = self.pointer[side]
        return p is not None and float(p[2]) - e.sole_xyz[side][2] > self.cfg.modes.lift_height

    def _moved(self, side: str, e: Estimate) -> bool:
        sx, sy, _ = e.sole_xyz[side]
        tol, length = self.cfg.dev.late_step_tol, self.cfg.rotator.foot_length
        return pointer_moved(self.pointer[side], self.pointer_yaw[side], (sx, sy), self._yaw[side], tol, length)

    def _refs(self, e: Estimate) -> References:
        cfg, mode, sole = self.cfg, self.mode, e.sole_xyz
        p_s_ref = swing_reference(mode, e.sole["l"], e.sole["r"], self.pointer["l"], self.pointer["r"])
        yaw_b, yaw_s, yaw_sup = (
            self.headings.refs(mode, self._yaw, self.pointer_yaw[mode.other]) if cfg.dev.turning else (0.0, 0.0, 0.0)
        )
        self.yaw_b_ref, self.yaw_s_ref = yaw_b, yaw_s
        hip = []
        if mode.single and cfg.dev.reach_clamp:
            (hx, hy, hz), (ox, oy, oz) = self.kin.position(f"{mode.other}_hip").tolist(), e.offset.tolist()
            hip = [hx + ox, hy + oy, hz + oz]
        support_heading = self._yaw[mode.support]
        target, clamped = self.workspace.target(
            mode,
            p_s_ref.tolist(),
            sole,
            hip,
            yaw_sup,
            support_heading,
            yaw_s - yaw_sup,
            self.swing.z_liftoff,
            self._ground,
        )
        r_ref = np.array(zmp_reference_xy(mode, sole["l"], sole["r"], cfg.dev.zmp_inset))
        p_gz = cfg.com.h_g - self.workspace.h_lower + self._ground_level(e)
        return References(r_ref, p_gz, np.array(target), clamped, yaw_b, yaw_s)

    def _capture_outside(self, e: Estimate) -> float:
        """How far [m] the estimated capture point (the estimated COM's rate) lies outside
        the soles' support polygon (-inf where the push latch is not in effect)."""
        if self.com_follow.push_latch is None or self.com_follow.rate is None:
            return -math.inf
        rot = self.cfg.rotator
        v = self.com_follow.rate.value
        return capture_outside(e.com.tolist(), v, self._omega, e.sole_xyz, self._yaw, rot.foot_length, rot.foot_width)

    def _ground_level(self, e: Estimate) -> float:
        """The level [m] under the COM height of (15b) (0 without
        ``Deviations.com_height_follows_ground``)."""
        if not self.cfg.dev.com_height_follows_ground:
            return 0.0
        sole = e.sole_xyz
        support = sole[self.mode.support][2] if self.mode.single else None
        return self.support_level.update(sole["l"][2], sole["r"][2], support, self.swing.z_liftoff, self.cfg.dt)

    def _com_acceleration(self, r_ref: np.ndarray, com: list[float], com_vel: np.ndarray) -> tuple[float, float]:
        """The desired COM acceleration (x, y) [m/s^2]; ``com`` [m] as plain floats."""
        cfg = self.cfg
        v = com_vel[:2] if cfg.dev.com_velocity_source == "measured" else self.v_gd
        if self.com_follow.active:
            followed = self.com_follow.update(com[0], com[1], self.v_gd, self.mode is Mode.D)
            v = v if followed is None else followed
        if self.preview is not None:
            ax, ay = self.preview.step(r_ref, np.array(com[:2]), v).tolist()
            return ax, ay
        return com_shifter_xy(cfg.com, r_ref.tolist(), com, v.tolist(), self._k_d)
