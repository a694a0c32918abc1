"""The whole Controller on made-up sensor readings (no physics): the robot is held in its
nominal pose and the load cells say where its weight is, so each rule shows on its own in
the outputs: the events of (14) and their timing, (15a)/(15d) with the reach and keep-apart
rules, the COM shifter (37), the integral of (39a), PDIK's high-priority task (19a) and the
landing-speed latch."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from app.robots import load_robot
from app.sim.simulation import SimConfig, Simulation
from controller import Controller, ControllerConfig, Mode, SensorReading
from controller.body_rotator import rotator_rate
from controller.config import G
from controller.model import ModelErrors, RobotModel

Q0 = Simulation(SimConfig(noise=False)).sensors().q.copy()  # nominal keyframe: soles at y = +-0.16
UPRIGHT = np.array([1.0, 0.0, 0.0, 0.0])
MG_CELL = 65.0 * G / 8  # each of the eight cells of a robot standing evenly
L_SOLE, R_SOLE = np.array([0.0, 0.16, 0.0]), np.array([0.0, -0.16, 0.0])


def _up(z: float) -> np.ndarray:
    return np.array([0.0, 0.0, z])


class Harness:
    """The controller on readings of a robot held in its pose: its COM never follows v_Gd,
    which ``Deviations.push_velocity_band`` would take for a push, and its capture point
    never gets nearer the support sole than (37)'s v_Gd takes it (0.12 of 0.16 m), which
    ``Deviations.lift_capture_toward_swing`` would wait on for ever: both rules are off here
    (their tests run the simulator: test_pushes.py, test_turning_pace.py)."""

    def __init__(self, cfg: ControllerConfig) -> None:
        self.robot = RobotModel(load_robot().robot, ModelErrors.off())
        self.ctl = Controller(self.robot, cfg.with_dev(push_velocity_band=None, lift_capture_toward_swing=None))
        self.t, self.q = 0.0, Q0.copy()

    def step(self, left: float = MG_CELL, right: float = MG_CELL):
        s = SensorReading(self.t, self.q.copy(), np.full(4, left), np.full(4, right), UPRIGHT, np.zeros(3))
        self.t += self.ctl.cfg.dt
        return self.ctl.step(s)

    def to_single_support_left(self, raise_to: float = 0.05):
        """D -> TL (right pointer raised) -> SL (all weight on the left cells)."""
        self.ctl.set_pointer("l", L_SOLE)
        self.ctl.set_pointer("r", R_SOLE + _up(raise_to))
        out = self.step()
        assert out.event == "e_DTL"
        while not out.mode.single:
            out = self.step(2 * MG_CELL, 0.0)
            assert self.t < 1.0
        return out


def test_events_of_eq_14_fire_at_the_thresholds_and_times_the_rules_give() -> None:
    # the pose is held, so the COM never leaves the midpoint: the ZMP test alone (the
    # capture point of Deviations.lift_capture_point is the next test's)
    h = Harness(ControllerConfig.default().with_dev(lift_capture_point=False))
    h.ctl.set_pointer("l", L_SOLE)
    h.ctl.set_pointer("r", R_SOLE + _up(0.015))  # under lift_height 0.02
    out = h.step()
    assert out.mode is Mode.D and out.event is None and np.allclose(out.zmp_ref, [0.0, 0.0], atol=1e-9)
    assert out.r_lift == pytest.approx(min(0.24 / 2, 0.45 * 0.16))  # r_lift_from_stance
    h.ctl.set_pointer("r", R_SOLE + _up(0.025))
    out = h.step()
    assert out.mode is Mode.TL and out.event == "e_DTL" and np.allclose(out.zmp_ref, L_SOLE[:2], atol=1e-9)
    # the filtered ZMP (tau 30 ms) moves from the midpoint onto the left sole: e_TS once
    # 0.16 (1 - alpha)^n <= r_lift = 0.072, that is on the 6th reading (alpha = 5/35)
    events = [h.step(2 * MG_CELL, 0.0).event for _ in range(6)]
    assert events == [None] * 5 + ["e_TS"] and h.ctl.mode is Mode.SL
    # touchdown: armed after 0.1 s unloaded, then 4 samples above 100 N
    for _ in range(20):
        assert h.step(2 * MG_CELL, 0.0).mode is Mode.SL
    events = [h.step(MG_CELL, 150.0 / 4).event for _ in range(4)]
    assert events == [None] * 3 + ["e_SDL"] and h.ctl.mode is Mode.D


def test_e_ts_waits_until_the_capture_point_is_over_the_support_sole_too() -> None:
    """``Deviations.lift_capture_point``: the ZMP is on the left sole at once, but the COM
    (held at the midpoint, 0.16 m away) is not, and nor is its capture point while v_Gd is
    small: e_TS waits until p_G + v_Gd / omega is within r_lift of the sole."""
    h = Harness(ControllerConfig.default())
    h.ctl.set_pointer("l", L_SOLE)
    h.ctl.set_pointer("r", R_SOLE + _up(0.025))
    assert h.step().event == "e_DTL"
    omega = h.ctl.cfg.com.omega
    for _ in range(200):
        xi = h.ctl.estimate.com[:2] + h.ctl.v_gd / omega  # what the next step tests
        out = h.step(2 * MG_CELL, 0.0)
        if out.event == "e_TS":
            break
        assert out.mode is Mode.TL
    assert out.event == "e_TS" and h.t > 7 * h.ctl.cfg.dt  # later than the ZMP alone (the 6th reading)
    assert math.hypot(*(xi - L_SOLE[:2])) <= out.r_lift


def test_the_com_shifter_of_eq_37_drives_the_com_toward_the_reference_zmp() -> None:
    h = Harness(ControllerConfig.default())
    h.ctl.set_pointer("l", L_SOLE)
    h.ctl.set_pointer("r", R_SOLE + _up(0.05))
    out = h.step()  # e_DTL: r_ref = left sole, p_G = (0, 0), v_G = 0
    assert np.allclose(out.a_gd, [40 * (0.0 - out.com[0]), 0.8], atol=1e-6)  # k_p e, y saturated
    out = h.step()
    k_d = 40 / math.sqrt(G / 0.765) + math.sqrt(G / 0.765)
    assert out.a_gd[1] == pytest.approx(min(0.8, 40 * (0.16 - out.com[1]) - k_d * 0.8 * 0.005), abs=1e-6)


def test_the_swing_target_follows_the_pointer_within_reach_and_apart_from_the_support_foot() -> None:
    h = Harness(ControllerConfig.default())
    h.to_single_support_left()
    h.ctl.set_pointer("r", np.array([0.1, -0.16, 0.05]))  # in reach, on its own side
    out = h.step(2 * MG_CELL, 0.0)
    assert np.allclose(out.swing_ref, [0.1, -0.16, 0.05]) and not out.clamped
    h.ctl.set_pointer("r", np.array([0.05, 0.16, 0.05]))  # onto the support sole
    out = h.step(2 * MG_CELL, 0.0)
    assert np.allclose(out.swing_ref, [0.05, 0.16 - 0.26, 0.05])  # beside it, 2 cm from its edge
    h.ctl.set_pointer("r", np.array([2.0, -0.16, 0.05]))  # far out of reach
    out = h.step(2 * MG_CELL, 0.0)
    hip = h.ctl.kin.placement("r_hip").translation + h.ctl.estimate.offset
    ankle = out.swing_ref + _up(0.08)
    assert out.clamped and np.linalg.norm(ankle - hip) <= 0.74 + 1e-9
    assert out.swing_ref[0] == pytest.approx(0.40)  # swing_reach_ahead of the support sole
    assert out.swing_ref[2] == pytest.approx(0.05)  # below the height bound: untouched
    h.ctl.set_pointer("r", np.array([0.2, -0.16, 2.0]))  # straight up
    out = h.step(2 * MG_CELL, 0.0)
    assert out.clamped and np.allclose(out.swing_ref, [0.2, -0.16, 0.25])  # swing_height_max


def test_without_the_workspace_the_reach_clamp_puts_a_far_target_on_the_reach_sphere() -> None:
    h = Harness(ControllerConfig.default().with_dev(swing_height_max=None))
    h.to_single_support_left()
    h.ctl.set_pointer("r", np.array([2.0, -0.16, 0.05]))
    out = h.step(2 * MG_CELL, 0.0)
    hip = h.ctl.kin.placement("r_hip").translation + h.ctl.estimate.offset
    ankle = out.swing_ref + _up(0.08)
    assert out.clamped and np.linalg.norm(ankle - hip) == pytest.approx(0.74, abs=1e-6)
    assert out.swing_ref[0] > 0.3  # toward the pointer, not somewhere else


def _crouched(ankle_tilt: float = 0.0) -> np.ndarray:
    """Both knees bent by 0.3 rad (the COM some centimetres under H_G = 0.765 m) and the right
    ankle pitched by ``ankle_tilt`` [rad] (the right sole no longer level)."""
    q = Q0.copy()
    for i in (0, 6):
        q[i + 2] -= 0.15
        q[i + 3] += 0.3
        q[i + 4] -= 0.15
    q[10] += ankle_tilt
    return q


def test_pdik_realises_the_com_velocity_of_eq_17a_and_37_as_its_high_priority_task() -> None:
    h = Harness(ControllerConfig.default())
    h.q = _crouched()
    for _ in range(10):
        out = h.step()
    kin, ctl = h.ctl.kin, h.ctl
    j_com = kin.constrained(kin.momentum_rows()[0:3], kin.constraint_map("l"))
    v_gz = min(1.0, 10.0 * (0.765 - out.com[2]))  # (17a): rise back to H_G
    assert v_gz > 0.2
    assert np.allclose(j_com @ out.u, [*ctl.v_gd, v_gz], atol=1e-6)


@pytest.mark.parametrize("tilt_first", [False, True])
def test_pdik_turns_the_swing_sole_back_to_level_at_omega_lim_eq_17d(tilt_first: bool) -> None:
    """(17d) saturates the sole's angular velocity as one vector (the paper), or its tilt
    first and the yaw in what is left (``Deviations.swing_tilt_first``): here the tilt alone
    asks more than omega_lim, so the small yaw error gets nothing."""
    h = Harness(ControllerConfig.default().with_dev(swing_tilt_first=tilt_first))
    h.to_single_support_left()
    h.q = _crouched(ankle_tilt=0.1)
    for _ in range(10):
        out = h.step(2 * MG_CELL, 0.0)
    kin, ctl = h.ctl.kin, h.ctl
    k = kin.constraint_map("l")
    tilt = pin.log3(ctl.estimate.sole_R["r"])  # the sole's rotation vector from level
    assert np.linalg.norm(tilt) == pytest.approx(0.1, abs=0.01)
    j_ang = kin.constrained(kin.frame_jacobian("r_sole")[3:6], k)
    assert abs(tilt[2]) > 0.005  # a yaw error too, which the two saturations treat apart
    if tilt_first:
        w = np.array([*(-0.8 * tilt[:2] / np.linalg.norm(tilt[:2])), 0.0])
    else:
        w = -0.8 * tilt / np.linalg.norm(tilt)  # sat(0.8, -10 tilt)
    assert np.allclose(j_ang @ out.u, w, atol=1e-6)
    j_com = kin.constrained(kin.momentum_rows()[0:3], k)
    v_gz = min(1.0, 10.0 * (0.765 - out.com[2]))
    assert np.allclose(j_com @ out.u, [*ctl.v_gd, v_gz], atol=1e-6)
    assert np.linalg.norm(ctl.v_gd) > 0.05  # the COM is on its way to the left sole


def test_the_paper_integrates_eq_39a_only_in_single_support() -> None:
    h = Harness(ControllerConfig.paper())
    h.ctl.set_pointer("l", L_SOLE)
    h.ctl.set_pointer("r", R_SOLE + _up(0.05))
    out = h.step()
    assert out.mode is Mode.TL and np.allclose(out.l_gd, 0.0)  # (39c): no rate outside SL/SR
    out = h.step(2 * MG_CELL, 0.0)
    assert out.mode is Mode.SL  # the paper's raw ZMP is at once within 0.12 m
    moved = 0.0
    for _ in range(40):
        prev = out.l_gd.copy()
        out = h.step(2 * MG_CELL, 0.0)
        rate = rotator_rate(h.robot.mass, out.zmp_ref, out.ct_zmp)  # (39a) on the CT-ZMP
        assert np.allclose(out.l_gd, prev + rate * 0.005, atol=1e-9)
        moved += float(np.linalg.norm(rate)) * 0.005
    assert moved > 1.0  # [kg m^2/s]: a real rate was integrated, not a zero one


def test_the_default_rotator_waits_0_2_s_after_lift_off() -> None:
    h = Harness(ControllerConfig.default())
    h.to_single_support_left()
    for _ in range(int(0.2 / 0.005) - 1):
        assert np.allclose(h.step(2 * MG_CELL, 0.0).l_gd, 0.0)


def _raised_right_foot() -> np.ndarray:
    q = Q0.copy()
    q[8] -= 0.1  # right hip pitch forward
    q[9] += 0.2  # right knee bent
    q[10] -= 0.1  # ankle keeps the sole about level
    return q


def test_a_sole_that_touched_lands_at_landing_speed_even_after_a_bounce() -> None:
    dev = ControllerConfig.default().dev
    h = Harness(ControllerConfig.default())
    h.to_single_support_left()
    h.q = _raised_right_foot()
    h.ctl.set_pointer("r", np.array([0.05, -0.16, -0.1]))  # pushed into the floor to land
    for _ in range(60):
        out = h.step(2 * MG_CELL, 0.0)  # 0.3 s unloaded: touchdown armed
    height = out.swing[2] - out.sole["l"][2]
    assert 0.03 < height < 0.07  # where (17c) alone would descend faster than the approach allows
    assert out.v_sd[2] == pytest.approx(-(dev.landing_speed + dev.landing_approach_gain * height), rel=1e-6)
    out = h.step(2 * MG_CELL, 80.0 / 4)  # the sole touches with 80 N (> landing_n, < the 100 N of e_SD)
    assert out.mode is Mode.SL and out.v_sd[2] == pytest.approx(-dev.landing_speed)
    for _ in range(20):  # it bounces off again: still latched until the mode changes
        out = h.step(2 * MG_CELL, 0.0)
        assert out.v_sd[2] == pytest.approx(-dev.landing_speed)


def test_the_landing_latch_is_released_once_the_sole_is_lifted_clear_again() -> None:
    """``Deviations.landing_unlatch_height``: a sole that touched (latch set), was unloaded
    and has risen more than 3 cm above where it touched descends by the landing approach
    again, not at the landing speed."""
    dev = ControllerConfig.default().dev
    h = Harness(ControllerConfig.default())
    h.to_single_support_left()
    h.q = _raised_right_foot()
    h.ctl.set_pointer("r", np.array([0.05, -0.16, -0.1]))
    for _ in range(60):
        out = h.step(2 * MG_CELL, 0.0)
    touched = out.swing[2]
    out = h.step(2 * MG_CELL, 80.0 / 4)  # latched
    assert out.v_sd[2] == pytest.approx(-dev.landing_speed)
    q = _raised_right_foot()
    q[8] -= 0.3
    q[9] += 0.6
    q[10] -= 0.3
    h.q = q  # the operator carried it up again
    for _ in range(30):
        out = h.step(2 * MG_CELL, 0.0)
    assert out.swing[2] - touched > dev.landing_unlatch_height
    assert out.v_sd[2] < -1.5 * dev.landing_speed  # no longer held at the landing speed
