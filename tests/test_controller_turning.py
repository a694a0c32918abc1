"""Turning (``Deviations.turning``): the small rotation functions against closed forms, the
keep-apart and reach rules in the support sole's frame (a rule about two feet cannot depend
on which way the world's axes point), and the Controller's heading references (17b)/(17d)
on made-up readings."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_controller_controller import MG_CELL, Q0, Harness

from controller import ControllerConfig, Mode
from controller.references import clamp_to_reach, keep_feet_apart
from controller.rotations import log_rotation, mean_yaw, rot_z, wrap_angle, yaw_of

# ------------------------------------------------------------------ rotations


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def test_wrap_angle_keeps_the_direction_and_lands_in_minus_pi_to_pi() -> None:
    for a in (0.0, 0.3, -0.3, 3.0, -3.0, 7.0, -7.0, 100.0):
        w = wrap_angle(a)
        assert -math.pi <= w < math.pi
        assert math.cos(w) == pytest.approx(math.cos(a)) and math.sin(w) == pytest.approx(math.sin(a))
    assert wrap_angle(2 * math.pi + 0.3) == pytest.approx(0.3)
    assert wrap_angle(math.pi) == pytest.approx(-math.pi)


def test_rot_z_is_the_exponential_of_a_rotation_about_z_and_yaw_of_its_inverse() -> None:
    for yaw in (0.0, 0.4, -1.2, 3.0):
        assert np.allclose(log_rotation(rot_z(yaw)), [0.0, 0.0, wrap_angle(yaw)], atol=1e-12)  # (40)
        # the heading of Rz(yaw) Ry(pitch) Rx(roll) is yaw, whatever the tilt (|pitch| < pi/2)
        assert yaw_of(rot_z(yaw) @ _ry(0.3) @ _rx(-0.2)) == pytest.approx(wrap_angle(yaw))


def test_mean_yaw_takes_the_shorter_arc() -> None:
    assert mean_yaw(0.2, 0.6) == pytest.approx(0.4)
    assert mean_yaw(math.radians(170), math.radians(-170)) == pytest.approx(-math.pi)  # across +-pi, not 0
    assert mean_yaw(-0.1, 0.1) == pytest.approx(0.0)


# ------------------------------------------------------------------ rules in the support frame


def _turned(p: np.ndarray, yaw: float, about: np.ndarray) -> np.ndarray:
    return about + rot_z(yaw) @ (p - about)


@pytest.mark.parametrize("target", [(0.05, 0.16, 0.05), (0.3, 0.0, 0.05), (-0.2, 0.1, 0.02), (0.0, -0.4, 0.05)])
def test_keep_apart_turns_with_the_support_sole(target) -> None:
    """Rotating the whole scene (support sole and target) about the support sole rotates the
    kept-apart target by the same angle: the rule sees the feet, not the world's axes."""
    support = np.array([0.1, -0.16, 0.0])
    target = np.array(target)
    flat = keep_feet_apart(target, support, +1.0, 0.30, 0.24, min_apart=0.12)
    for yaw in (0.5, -1.3, 2.5):
        turned = keep_feet_apart(
            _turned(target, yaw, support), support, +1.0, 0.30, 0.24, min_apart=0.12, support_yaw=yaw
        )
        assert np.allclose(turned, _turned(flat, yaw, support), atol=1e-12)


def test_keep_apart_of_a_turned_sole_uses_its_turned_footprint() -> None:
    """Beside the support sole, a swing sole turned by 90 degrees against it is as wide as it
    is long: L/2 + W/2 + gap from the support sole's centre line to keep 2 cm between them."""
    support = np.zeros(3)
    out = keep_feet_apart(np.array([0.0, 0.10, 0.05]), support, +1.0, 0.30, 0.24, relative_yaw=math.pi / 2)
    assert out[1] == pytest.approx(0.12 + 0.15 + 0.02)
    out = keep_feet_apart(np.array([0.0, 0.10, 0.05]), support, +1.0, 0.30, 0.24, relative_yaw=math.radians(30))
    assert out[1] == pytest.approx(0.12 + 0.15 * 0.5 + 0.12 * math.cos(math.radians(30)) + 0.02)
    # toe to toe along the support sole: the turned sole's half length is L/2 |cos| + W/2 |sin|
    ends = 0.15 + 0.15 * math.cos(0.5) + 0.12 * math.sin(0.5) + 0.02
    beside = 0.12 + 0.15 * math.sin(0.5) + 0.12 * math.cos(0.5) + 0.02
    just_past = keep_feet_apart(np.array([ends + 1e-6, 0.0, 0.0]), support, +1.0, 0.30, 0.24, relative_yaw=0.5)
    assert just_past[1] == pytest.approx(beside, abs=1e-4)  # the taper starts there, continuously


