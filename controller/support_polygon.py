"""The support polygon: the corners of a sole, the convex hull of the grounded soles, and
how far a point lies inside it (plain floats: numpy scalars cost more than the arithmetic).
The controller's catching rules and the app's measurements use the same functions."""

from __future__ import annotations

import math
from collections.abc import Sequence


def sole_corners(center: Sequence[float], yaw: float, length: float, width: float) -> list[tuple[float, float]]:
    """The four corners (x, y) [m] of a sole of ``length`` x ``width`` [m] centred at ``center``
    and turned by ``yaw`` [rad]."""
    c, s, hl, hw = math.cos(yaw), math.sin(yaw), 0.5 * length, 0.5 * width
    x, y = center[0], center[1]
    return [(x + c * a - s * b, y + s * a + c * b) for a, b in ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw))]


def convex_hull_xy(points: list) -> list:
    """The counter-clockwise convex hull of 2-D points (Andrew's monotone chain), each point
    a pair of plain floats, returned as given."""
    pts = sorted(points)
    if len(pts) <= 2:
        return pts
    return _half_hull(pts)[:-1] + _half_hull(pts[::-1])[:-1]


def _half_hull(seq: list) -> list:
    """One chain of the monotone chain, the cross product written out (a call per turn costs
    more than its arithmetic)."""
    h: list = []
    n = 0
    for p in seq:
        px, py = p
        while n >= 2:
            (ox, oy), (ax, ay) = h[n - 2], h[n - 1]
            if (ax - ox) * (py - oy) - (ay - oy) * (px - ox) > 0:
                break
            h.pop()
            n -= 1
        h.append(p)
        n += 1
    return h


def signed_margin_xy(px: float, py: float, corners: list) -> float:
    """Signed distance [m] from (``px``, ``py``) to the edges of the counter-clockwise convex
    polygon ``corners``, positive inside (the distance to the nearest edge line; outside,
    minus the largest violation); -inf for fewer than three corners."""
    if len(corners) < 3:
        return -math.inf
    d = math.inf
    ax, ay = corners[-1]  # each edge from the corner before (the last corner's closes the polygon)
    for bx, by in corners:
        ex, ey = bx - ax, by - ay
        e = (ex * (py - ay) - ey * (px - ax)) / math.hypot(ex, ey)
        d = e if e < d else d  # min(d, e), cheaper than the builtin
        ax, ay = bx, by
    return d
