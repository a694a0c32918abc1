"""COM shifter, eq. (37)-(38): desired COM acceleration from the reference ZMP."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from controller.config import ComShifter
from controller.rotations import sat_scalar


def com_shifter_acceleration(
    cfg: ComShifter, r_ref: np.ndarray, p: np.ndarray, v: np.ndarray, k_d: float | None = None
) -> np.ndarray:
    """Eq. (37): ``a_Gd* = sat(a_lim, k_p (r_ref* - p_G*) - k_d v_G*)`` for * in x, y [m/s^2].

    ``k_d`` [1/s]: None takes eq. (38) (``cfg.k_d``); Fig. 6 compares other values.
    """
    return np.array(com_shifter_xy(cfg, r_ref, p, v, cfg.k_d if k_d is None else k_d))


def com_shifter_xy(
    cfg: ComShifter, r_ref: Sequence[float], p: Sequence[float], v: Sequence[float], k_d: float
) -> tuple[float, float]:
    """:func:`com_shifter_acceleration` on plain floats, with the damping gain ``k_d`` [1/s] given."""
    kp, lim = cfg.k_p, cfg.a_lim
    return (
        sat_scalar(lim, kp * (r_ref[0] - p[0]) - k_d * v[0]),
        sat_scalar(lim, kp * (r_ref[1] - p[1]) - k_d * v[1]),
    )


def ct_zmp(p: np.ndarray, a: np.ndarray, omega: float) -> np.ndarray:
    """CT-ZMP of eq. (26): ``p - a / omega^2``, the ZMP of the cart-table model [m]."""
    return p[:2] - a / (omega * omega)


def simulate_cart_table(
    cfg: ComShifter, k_d: float, r_ref: float, t_end: float, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cart-table model (24) with u2 = 0 under (25a), as in Fig. 6.

    Starts at rest at 0 and steps the reference to ``r_ref`` at t = 0; integrates exactly
    over each control period (constant acceleration) the controller's own
    :func:`com_shifter_acceleration` along x. Returns time, CT-ZMP and COM.
    """
    n = round(t_end / dt) + 1
    t = np.arange(n) * dt
    r_hat, p_out = np.empty(n), np.empty(n)
    p = v = 0.0
    w2 = cfg.omega**2
    ref = np.array([r_ref, 0.0])
    for i in range(n):
        a = float(com_shifter_acceleration(cfg, ref, np.array([p, 0.0]), np.array([v, 0.0]), k_d)[0])
        r_hat[i], p_out[i] = p - a / w2, p
        p, v = p + v * dt + 0.5 * a * dt * dt, v + a * dt
    return t, r_hat, p_out
