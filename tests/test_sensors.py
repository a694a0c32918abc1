"""The simulated sensors against MuJoCo's ground truth: load cells, their ZMP, the IMU.

The reference centre of pressure is computed here from MuJoCo's contact list directly (one
force per contact point), not through ``Simulation.sole_wrench``, so the rigid-plate statics of
``load_cells`` and the cell sites of the model are checked against an independent sum. The
exact comparisons run with one physics step per control period (``substeps=1``), where a
reading and the contact list describe the same instant whether or not the cells average over
the control period; with the default five substeps the robot stands still enough for
sub-millimetre agreement.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from app.session.metrics import convex_hull, signed_margin
from app.sim.simulation import SimConfig, Simulation

WEIGHT = 65.0 * 9.81
ZERO = np.zeros(12)


def sole_contacts(sim: Simulation, side: str) -> tuple[np.ndarray, np.ndarray]:
    """Contact points (n x 3) of one sole and the world forces (n x 3) on the sole there."""
    m, d, gid = sim.model, sim.data, sim.sole_geom[side]
    pts, forces, buf = [], [], np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if gid not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(m, d, i, buf)
        f = c.frame.reshape(3, 3).T @ buf[:3]
        pts.append(c.pos.copy())
        forces.append(-f if c.geom1 == gid else f)
    return np.array(pts).reshape(-1, 3), np.array(forces).reshape(-1, 3)


def contact_cop(sim: Simulation, sides: str = "lr") -> tuple[np.ndarray, float]:
    """COP (x, y) of the soles' contacts and their total normal force [N], from the contact list."""
    num, den = np.zeros(3), 0.0
    for side in sides:
        n = sim.data.site_xmat[sim.sole_site[side]].reshape(3, 3)[:, 2]
        pts, forces = sole_contacts(sim, side)
        fn = forces @ n
        num += fn @ pts
        den += float(fn.sum())
    return num[:2] / den, den


def cell_zmp(sim: Simulation, sides: str = "lr", noisy: bool = True) -> tuple[np.ndarray, float]:
    """ZMP (x, y) from the load-cell readings and the cell sites, and the cells' total [N]."""
    num, den = np.zeros(3), 0.0
    for side in sides:
        cells = sim.load_cells(side, noisy=noisy)
        num += cells @ sim.data.site_xpos[sim.cell_site[side]]
        den += float(cells.sum())
    return num[:2] / den, den


def settled(cfg: SimConfig, seconds: float = 1.0) -> Simulation:
    sim = Simulation(cfg)
    for _ in range(round(seconds / sim.dt)):
        sim.step(ZERO)
    return sim


# ---------------------------------------------------------------------------- standing
def test_standing_cell_zmp_is_the_contact_cop() -> None:
    sim = settled(SimConfig(seed=0))
    corners = np.vstack([sim.data.site_xpos[sim.cell_site[s]][:, :2] for s in "lr"])
    hull = convex_hull(corners)
    exact_err, noisy_err, totals, predicted = [], [], [], []
    for _ in range(200):
        sim.step(ZERO)
        cop, fn = contact_cop(sim)
        zmp_exact, total_exact = cell_zmp(sim, noisy=False)
        zmp, total = cell_zmp(sim)
        exact_err.append(zmp_exact - cop)
        noisy_err.append(zmp - cop)
        totals.append(total)
        assert total_exact == pytest.approx(fn, rel=1e-3)
        assert signed_margin(cop, hull) > 0.05, "the standing COP is well inside the support polygon"
        assert signed_margin(zmp, hull) > 0.03
        # Noise of a weighted mean of 8 cells, sigma 5 N each.
        sigma = sim.cfg.cell_noise * sim.cfg.cell_full_scale
        predicted.append(sigma * np.sqrt(((corners - cop) ** 2).sum(axis=0)) / fn)
    exact_err, noisy_err, totals = np.array(exact_err), np.array(noisy_err), np.array(totals)
    # Noise-free cells: the plate statics reproduce the contact COP (the robot stands still, so
    # a period's mean and the last instant agree to well under a millimetre).
    assert np.abs(exact_err).max() < 1e-4
    # Noisy cells: a few millimetres per sample, unbiased, with the spread the noise predicts.
    assert np.abs(noisy_err).max() < 0.02
    assert np.linalg.norm(noisy_err.mean(axis=0)) < 0.0015
    rms = np.sqrt((noisy_err**2).mean(axis=0))
    assert np.all(rms < 0.008)
    np.testing.assert_allclose(rms, np.mean(predicted, axis=0), rtol=0.25)
    # The cells weigh the robot.
    assert abs(totals.mean() - WEIGHT) < 3.0
    assert np.abs(totals - WEIGHT).max() < 5 * np.sqrt(8) * 5.0
    assert 0.6 * np.sqrt(8) * 5.0 < totals.std() < 1.4 * np.sqrt(8) * 5.0


