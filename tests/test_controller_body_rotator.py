"""Body rotator, eq. (39a-d), and the angular-momentum integrator of section IV-D, against
the 3-D ZMP of eq. (2) (ERRATA.md: ``r_y = z_y + L_dot_Gx/(mg)``, ``r_x = z_x - L_dot_Gy/(mg)``)
and the weights as printed."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from controller.body_rotator import AngularMomentumIntegrator, rotator_rate, task_weights
from controller.config import BodyRotator, G
from controller.deviations import Deviations

MASS = 65.0
xy = arrays(np.float64, 2, elements=st.floats(-0.5, 0.5))


@given(xy, xy)
def test_eq_39a_asks_for_the_momentum_rate_that_puts_the_zmp_of_eq_2_on_the_reference(
    r_ref: np.ndarray, zmp: np.ndarray
) -> None:
    l_dot = rotator_rate(MASS, r_ref, zmp)
    moved = zmp + np.array([-l_dot[1], l_dot[0]]) / (MASS * G)  # eq. (2) / (39a) with this L_dot
    assert np.allclose(moved, r_ref, atol=1e-12)


def test_eq_39a_signs_a_roll_rate_for_a_sideways_error_and_a_pitch_rate_for_a_fore_aft_one() -> None:
    mg = MASS * G
    assert np.allclose(rotator_rate(MASS, np.array([0.0, 0.01]), np.zeros(2)), [0.01 * mg, 0.0])
    assert np.allclose(rotator_rate(MASS, np.array([0.01, 0.0]), np.zeros(2)), [0.0, -0.01 * mg])


ROT = BodyRotator()  # the paper's w_L 400, w_B 100, w_S1 30, w_S2 100, eps 0.001, L_H 0.30, L_W 0.24


def _weights(dev: Deviations, single: bool, err: tuple[float, float], rot: BodyRotator = ROT, **kw) -> np.ndarray:
    return task_weights(rot, dev, single, np.array(err), np.zeros(8), **kw)


def test_eq_39b_weights_the_roll_momentum_by_the_sideways_error_over_the_foot_width() -> None:
    paper = Deviations.none()
    w = _weights(paper, True, (0.0, 0.024))  # 2.4 cm sideways (y) = L_W / 10
    assert w[0] == pytest.approx(400 * 0.1**2) and w[1] == pytest.approx(0.001)
    w = _weights(paper, True, (0.06, 0.0))  # 6 cm fore-aft (x) = L_H / 5
    assert w[0] == pytest.approx(0.001) and w[1] == pytest.approx(400 * 0.2**2)
    assert np.allclose(w[2:5], 0.001) and np.allclose(w[5:8], 30.0)  # eps for the torso, w_S1


def test_eq_39d_in_double_support_and_a_disabled_rotator_always_39b() -> None:
    paper = Deviations.none()
    w = _weights(paper, False, (0.05, 0.05))
    assert np.allclose(w[0:2], 0.001) and np.allclose(w[2:5], 100.0) and np.allclose(w[5:8], 100.0)
    off = BodyRotator(enabled=False)
    w = _weights(paper, False, (0.0, 0.024), off)
    assert w[0] == pytest.approx(4.0) and np.allclose(w[2:5], 0.001) and np.allclose(w[5:8], 30.0)


def test_the_default_weights_are_the_documented_deviations() -> None:
    d = Deviations()
    w = _weights(d, True, (0.0, 0.24))  # 400 e^2/L_W^2 = 400, capped at w_l_cap
    assert w[0] == pytest.approx(d.w_l_cap) and np.allclose(w[2:5], d.torso_weight_single)
    assert np.allclose(w[5:8], d.w_s1)
    w = _weights(d, True, (0.0, 0.0), rotating=True)
    assert np.allclose(w[0:2], d.rotator_w_l_floor)  # (roll L_x, pitch L_y)
    assert w[3] == d.rotator_torso_pitch_weight and w[2] == w[4] == d.torso_weight_single
    w = _weights(d, True, (0.0, 0.0), rotating=True, yielding=True)
    assert np.allclose(w[5:7], d.rotator_swing_weight) and w[7] == d.w_s1  # x, y rows yield, z holds
    w = _weights(d, True, (0.0, 0.0), BodyRotator(enabled=False), rotating=False, yielding=False)
    assert np.allclose(w[5:8], d.w_s1)


def test_the_paper_integrator_is_the_plain_time_integral() -> None:
    integ = AngularMomentumIntegrator(Deviations.none())
    for _ in range(200):
        out = integ.update(np.array([3.0, -7.0]), 0.005)
    assert np.allclose(out, [3.0, -7.0])  # 1 s of the rate, no bound, no leak
    integ.reset()
    assert np.allclose(integ.update(np.zeros(2), 0.005), 0.0)


def test_the_default_integrator_bounds_the_rate_and_the_momentum_and_leaks() -> None:
    d = Deviations()
    integ = AngularMomentumIntegrator(d)
    out = integ.update(np.array([100.0, -1.0]), 0.005)
    assert np.allclose(out, np.array([d.rotator_ldot_max, -1.0]) * 0.005 * (1 - 0.005 / d.rotator_leak_tau))
    for _ in range(400):
        out = integ.update(np.array([100.0, -100.0]), 0.005)
    assert np.allclose(out, [d.rotator_l_max, -d.rotator_l_max])
    for _ in range(100):  # 0.5 s without a rate: (1 - dt/tau)^n, about exp(-1)
        out = integ.update(np.zeros(2), 0.005)
    assert np.allclose(out, np.array([1.0, -1.0]) * d.rotator_l_max * (1 - 0.005 / d.rotator_leak_tau) ** 100)


def test_the_free_torso_pitch_is_held_again_once_the_torso_tilts_past_its_bound() -> None:
    """``Deviations.rotator_pitch_free_tilt``: W_A,4 is the free pitch weight below the
    bound, the torso's weight a band beyond it, linear between (no jump)."""
    d = Deviations()
    lo, band, held = d.rotator_pitch_free_tilt, d.rotator_pitch_free_band, d.torso_weight_single
    free = d.rotator_torso_pitch_weight
    assert _weights(d, True, (0.0, 0.0), rotating=True, tilt=lo - 0.01)[3] == free
    mid = _weights(d, True, (0.0, 0.0), rotating=True, tilt=lo + 0.5 * band)[3]
    assert mid == pytest.approx(free + 0.5 * (held - free))
    assert _weights(d, True, (0.0, 0.0), rotating=True, tilt=lo + 2 * band)[3] == pytest.approx(held)
    off = d.__class__(**{**d.__dict__, "rotator_pitch_free_tilt": None})
    assert _weights(off, True, (0.0, 0.0), rotating=True, tilt=1.0)[3] == free