def test_the_sideways_reach_is_measured_across_the_support_sole() -> None:
    hip = np.array([0.0, -0.10, 0.85])
    target = np.array([0.1, -0.6, 0.3])  # 0.5 m out from the hip: beyond reach_lateral 0.36
    flat, sideways, beyond = clamp_to_reach(target, hip, 0.74, 0.36, floor_z=0.0, ankle_height=0.08)
    assert sideways and not beyond and flat[1] == pytest.approx(hip[1] - 0.36)
    for yaw in (0.7, -2.0):
        turned, s2, b2 = clamp_to_reach(
            _turned(target, yaw, hip), hip, 0.74, 0.36, floor_z=0.0, yaw=yaw, ankle_height=0.08
        )
        assert (s2, b2) == (sideways, beyond) and np.allclose(turned, _turned(flat, yaw, hip), atol=1e-12)


# ------------------------------------------------------------------ the Controller's headings


def _left_turned(yaw: float) -> np.ndarray:
    q = Q0.copy()
    q[0] = yaw  # left hip yaw: the left sole turned by ``yaw`` about z, torso upright and ahead
    return q


def test_in_double_support_the_torso_heading_reference_is_the_mean_of_the_soles() -> None:
    h = Harness(ControllerConfig.default())
    h.q = _left_turned(0.3)
    out = h.step()
    assert out.mode is Mode.D and out.yaw_b_ref == pytest.approx(0.15, abs=1e-9)
    paper = Harness(ControllerConfig.paper())
    paper.q = _left_turned(0.3)
    assert paper.step().yaw_b_ref == 0.0  # (17b) with R_B_ref = I


def test_the_swing_sole_heads_for_the_pointer_yaw_within_swing_yaw_max_of_the_support() -> None:
    h = Harness(ControllerConfig.default())
    h.to_single_support_left()
    r_sole = h.ctl.pointer["r"]
    out = h.step(2 * MG_CELL, 0.0)
    assert out.yaw_s_ref == pytest.approx(0.0, abs=1e-9)  # no yaw asked: the heading after the reset
    h.ctl.set_pointer("r", r_sole, 0.3)
    out = h.step(2 * MG_CELL, 0.0)
    assert out.yaw_s_ref == pytest.approx(0.3)
    # (17d) as the high-priority task: the swing sole turns about +z at omega_lim
    kin = h.ctl.kin
    j_ang = kin.constrained(kin.frame_jacobian("r_sole")[3:6], kin.constraint_map("l"))
    assert np.allclose(j_ang @ out.u, [0.0, 0.0, 0.8], atol=1e-6)  # sat(0.8, 10 * 0.3 e_z)
    h.ctl.set_pointer("r", r_sole, 1.0)  # more than the hips allow
    assert h.step(2 * MG_CELL, 0.0).yaw_s_ref == pytest.approx(0.6)
    h.ctl.set_pointer("r", r_sole, -2 * math.pi + 0.3)  # the same heading as 0.3
    assert h.step(2 * MG_CELL, 0.0).yaw_s_ref == pytest.approx(0.3)
    h.ctl.set_pointer("r", r_sole)  # no yaw any more: the heading last asked is kept
    assert h.step(2 * MG_CELL, 0.0).yaw_s_ref == pytest.approx(0.3)
    assert h.ctl.pointer_yaw["r"] is None


def test_the_bound_is_relative_to_the_support_sole_heading() -> None:
    h = Harness(ControllerConfig.default())
    h.q = _left_turned(0.4)  # the support sole points 0.4 rad to the left
    h.to_single_support_left()
    h.ctl.set_pointer("r", h.ctl.pointer["r"], 1.3)
    out = h.step(2 * MG_CELL, 0.0)
    assert out.yaw_s_ref == pytest.approx(0.4 + 0.6, abs=1e-6)
    h.ctl.set_pointer("r", h.ctl.pointer["r"], -0.5)
    assert h.step(2 * MG_CELL, 0.0).yaw_s_ref == pytest.approx(0.4 - 0.6, abs=1e-6)


def test_without_turning_the_pointer_yaw_is_ignored() -> None:
    for cfg in (ControllerConfig.paper(), ControllerConfig.default().with_dev(turning=False)):
        h = Harness(cfg)
        h.to_single_support_left()
        h.ctl.set_pointer("r", h.ctl.pointer["r"], 0.5)
        out = h.step(2 * MG_CELL, 0.0)
        assert out.yaw_s_ref == 0.0 and out.yaw_b_ref == 0.0
