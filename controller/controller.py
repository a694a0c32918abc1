"""The whole controller of Fig. 3: sensors and pointers in, leg joint velocities out."""

from __future__ import annotations

import math

import numpy as np

from controller.body_rotator import AngularMomentumIntegrator, rotator_rate, task_weights
from controller.com_shifter import com_shifter_acceleration, ct_zmp
from controller.config import ControllerConfig
from controller.estimator import Estimate, Estimator
from controller.ground import Footprint, GroundMap, SupportLevel
from controller.headings import Headings
from controller.jacobians import Kinematics
from controller.model import RobotModel
from controller.modes import Mode, ModeInputs, TouchdownDetector, next_mode
from controller.output import ControlOutput
from controller.pdik import chan_dubey_weights, pdik
from controller.preview import PreviewController
from controller.references import (
    References,
    clamp_to_reach,
    clamp_to_workspace,
    keep_feet_apart,
    swing_reference,
    zmp_reference,
)
from controller.rotations import log_rotation, low_pass_alpha, rot_z_shared, sat, sat_scalar, wrap_angle, yaw_of
from controller.sensors import SensorReading
from controller.swing import SwingShaper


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
        self.touchdown = {
            s: TouchdownDetector(
                d.touchdown_hysteresis,
                d.touchdown_arm_n,
                d.touchdown_arm_s,
                d.touchdown_fire_n,
                d.touchdown_fire_samples,
            )
            for s in ("l", "r")
        }
        self.momentum = AngularMomentumIntegrator(d)
        self.swing = SwingShaper(d, self.cfg.dt)  # (17c) in single support
        self.preview = (
            PreviewController(self.cfg.com.h_g, self.cfg.dt, self.cfg.preview_n)
            if self.cfg.com_generator == "preview"
            else None
        )
        self._w_a = np.zeros(8)
        self._q_min, self._q_max = self.cfg.q_min, self.cfg.q_max  # arrays built once, not per step
        self.reset()

    def reset(self, anchor: np.ndarray | None = None) -> None:
        """Back to D at rest; ``anchor``: world position of the left sole (None: the first
        reading puts the midpoint of the soles at the world origin)."""
        self.mode = Mode.D
        self.fell = False
        self.fall_reason = ""
        self.v_gd = np.zeros(2)
        self.u = np.zeros(12)
        self.h_lower = 0.0
        self.swing.reset()
        self._w_bd = np.zeros(3)
        self._behind_liftoff = 0.0
        self.t_single = -math.inf
        self.pointer: dict[str, np.ndarray | None] = {"l": None, "r": None}
        self.pointer_yaw: dict[str, float | None] = {"l": None, "r": None}
        self.headings = Headings(self.cfg.dev.swing_yaw_max)
        self.yaw_b_ref, self.yaw_s_ref = 0.0, 0.0
        self.ground = GroundMap()  # where the soles have stood (Deviations.ground_map)
        self.ground_target: float | None = None  # ground level under the swing target [m], None: unknown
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
    def step(self, s: SensorReading) -> ControlOutput:
        cfg, dev = self.cfg, self.cfg.dev
        e = self.est.update(s, self.mode.support if self.mode.single else None)
        self.estimate = e
        self._yaw = {"l": yaw_of(e.sole_R["l"]), "r": yaw_of(e.sole_R["r"])}  # the soles' headings [rad]
        if not self.fell:
            tilt = math.acos(max(-1.0, min(1.0, float(e.R_B[2, 2]))))
            if tilt > cfg.fall_tilt or e.com[2] < cfg.fall_com_height:
                self.declare_fall(f"torso tilt {tilt:.2f} rad or COM height {e.com[2]:.2f} m beyond the limits")
        if self.fell:
            self.u = np.zeros(12)
            return self._output(s.t, e, None, "fallen: controller stopped", self._refs(e), np.zeros(2), 0.0)

        # Events (14) and the mode machine (Fig. 4).
        r_lift = self._r_lift(e)
        r_ref_now = zmp_reference(self.mode, e.sole["l"], e.sole["r"])
        raised = {side: self._raised(side, e) for side in ("l", "r")}
        touchdown = {"l": False, "r": False}
        if self.mode.single:
            sw = self.mode.other
            touchdown[sw] = self.touchdown[sw].update(e.force[sw], cfg.dt)
        zmp_error = math.hypot(*(e.zmp_filtered - r_ref_now).tolist())
        capture_error, grounded = 0.0, False
        if dev.lift_capture_point and self.mode in (Mode.TL, Mode.TR):  # xi = p_G + v_Gd / omega
            xi = e.com[:2] + self.v_gd / cfg.com.omega
            capture_error = math.hypot(*(xi - r_ref_now).tolist())
        if dev.abort_before_liftoff and self.mode.single:  # the swing sole has not been unloaded yet
            sw = self.mode.other
            grounded = not self.touchdown[sw].armed and e.force[sw] > dev.touchdown_fire_n
        inputs = ModeInputs(
            raised["l"], raised["r"], zmp_error, r_lift, touchdown["l"], touchdown["r"], capture_error, grounded
        )
        tr = next_mode(self.mode, inputs, dev.abort_transfer, dev.abort_before_liftoff)
        # Every way out of single support (e_SDL, e_SDR, an abort before lift-off) ends with the
        # swing sole down where it is now: it has just landed.
        landed = self.mode.other if self.mode.single and tr.mode is not self.mode else None
        if tr.mode is not self.mode:
            self.mode = tr.mode
            self.swing.mode_changed()
            if tr.mode.single:
                self.t_single = s.t
                self.swing.lifted_off(float(e.sole[tr.mode.other][2]))
                sup, lift = e.sole[tr.mode.support], e.sole[tr.mode.other]
                r_sup = e.sole_R[tr.mode.support]
                behind = -(float(r_sup[0, 0]) * float(lift[0] - sup[0]) + float(r_sup[1, 0]) * float(lift[1] - sup[1]))
                self._behind_liftoff = max(0.0, behind)  # how far behind the support sole it lifted off [m]
                self.touchdown[tr.mode.other].reset()
        if landed is not None:
            self.headings.touched_down(landed, self._yaw[landed])
        if dev.ground_map:
            self.ground.update(e.sole, self._yaw, landed, self.mode is Mode.D)
        refs = self._refs(e)

        # Constrained Jacobians (12)-(13) of this step's support foot.
        kin, sw = self.kin, self.mode.other
        k = kin.constraint_map(self.mode.support)
        mom = kin.momentum_rows()
        js = kin.frame_jacobian(f"{sw}_sole")
        jb = kin.frame_jacobian("torso")
        j_com = kin.constrained(mom[0:3], k)
        com_vel = j_com @ e.qdot_legs  # measured COM velocity: encoders through (12)

        # COM shifter (37) or preview control, integrated into v_Gd.
        a = self._com_acceleration(refs.r_ref, e.com, com_vel)
        self.v_gd += a * cfg.dt
        v_gz = sat_scalar(cfg.p.v_lim, cfg.p.k_v * (refs.p_gz_ref - e.com[2]))  # (17a)

        # Body rotator (39) and the weights W_A.
        rot = cfg.rotator
        rate = np.zeros(2)
        saturated = dev.rotator_unsaturated_only and max(abs(a[0]), abs(a[1])) >= 0.999 * cfg.com.a_lim
        rotating = rot.enabled and self.mode.single and s.t - self.t_single >= dev.rotator_delay
        if rotating and not saturated:
            zmp_src = ct_zmp(e.com, a, cfg.com.omega) if dev.rotator_zmp == "ct" else e.zmp_filtered
            rate = dev.rotator_gain * rotator_rate(self.robot.mass, refs.r_ref, zmp_src)
        l_gd = self.momentum.update(rate, cfg.dt)
        w_l_prev = self._w_a[0:2].copy()
        yielding = rotating and s.t - self.t_single >= dev.rotator_swing_delay
        w_a = task_weights(rot, dev, self.mode.single, refs.r_ref - e.zmp_filtered, self._w_a, rotating, yielding, tilt)
        w_a[0:2] = w_l_prev + low_pass_alpha(cfg.dt, dev.w_l_tau) * (w_a[0:2] - w_l_prev)
        if yielding and dev.rotator_swing_weight is not None and dev.rotator_swing_hold_height is not None:
            known = dev.ground_map and self.ground_target is not None
            level = self.ground_target if known else float(e.sole[self.mode.support][2])
            held = 1.0 - (float(e.sole[sw][2]) - level) / dev.rotator_swing_hold_height
            if held > 0.0:  # landing: the swing foot's x, y rows back toward w_S1
                w_s1 = rot.w_s1 if dev.w_s1 is None else dev.w_s1
                w_a[5:7] += min(held, 1.0) * (w_s1 - w_a[5:7])

        # Saturated P controllers (17b-d): R_B_ref = Rz(yaw_b_ref), R_S_ref = Rz(yaw_s_ref) (paper: I).
        if dev.turning:
            r_b_err, r_s_err = rot_z_shared(refs.yaw_b_ref) @ e.R_B.T, rot_z_shared(refs.yaw_s_ref) @ e.sole_R[sw].T
        else:
            r_b_err, r_s_err = e.R_B.T, e.sole_R[sw].T
        w_bd = sat(cfg.p.omega_lim, cfg.p.k_omega * log_rotation(r_b_err))
        if dev.torso_acc_max is not None:  # no jump when the torso weight returns at touchdown
            w_bd = self._w_bd + sat(dev.torso_acc_max * cfg.dt, w_bd - self._w_bd)
        self._w_bd = w_bd
        z_sw, z_sup = float(e.sole[sw][2]), float(e.sole[self.mode.support][2])
        v_sd = self.swing.shape(
            sat(cfg.p.v_lim, cfg.p.k_v * (refs.p_s_ref - e.sole[sw])),  # (17c)
            self.mode.single,
            z_sw,
            z_sup,
            e.force[sw],
            self.touchdown[sw].armed,
            self.ground_target if dev.ground_map else z_sup,
        )
        w_sd = sat(cfg.p.omega_lim, cfg.p.k_omega * log_rotation(r_s_err))
        hard = dev.grounded_foot_hard and not self.mode.single
        if hard:  # a grounded foot is a contact: it keeps its position and attitude
            v_sd, w_sd = np.zeros(3), np.zeros(3)

        # PDIK (19)-(23).
        rows1 = [js[3:6]] + ([js[0:3]] if hard else [])
        v1 = [self.v_gd, [v_gz], w_sd] + ([v_sd] if hard else [])
        j1 = np.concatenate([j_com, kin.constrained(np.concatenate(rows1), k)])
        j2 = kin.constrained(np.concatenate([mom[3:5], jb[3:6], js[0:3]]), k)
        v2 = np.concatenate([l_gd, w_bd, v_sd])
        w_a2 = w_a.copy()
        if hard:
            w_a2[5:8] = 0.0  # already a hard constraint
        q_legs = s.q[:12]
        w_b = chan_dubey_weights(
            q_legs, self.u, self._q_min, self._q_max, dev.limit_weight_outside, dev.limit_weight_max
        )
        u = pdik(j1, np.concatenate(v1), j2, v2, w_a2, w_b, cfg.pdik.damping)
        if not np.isfinite(u).all():
            u = np.zeros(12)
        self.u = u
        return self._output(s.t, e, tr.event, tr.status, refs, a, r_lift, l_gd, com_vel, v_sd)

    # ------------------------------------------------------------------ helpers
    @property
    def footprints(self) -> list[Footprint]:
        """Where the soles have stood (``Deviations.ground_map``), oldest first."""
        return self.ground.footprints

    def _ground(self, p: np.ndarray) -> float | None:
        rot = self.cfg.rotator
        return self.ground.ground_under(p, rot.foot_length, rot.foot_width, self.cfg.dev.ground_known_margin)

    def _raised(self, side: str, e: Estimate) -> bool:
        p = self.pointer[side]
        return p is not None and p[2] - e.sole[side][2] > self.cfg.modes.lift_height

    def _r_lift(self, e: Estimate) -> float:
        cfg = self.cfg
        if not cfg.dev.r_lift_from_stance:
            return cfg.modes.r_lift
        d = 0.5 * math.hypot(*(e.sole["l"][:2] - e.sole["r"][:2]).tolist())
        return min(cfg.rotator.foot_width / 2.0, cfg.dev.r_lift_fraction * d)

    def _refs(self, e: Estimate) -> References:
        cfg, mode = self.cfg, self.mode
        p_s_ref = swing_reference(mode, e.sole["l"], e.sole["r"], self.pointer["l"], self.pointer["r"])
        yaw_b, yaw_s, yaw_sup = (
            self.headings.refs(mode, self._yaw, self.pointer_yaw[mode.other]) if cfg.dev.turning else (0.0, 0.0, 0.0)
        )
        self.yaw_b_ref, self.yaw_s_ref = yaw_b, yaw_s
        clamped = False
        if mode.single and cfg.dev.reach_clamp:
            hip = self.kin.placement(f"{mode.other}_hip").translation + e.offset
            pointer_below = p_s_ref[2] < e.sole[mode.other][2] - 0.01
            side = 1.0 if mode.other == "l" else -1.0
            rot = cfg.rotator

            def apart(p: np.ndarray) -> np.ndarray:
                return keep_feet_apart(
                    p,
                    e.sole[mode.support],
                    side,
                    rot.foot_length,
                    rot.foot_width,
                    min_apart=cfg.dev.feet_min_apart,
                    support_yaw=yaw_sup,
                    relative_yaw=wrap_angle(yaw_s - yaw_sup),
                )

            p_s_ref = apart(p_s_ref)
            high = False
            if cfg.dev.swing_height_max is not None:
                d = cfg.dev
                p_s_ref, high = clamp_to_workspace(
                    p_s_ref,
                    e.sole[mode.support],
                    self._yaw[mode.support],
                    d.swing_height_max,
                    d.swing_height_back_slope,
                    d.swing_height_min,
                    d.swing_reach_ahead,
                    max(d.swing_reach_behind, self._behind_liftoff if d.swing_reach_behind_liftoff else 0.0),
                    self.swing.z_liftoff + d.swing_height_min if d.ground_map else -math.inf,
                    side,
                    math.inf if d.swing_reach_out is None else d.swing_reach_out,
                    d.swing_reach_out_raised,
                )
                if high and d.keep_apart_after_workspace:  # the clamp may have moved it beside the support sole
                    p_s_ref = apart(p_s_ref)
            drop = cfg.dev.reach_lower_max - self.h_lower if pointer_below else 0.0
            floor = float(e.sole[mode.support][2])
            if cfg.dev.ground_map:
                self.ground_target = self._ground(p_s_ref)
                floor = floor if self.ground_target is None else self.ground_target
            p_s_ref, sideways, beyond = clamp_to_reach(
                p_s_ref, hip, cfg.dev.reach_max, cfg.dev.reach_lateral, drop, floor, yaw_sup, cfg.dev.ankle_height
            )
            clamped = sideways or beyond or high
            if beyond and pointer_below:  # lowering the COM lengthens the reach, not the abduction
                self.h_lower = min(cfg.dev.reach_lower_max, self.h_lower + cfg.dev.reach_lower_rate * cfg.dt)
        elif mode is Mode.D:
            self.h_lower = max(0.0, self.h_lower - cfg.dev.reach_lower_rate * cfg.dt)
        if mode.single and cfg.dev.ground_map and not cfg.dev.reach_clamp:
            self.ground_target = self._ground(p_s_ref)
        r_ref = zmp_reference(mode, e.sole["l"], e.sole["r"])
        return References(r_ref, cfg.com.h_g - self.h_lower + self._ground_level(e), p_s_ref, clamped, yaw_b, yaw_s)

    def _ground_level(self, e: Estimate) -> float:
        """The level [m] under the COM height of (15b) (0 without
        ``Deviations.com_height_follows_ground``)."""
        if not self.cfg.dev.com_height_follows_ground:
            return 0.0
        support = float(e.sole[self.mode.support][2]) if self.mode.single else None
        return self.support_level.update(
            float(e.sole["l"][2]), float(e.sole["r"][2]), support, self.swing.z_liftoff, self.cfg.dt
        )

    def _com_acceleration(self, r_ref: np.ndarray, com: np.ndarray, com_vel: np.ndarray) -> np.ndarray:
        cfg = self.cfg
        v = com_vel[:2] if cfg.dev.com_velocity_source == "measured" else self.v_gd
        if self.preview is not None:
            return self.preview.step(r_ref, com[:2], v)
        return com_shifter_acceleration(cfg.com, r_ref, com, v)

    def _output(
        self,
        t: float,
        e: Estimate,
        event: str | None,
        status: str,
        refs: References,
        a: np.ndarray,
        r_lift: float,
        l_gd: np.ndarray | None = None,
        com_vel: np.ndarray | None = None,
        v_sd: np.ndarray | None = None,
    ) -> ControlOutput:
        sw = self.mode.other
        return ControlOutput(
            t=t,
            u=self.u,
            mode=self.mode,
            event=event,
            status=status,
            fell=self.fell,
            zmp=e.zmp,
            zmp_ref=refs.r_ref,
            ct_zmp=ct_zmp(e.com, a, self.cfg.com.omega),
            com=e.com,
            com_vel=np.zeros(3) if com_vel is None else com_vel,
            a_gd=a,
            l_gd=np.zeros(2) if l_gd is None else l_gd.copy(),
            swing_ref=refs.p_s_ref,
            swing=e.sole[sw],  # the estimate's sole positions are new arrays every step
            sole=dict(e.sole),
            r_lift=r_lift,
            clamped=refs.clamped,
            v_sd=np.zeros(3) if v_sd is None else v_sd,
            yaw_b_ref=refs.yaw_b_ref,
            yaw_s_ref=refs.yaw_s_ref,
        )
