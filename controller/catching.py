"""The catching step of a pushed robot (``Deviations.catch_lift``, ``catch_swing``,
``catch_stance``): where the estimated capture point lies against the soles' support
polygon, and the stance after the step's touchdown."""

from __future__ import annotations

import math

import numpy as np

from controller.rotations import log_rotation_xyz, rot_z, sat_xyz


def sole_corners(center: list[float], yaw: float, length: float, width: float) -> list[tuple[float, float]]:
    """The four corners (x, y) [m] of a sole of ``length`` x ``width`` [m] centred at ``center``
    and turned by ``yaw`` [rad]."""
    c, s, hl, hw = math.cos(yaw), math.sin(yaw), 0.5 * length, 0.5 * width
    x, y = center[0], center[1]
    return [(x + c * a - s * b, y + s * a + c * b) for a, b in ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw))]


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def convex_hull(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The convex hull of ``points``, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(set(points))
    if len(pts) < 3:
        return pts
    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and _cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and _cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def outside_by(point: tuple[float, float], hull: list[tuple[float, float]]) -> float:
    """How far [m] ``point`` lies outside the counter-clockwise convex ``hull`` along the
    outward normal of its worst edge (< 0: inside, by the distance to the nearest edge)."""
    worst = -math.inf
    for (ax, ay), (bx, by) in zip(hull, hull[1:] + hull[:1], strict=True):
        ex, ey = bx - ax, by - ay
        n = math.hypot(ex, ey)
        if n > 0.0:
            worst = max(worst, ((point[0] - ax) * ey - (point[1] - ay) * ex) / n)
    return worst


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
    xi = (com[0] + com_velocity[0] / omega, com[1] + com_velocity[1] / omega)
    corners = sole_corners(soles["l"], yaws["l"], length, width) + sole_corners(soles["r"], yaws["r"], length, width)
    return outside_by(xi, convex_hull(corners))


def level_rate(sole_r: np.ndarray, yaw: float, gain: float, limit: float) -> tuple[float, float, float]:
    """The angular velocity [rad/s] of (17d) that levels a sole of attitude ``sole_r``:
    ``sat(limit, gain log(Rz(yaw) R^T))`` with ``yaw`` [rad] its own heading, so that only
    its roll and pitch are corrected (``Deviations.catch_stance``)."""
    ox, oy, oz = log_rotation_xyz(rot_z(yaw).dot(sole_r.T))
    return sat_xyz(limit, gain * ox, gain * oy, gain * oz)
