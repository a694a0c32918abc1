"""The torso's lean over the support sole (``Deviations.torso_lean``): a roll of R_B_ref of
(17b) toward the sole the COM is moving onto."""

from __future__ import annotations

import math

import numpy as np


def lean_rotation(com_xy: np.ndarray, sole_l: np.ndarray, sole_r: np.ndarray, lean: float) -> np.ndarray:
    """The rotation [world frame] that tips the torso's top by ``lean * s`` [rad] toward the
    left sole, ``s`` the COM's place between the soles (-1 over the right sole's centre, 0
    midway, +1 over the left's; clipped to [-1, 1]), about the horizontal axis across the
    line between the soles: R_B_ref of (17b) becomes this times the heading's Rz."""
    d = sole_l[:2] - sole_r[:2]
    n2 = float(d @ d)
    if n2 <= 0.0 or lean == 0.0:
        return np.eye(3)
    s = 2.0 * float((com_xy - 0.5 * (sole_l[:2] + sole_r[:2])) @ d) / n2
    angle = lean * min(1.0, max(-1.0, s))
    ux, uy = float(d[0]) / math.sqrt(n2), float(d[1]) / math.sqrt(n2)
    ax, ay = -uy, ux  # z x u: a positive rotation about it tips the top toward u
    c, si = math.cos(angle), math.sin(angle)
    k = np.array([[0.0, 0.0, ay], [0.0, 0.0, -ax], [-ay, ax, 0.0]])  # skew of (ax, ay, 0)
    return np.eye(3) + si * k + (1.0 - c) * (k @ k)
