"""The catching step of a pushed robot (``Deviations.catch_lift``, ``catch_swing``,
``catch_stance``): where the estimated capture point lies against the soles' support
polygon, and the stance after the step's touchdown."""

from __future__ import annotations

import numpy as np

from controller.rotations import log_rotation_xyz, rot_z, sat_xyz
from controller.support_polygon import convex_hull_xy, signed_margin_xy, sole_corners


def capture_outside(
    com: list[float],
    com_velocity: tuple[float, float],
    omega: float,
    soles: dict[str, list[float]],
    yaws: dict[str, float],
    length: float,
    width: float,
) -> float:
    """How far [m] the capture point ``p_G + v_G / omega`` (``com`` [m], ``com_velocity``
    [m/s], ``omega`` [1/s]) lies outside the support polygon of both soles (centres ``soles``,
    headings ``yaws``, each ``length`` x ``width`` [m]); < 0: inside."""
    xi_x, xi_y = com[0] + com_velocity[0] / omega, com[1] + com_velocity[1] / omega
    corners = sole_corners(soles["l"], yaws["l"], length, width) + sole_corners(soles["r"], yaws["r"], length, width)
    return -signed_margin_xy(xi_x, xi_y, convex_hull_xy(corners))


def level_rate(sole_r: np.ndarray, yaw: float, gain: float, limit: float) -> tuple[float, float, float]:
    """The angular velocity [rad/s] of (17d) that levels a sole of attitude ``sole_r``:
    ``sat(limit, gain log(Rz(yaw) R^T))`` with ``yaw`` [rad] its own heading, so that only
    its roll and pitch are corrected (``Deviations.catch_stance``)."""
    ox, oy, oz = log_rotation_xyz(rot_z(yaw).dot(sole_r.T))
    return sat_xyz(limit, gain * ox, gain * oy, gain * oz)
