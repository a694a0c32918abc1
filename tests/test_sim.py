"""The simulation itself: standing, servo tracking, determinism, terrains, contact settings."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from app.info import robot_info
from app.robots import load_robot
from app.sim.simulation import SimConfig, Simulation
from app.sim.terrain import TERRAINS

LEG_JOINT_NAMES = load_robot().robot.leg_joints  # the biped's

ZERO = np.zeros(12)


def tilt(sim: Simulation) -> float:
    """Angle between the torso's z axis and the vertical [rad]."""
    return float(np.arccos(np.clip(sim.data.xmat[1].reshape(3, 3)[2, 2], -1.0, 1.0)))


# ---------------------------------------------------------------------------- standing
def test_stands_ten_seconds_holding_the_nominal_posture() -> None:
    sim = Simulation(SimConfig(seed=0))
    q0 = sim.data.qpos[sim.q_adr].copy()
    com0 = sim.com()
    lowest = np.inf
    for _ in range(round(10.0 / sim.dt)):
        sim.step(ZERO)
        z = sim.com()[2]
        lowest = min(lowest, z)
        assert z > 0.7
        assert sim.foreign_contacts() == []
    assert sim.time == pytest.approx(10.0, abs=1e-9)
    # Settled, not just upright: the servos' compliance costs a few millimetres only.
    assert lowest > com0[2] - 0.01
    assert np.linalg.norm(sim.com()[:2] - com0[:2]) < 0.01
    assert tilt(sim) < 0.03  # 0.018 rad: the torso pitches with the servos' sag
    assert np.abs(sim.data.qpos[sim.q_adr] - q0).max() < 0.03
    assert np.abs(sim.data.qvel).max() < 1e-3
    for side in "lr":
        assert sim.sole_touches(side) == {"floor"}
        assert abs(sim.sole_position(side)[1]) == pytest.approx(0.16, abs=2e-3)


def test_foreign_contacts_report_a_fall() -> None:
    sim = Simulation(SimConfig(noise=False))
    sim.data.qpos[3:7] = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0]  # lying on its side
    sim.data.qpos[2] = 0.15
    mujoco.mj_forward(sim.model, sim.data)
    assert sim.foreign_contacts() != []
    assert all("floor" in pair for pair in sim.foreign_contacts())


# ---------------------------------------------------------------------------- servos
def lifted(joint: str) -> tuple[Simulation, int]:
    """The robot 1.5 m up in the air (free fall: no contact, no gravity torques at the
    joints), at 1 ms control steps; returns it and the joint's index among the leg joints."""
    sim = Simulation(SimConfig(noise=False, substeps=1))
    sim.data.qpos[2] += 1.5
    mujoco.mj_forward(sim.model, sim.data)
    return sim, LEG_JOINT_NAMES.index(joint)


