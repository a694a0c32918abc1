"""COM shifter, eq. (37)-(38), and the CT-ZMP (26): the controller's own functions against
the paper's Fig. 6 and closed forms (ERRATA.md's table for the cart-table model)."""

from __future__ import annotations

import numpy as np
import pytest

from controller.com_shifter import com_shifter_acceleration, ct_zmp, simulate_cart_table
from controller.config import ComShifter, G

CFG = ComShifter()  # the paper's a_lim 0.8, k_p 40, H_G 0.765
DT = 0.005


def _fig6(k_d: float, target: float = 0.21, t_end: float = 3.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cart-table model (24), u2 = 0, integrated exactly over each 5 ms period under the
    acceleration that ``com_shifter_acceleration`` (what the controller calls) commands
    along y; x starts on its reference and must stay there."""
    n = round(t_end / DT) + 1
    p, v = np.zeros(2), np.zeros(2)
    ref = np.array([0.0, target])
    t, r, com = np.arange(n) * DT, np.empty(n), np.empty(n)
    for i in range(n):
        a = com_shifter_acceleration(CFG, ref, p, v, k_d)
        assert a[0] == 0.0
        r[i], com[i] = ct_zmp(p, a, CFG.omega)[1], p[1]
        p, v = p + v * DT + 0.5 * a * DT * DT, v + a * DT
    return t, r, com


def _settle(t: np.ndarray, r: np.ndarray, target: float, tol: float) -> float:
    outside = np.nonzero(np.abs(r - target) > tol)[0]
    return float(t[outside[-1] + 1])


def test_fig6_the_controllers_com_shifter_with_eq_38_settles_fastest_without_overshoot() -> None:
    assert CFG.k_d == pytest.approx(40 / np.sqrt(G / 0.765) + np.sqrt(G / 0.765))  # (38)
    assert CFG.k_d == pytest.approx(14.75, abs=0.01)
    runs = {kd: _fig6(kd) for kd in (10.0, None, 20.0)}
    overshoot = {kd: float(np.max(r) - 0.21) for kd, (_, r, _) in runs.items()}
    settle = {kd: _settle(t, r, 0.21, 0.02 * 0.21) for kd, (t, r, _) in runs.items()}
    assert overshoot[10.0] == pytest.approx(0.074, abs=0.005)  # ERRATA.md table
    assert overshoot[None] <= 1e-4 and overshoot[20.0] <= 1e-4
    assert settle[None] == pytest.approx(0.77, abs=0.03)
    assert settle[10.0] == pytest.approx(1.55, abs=0.07) and settle[20.0] == pytest.approx(1.77, abs=0.05)
    t, r, com = runs[None]
    assert t[np.argmax(np.abs(r - 0.21) <= 0.12)] == pytest.approx(0.46, abs=0.02)  # r_lift reached
    assert np.min(r) == pytest.approx(-0.06, abs=0.01)  # non-minimum phase: first away (Fig. 8)
    assert np.all(np.diff(com) >= -1e-12) and com[-1] == pytest.approx(0.21, abs=1e-3)


def test_the_figure_helper_integrates_the_same_com_shifter() -> None:
    for kd in (10.0, CFG.k_d):
        _, r, p = simulate_cart_table(CFG, kd, 0.21, 2.0, DT)
        _, r2, p2 = _fig6(kd, t_end=2.0)
        assert np.allclose(r, r2, atol=1e-12) and np.allclose(p, p2, atol=1e-12)


def test_eq_37_is_a_pd_law_saturated_per_axis() -> None:
    zero = np.zeros(2)
    a = com_shifter_acceleration(CFG, np.array([0.01, -0.005]), zero, zero)
    assert np.allclose(a, [40 * 0.01, -40 * 0.005])  # k_p (r_ref - p_G), unsaturated
    a = com_shifter_acceleration(CFG, np.array([0.5, -0.3]), np.array([0.2, 0.1]), zero)
    assert np.allclose(a, [0.8, -0.8])  # each axis clipped to a_lim on its own (18), not the norm
    a = com_shifter_acceleration(CFG, zero, zero, np.array([0.02, -0.01]))
    assert np.allclose(a, [-CFG.k_d * 0.02, CFG.k_d * 0.01])  # damping -k_d v_G
    a = com_shifter_acceleration(CFG, np.array([0.1, 0.0]), np.array([0.09, 0.0]), np.array([0.01, 0.0]), 3.0)
    assert a[0] == pytest.approx(40 * 0.01 - 3.0 * 0.01)


def test_ct_zmp_is_the_cart_table_zmp() -> None:
    """(24)/(26): the ZMP of a cart at height H_G with acceleration a is p - H_G a / g."""
    p, a = np.array([0.1, -0.2, 0.765]), np.array([0.5, -0.3])
    assert np.allclose(ct_zmp(p, a, CFG.omega), p[:2] - 0.765 * a / G)