def test_standing_true_zmp_and_cells_weigh_the_robot_without_noise() -> None:
    sim = settled(SimConfig(noise=False, substeps=1))
    cop, _ = contact_cop(sim)
    np.testing.assert_allclose(sim.true_zmp(), cop, atol=1e-5)
    zmp, total = cell_zmp(sim)
    assert total == pytest.approx(WEIGHT, rel=1e-4)
    np.testing.assert_allclose(zmp, cop, atol=1e-5)
    for side in "lr":
        fz, _, _ = sim.sole_wrench(side)
        assert sim.load_cells(side).sum() == pytest.approx(fz, rel=1e-12)
        assert 0.4 * WEIGHT < fz < 0.6 * WEIGHT, "double support shares the weight"
        assert sim.sole_touches(side) == {"floor"}


def test_cells_on_a_block_edge_follow_the_rigid_plate() -> None:
    """Both soles straddle the 4 cm top of scenario1's high block: the contacts are at the
    block's edges, inside the soles, and the cells still report the contacts' force and COP."""
    sim = Simulation(SimConfig(terrain="scenario1", noise=False, substeps=1))
    block = next(b for b in sim.blocks if b.name == "block_high")
    x0, x1, top = block.x - block.half[0], block.x + block.half[0], 2 * block.half[2]
    sim.data.qpos[0] += 0.235  # sole centres at x = 0.235, above the block [0.21, 0.25]
    sim.data.qpos[2] += top
    mujoco.mj_forward(sim.model, sim.data)
    half_len = sim.sole_half[0]
    cops = []
    for k in range(500):  # 0.5 s
        sim.step(ZERO)
        if k < 100:
            continue
        assert sim.foreign_contacts() == []
        for side in "lr":
            assert sim.sole_touches(side) == {"block_high"}
            pts, _ = sole_contacts(sim, side)
            centre = sim.sole_position(side)
            # Contacts on the block's edges, not at the sole's corners.
            assert np.all((np.abs(pts[:, 0] - x0) < 2e-3) | (np.abs(pts[:, 0] - x1) < 2e-3))
            assert np.all(np.abs(pts[:, 0] - centre[0]) < half_len - 0.05)
            cop, fn = contact_cop(sim, side)
            zmp, total = cell_zmp(sim, side)
            assert fn > 100.0
            assert total == pytest.approx(fn, rel=1e-9)
            assert total == pytest.approx(sim.sole_wrench(side)[0], rel=1e-12)
            # Equal up to the friction forces' moment about the sole plane (contact depth times
            # friction over normal force): 0.1 mm when the robot rocks onto one corner.
            np.testing.assert_allclose(zmp, cop, atol=3e-4)
            assert x0 - 1e-4 <= cop[0] <= x1 + 1e-4
            cops.append(cop[0] - centre[0])
    cops = np.array(cops)
    assert np.ptp(cops) > 0.005, "the robot rocks on the edge: the COP moves across the strip"
    assert np.abs(cops).max() > 0.005, "the COP is off the sole centre, and the cells see it"