def track(sim: Simulation, i: int, command, seconds: float = 0.2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t, v, u_log = [], [], []
    u = np.zeros(12)
    for k in range(round(seconds / sim.dt)):
        u[i] = command(k * sim.dt)
        sim.step(u)
        assert sim.data.ncon == 0, "still in the air"
        t.append(sim.time)
        v.append(sim.data.qvel[sim.v_adr[i]])
        u_log.append(u[i])
    return np.array(t), np.array(v), np.array(u_log)


@pytest.mark.parametrize("joint", ["l_knee", "l_hip_pitch", "r_hip_roll", "r_hip_yaw"])
def test_velocity_servo_tracks_a_step(joint: str) -> None:
    sim, i = lifted(joint)
    q0 = sim.data.qpos[sim.q_adr[i]]
    t, v, _ = track(sim, i, lambda _t: 0.5)
    rise = t[np.argmax(v >= 0.9 * 0.5)]
    assert rise <= 0.006, f"90 % rise time {rise * 1000:.0f} ms"
    late = v[t >= 0.02]
    assert np.abs(late - 0.5).max() < 0.02 * 0.5, "within 2 % after 20 ms"
    assert np.abs(v - 0.5).max() < 0.8 * 0.5, "no large overshoot"
    # Integral action: the angle follows the integrated command with a small lag.
    travelled = sim.data.qpos[sim.q_adr[i]] - q0
    assert travelled == pytest.approx(0.5 * 0.2, abs=0.005)


@pytest.mark.parametrize("joint", ["l_ankle_pitch", "r_ankle_roll"])
def test_velocity_servo_tracks_a_ramp_on_the_free_ankle(joint: str) -> None:
    sim, i = lifted(joint)
    t, v, u = track(sim, i, lambda s: 0.5 * min(s / 0.05, 1.0))
    assert np.abs(v - u).max() < 0.02
    assert np.abs(v[t >= 0.07] - 0.5).max() < 0.01 * 0.5


@pytest.mark.xfail(
    strict=True,
    reason="known: a velocity step above torque limit / kv (0.25 rad/s) on the free ankle saturates the "
    "servo and makes it chatter at 500 Hz (implicit damping is lost while the torque clamps); "
    "see assets/README.md",
)
def test_velocity_servo_tracks_a_step_on_the_free_ankle() -> None:
    sim, i = lifted("l_ankle_pitch")
    t, v, _ = track(sim, i, lambda _t: 0.5)
    assert np.abs(v[t >= 0.02] - 0.5).max() < 0.05 * 0.5


# ---------------------------------------------------------------------------- determinism
def run(seed: int, steps: int = 200) -> tuple[str, list[np.ndarray]]:
    """A fixed open-loop command sequence (a slow squat and sway); returns the state digest
    and the whole sensor stream."""
    sim = Simulation(SimConfig(seed=seed))
    stream = []
    pitch, knee, ankle = (LEG_JOINT_NAMES.index(f"{s}_{n}") for s in "l" for n in ("hip_pitch", "knee", "ankle_pitch"))
    for k in range(steps):
        w = 0.2 * np.sin(2 * np.pi * 1.0 * k * sim.dt)
        u = np.zeros(12)
        for off in (0, 6):
            u[pitch + off], u[knee + off], u[ankle + off] = -w, 2 * w, -w
        sim.step(u)
        r = sim.sensors()
        stream.append(np.concatenate([[r.t], r.q, r.cells_left, r.cells_right, r.imu_quat, r.imu_gyro]))
    return sim.state_sha256(), stream


def test_same_seed_same_run_other_seed_other_sensors() -> None:
    h1, s1 = run(seed=5)
    h2, s2 = run(seed=5)
    h3, s3 = run(seed=6)
    assert h1 == h2
    np.testing.assert_array_equal(np.array(s1), np.array(s2))
    assert not np.array_equal(np.array(s1), np.array(s3)), "another seed, another sensor noise"
    # Open loop, the noise does not reach the physics: same state, different readings.
    assert h3 == h1
    np.testing.assert_array_equal(np.array(s1)[:, :21], np.array(s3)[:, :21])  # time and encoders


def test_reset_restarts_the_same_run() -> None:
    sim = Simulation(SimConfig(seed=9))
    start = sim.state_sha256()
    u = np.full(12, 0.01)
    for _ in range(20):
        sim.step(u)
    first, reading = sim.state_sha256(), sim.sensors()
    assert first != start
    sim.reset()
    assert sim.state_sha256() == start and sim.time == 0.0
    for _ in range(20):
        sim.step(u)
    assert sim.state_sha256() == first
    np.testing.assert_array_equal(sim.sensors().cells_left, reading.cells_left)


# ---------------------------------------------------------------------------- terrain and contact
def test_terrains() -> None:
    flat = Simulation(SimConfig(terrain="flat"))
    course = Simulation(SimConfig(terrain="scenario1"))
    assert flat.blocks == ()
    assert course.blocks == TERRAINS["scenario1"]
    assert course.model.ngeom == flat.model.ngeom + len(course.blocks) == flat.model.ngeom + 2
    for b in course.blocks:
        g = course.model.geom(b.name)
        np.testing.assert_allclose(g.size, b.half)
        np.testing.assert_allclose(g.pos, [b.x, b.y, b.half[2]])
        assert g.bodyid[0] == 0 and g.id in course.world_geoms
    for _ in range(20):
        course.step(ZERO)
    assert course.sole_touches("l") == course.sole_touches("r") == {"floor"}
    assert course.foreign_contacts() == []
    with pytest.raises(ValueError, match="unknown terrain 'moon'") as err:
        Simulation(SimConfig(terrain="moon"))
    for name in TERRAINS:
        assert repr(name) in str(err.value)


def test_sole_contact_parameters_in_effect() -> None:
    """The solref MuJoCo uses between sole and floor is what ``robot_info`` reports: the
    average of the sole's 0.004 and the floor's default 0.02."""
    sim = Simulation(SimConfig(noise=False))
    sim.step(ZERO)
    info = robot_info()
    assert info["contact"]["sole_solref"] == pytest.approx([0.004, 1.0])
    assert sim.data.ncon >= 8
    for i in range(sim.data.ncon):
        c = sim.data.contact[i]
        np.testing.assert_allclose(c.solref, info["contact"]["sole_floor_solref"], rtol=1e-12)
    assert info["contact"]["sole_floor_solref"][0] == pytest.approx(0.012)
