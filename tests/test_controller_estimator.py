"""State estimation from the sensors (controller/estimator.py): leg odometry, the load-cell
ZMP as a centre of pressure, and the first-order filters, against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from app.robots import load_robot
from app.sim.simulation import SimConfig, Simulation
from controller.estimator import ANCHOR_HYSTERESIS, Estimator
from controller.jacobians import Kinematics
from controller.model import ModelErrors, RobotModel
from controller.sensors import SensorReading

DT = 0.005
# The robot's nominal keyframe (assets/biped.xml): soles at y = +-0.16, COM 0.765 m over
# their midpoint; the cells sit at x = +-0.15, y = +-0.12 about each sole centre.
Q0 = Simulation(SimConfig(noise=False)).sensors().q.copy()
UPRIGHT = np.array([1.0, 0.0, 0.0, 0.0])


def _reading(t: float = 0.0, q: np.ndarray | None = None, left=(80.0,) * 4, right=(80.0,) * 4, quat=UPRIGHT):
    return SensorReading(
        t, Q0.copy() if q is None else q, np.array(left, float), np.array(right, float), quat, np.zeros(3)
    )


@pytest.fixture
def est() -> Estimator:
    robot = RobotModel(load_robot().robot, ModelErrors.off())
    return Estimator(robot, Kinematics(robot), DT, zmp_tau=0.03, vel_tau=0.01)


def test_the_first_reading_puts_the_midpoint_of_the_soles_at_the_origin(est: Estimator) -> None:
    e = est.update(_reading(), None)
    assert np.allclose(e.sole["l"], [0.0, 0.16, 0.0], atol=1e-9)
    assert np.allclose(e.sole["r"], [0.0, -0.16, 0.0], atol=1e-9)
    assert np.allclose(e.com, [0.0, 0.0, 0.765], atol=1e-6)  # the keyframe's design
    assert np.allclose(e.R_B, np.eye(3))


@pytest.mark.parametrize(
    ("left", "right", "zmp"),
    [
        ((100,) * 4, (100,) * 4, (0.0, 0.0)),  # equal soles: their midpoint
        ((100,) * 4, (0,) * 4, (0.0, 0.16)),  # one sole, evenly loaded: its centre
        ((200, 200, 0, 0), (0,) * 4, (0.15, 0.16)),  # front cells only: the front edge
        ((300, 100, 300, 100), (0,) * 4, (0.0, 0.16 + 0.12 * 0.5)),  # (600 - 200) / 800 of 0.12
        ((4, 4, 4, 4), (100,) * 4, (0.0, -0.16)),  # a sole under MIN_FOOT_FORCE is left out
        ((300,) * 4, (100,) * 4, (0.0, 0.08)),  # 3:1 between the soles
    ],
)
def test_the_zmp_is_the_centre_of_pressure_of_the_loaded_cells(est: Estimator, left, right, zmp) -> None:
    e = est.update(_reading(left=left, right=right), None)
    assert np.allclose(e.zmp, zmp, atol=1e-9)


def test_the_filtered_zmp_and_joint_velocities_are_first_order_lags(est: Estimator) -> None:
    est.update(_reading(left=(100,) * 4, right=(100,) * 4), None)  # filter starts at (0, 0)
    rate = 0.3  # [rad/s] on the right knee: the loaded left sole (the anchor) does not move
    a_zmp, a_vel = DT / (0.03 + DT), DT / (0.01 + DT)
    for n in range(1, 21):
        q = Q0.copy()
        q[9] += rate * n * DT
        e = est.update(_reading(n * DT, q, left=(100,) * 4, right=(0,) * 4), None)
        assert e.zmp_filtered[1] == pytest.approx(0.16 * (1 - (1 - a_zmp) ** n), abs=1e-9)
        assert e.qdot_legs[9] == pytest.approx(rate * (1 - (1 - a_vel) ** n), abs=1e-9)
        assert np.allclose(np.delete(e.qdot_legs, 9), 0.0, atol=1e-12)


def test_leg_odometry_holds_the_support_sole_where_it_is(est: Estimator) -> None:
    est.update(_reading(), None)
    q = Q0.copy()
    q[6:12] += [0.1, -0.05, -0.3, 0.4, 0.1, 0.05]  # the right (swing) leg moves
    e = est.update(_reading(q=q), "l")
    assert np.allclose(e.sole["l"], [0.0, 0.16, 0.0], atol=1e-9)
    assert np.linalg.norm(e.sole["r"] - [0.0, -0.16, 0.0]) > 0.03
    q[0:6] += [0.05, 0.02, -0.1, 0.2, -0.1, -0.02]  # and the support leg too, with a tilted torso
    tilt = np.array([np.cos(0.05), np.sin(0.05), 0.0, 0.0])
    e = est.update(_reading(q=q, quat=tilt), "l")
    assert np.allclose(e.sole["l"], [0.0, 0.16, 0.0], atol=1e-9)


def test_in_double_support_the_anchor_moves_to_the_more_loaded_sole_without_a_jump(est: Estimator) -> None:
    est.update(_reading(), None)
    q = Q0.copy()
    q[6:12] += [0.0, 0.0, -0.2, 0.3, -0.1, 0.0]  # a pose in which the soles are not level
    f = 100.0 * ANCHOR_HYSTERESIS
    e1 = est.update(_reading(q=q, left=(100,) * 4, right=(0.99 * f,) * 4), None)
    assert est.anchor_side == "l"  # not 1.5 times more: no change
    e2 = est.update(_reading(q=q, left=(100,) * 4, right=(1.01 * f,) * 4), None)
    assert est.anchor_side == "r"
    for side in ("l", "r"):
        assert np.allclose(e1.sole[side], e2.sole[side], atol=1e-12)  # re-anchored where it was
    q2 = q.copy()
    q2[0:6] += [0.0, 0.0, -0.1, 0.2, -0.1, 0.0]
    e3 = est.update(_reading(q=q2, left=(100,) * 4, right=(1.01 * f,) * 4), None)
    assert np.allclose(e3.sole["r"], e2.sole["r"], atol=1e-12)  # now the right sole holds still