# ---------------------------------------------------------------------------- noise models
def test_load_cell_noise_level_and_clipping() -> None:
    sim = settled(SimConfig(seed=1), seconds=0.5)
    exact = {s: sim.load_cells(s, noisy=False) for s in "lr"}
    noise = np.array([np.concatenate([sim.load_cells(s) - exact[s] for s in "lr"]) for _ in range(3000)])
    sigma = sim.cfg.cell_noise * sim.cfg.cell_full_scale
    assert sigma == 5.0
    np.testing.assert_allclose(noise.std(axis=0), sigma, rtol=0.08)
    assert np.abs(noise.mean(axis=0)).max() < 0.5
    corr = np.corrcoef(noise.T) - np.eye(8)
    assert np.abs(corr).max() < 0.1, "cells are independent"

    clipped = settled(SimConfig(seed=1, cell_full_scale=50.0), seconds=0.2)
    cells = np.concatenate([clipped.load_cells(s) for s in "lr"])
    assert cells.max() <= 50.0 and np.sum(cells == 50.0) >= 4

    quiet = settled(SimConfig(noise=False), seconds=0.2)
    for s in "lr":
        np.testing.assert_array_equal(quiet.load_cells(s), quiet.load_cells(s, noisy=False))


def test_imu_and_encoders() -> None:
    sim = settled(SimConfig(seed=2), seconds=0.2)
    d = sim.data
    true_quat = d.sensordata[sim._quat_adr : sim._quat_adr + 4].copy()
    true_gyro = d.sensordata[sim._gyro_adr : sim._gyro_adr + 3].copy()
    np.testing.assert_allclose(true_quat, d.xquat[1], atol=1e-3)  # the torso's own attitude
    gyro_err, att_err = [], []
    for _ in range(6000):
        r = sim.sensors()
        np.testing.assert_array_equal(r.q, d.qpos[sim.q_adr])
        assert r.t == sim.time
        assert abs(np.linalg.norm(r.imu_quat) - 1.0) < 1e-12
        gyro_err.append(r.imu_gyro - true_gyro)
        # Rotation from the true to the reported attitude, as a small rotation vector.
        w, x, y, z = true_quat
        conj = np.array([w, -x, -y, -z])
        rel = _quat_mul(conj, r.imu_quat)
        att_err.append(2.0 * rel[1:] * np.sign(rel[0]))
    gyro_err, att_err = np.array(gyro_err), np.array(att_err)
    np.testing.assert_allclose(gyro_err.std(axis=0), sim.cfg.gyro_noise, rtol=0.08)
    lag1 = [np.corrcoef(gyro_err[:-1, i], gyro_err[1:, i])[0, 1] for i in range(3)]
    assert np.abs(lag1).max() < 0.1, "gyro noise is white"
    # Attitude error: a slow wander (30 correlation times here) of about 2 mrad per axis.
    assert np.all(att_err.std(axis=0) > 0.4 * sim.cfg.attitude_noise)
    assert np.all(att_err.std(axis=0) < 2.0 * sim.cfg.attitude_noise)
    assert np.abs(att_err).max() < 6 * sim.cfg.attitude_noise
    lag1 = [np.corrcoef(att_err[:-1, i], att_err[1:, i])[0, 1] for i in range(3)]
    assert min(lag1) > 0.98, "the attitude error wanders slowly"

    quiet = settled(SimConfig(noise=False), seconds=0.2)
    r = quiet.sensors()
    np.testing.assert_array_equal(r.imu_quat, quiet.data.sensordata[quiet._quat_adr : quiet._quat_adr + 4])
    np.testing.assert_array_equal(r.imu_gyro, quiet.data.sensordata[quiet._gyro_adr : quiet._gyro_adr + 3])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    res = np.zeros(4)
    mujoco.mju_mulQuat(res, a, b)
    return res
