"""Prioritized differential IK, eq. (19)-(23), with the Chan-Dubey weights W_B.

Solves  min ||J_2 u - v_d2||^2_{W_A} + ||u||^2_{W_B}  s.t.  J_1 u = v_d1  (20) by (21)-(22):

    u = W_B^-1/2 [ J_1W^+ v_d1 + J~_2W^# (v_d2 - J_2W J_1W^+ v_d1) ]

(with ERRATA.md's reading of the J_2W term).
"""

from __future__ import annotations

from functools import cache

import numpy as np

from controller.linalg import solve
from controller.rotations import min2


def chan_dubey_weights(
    q: np.ndarray,
    qdot: np.ndarray,
    q_min: np.ndarray,
    q_max: np.ndarray,
    outside: float = 1.0,
    cap: float = np.inf,
) -> np.ndarray:
    """Diagonal of W_B, eq. (23).

    Inside the thresholds and moving away from their midpoint:
    ``(q_max - q_min)^2 / (4 (q_max - q)(q - q_min))`` (1 at the midpoint, growing without
    bound toward a threshold); 1 when moving toward the midpoint. Beyond a threshold the
    paper gives 1; ``outside`` replaces that for a joint moving further out. ``cap`` bounds
    the weight.
    """
    w = []
    for qi, vi, lo, hi in zip(q.tolist(), qdot.tolist(), q_min.tolist(), q_max.tolist(), strict=True):
        if (qi - 0.5 * (lo + hi)) * vi > 0.0:  # moving away from the midpoint
            if lo < qi < hi:
                rng = hi - lo
                wi = rng * rng / (4.0 * (hi - qi) * (qi - lo))
            else:
                wi = outside
        else:
            wi = 1.0
        w.append(min2(wi, cap))
    return np.array(w, dtype=float)


@cache
def _identity(n: int) -> np.ndarray:
    """``I_n``, built once per size (read only: it is shared)."""
    eye = np.eye(n)
    eye.flags.writeable = False
    return eye


@cache
def _scaled_identity(n: int, k: float) -> np.ndarray:
    """``k I_n``, built once per size and factor (read only: it is shared)."""
    m = k * np.eye(n)
    m.flags.writeable = False
    return m


def pdik(
    j1: np.ndarray,
    v1: np.ndarray,
    j2: np.ndarray,
    v2: np.ndarray,
    w_a: np.ndarray,
    w_b: np.ndarray,
    damping: float = 0.0,
) -> np.ndarray:
    """Joint velocity command u_d of eq. (21)-(22).

    ``j1`` (m1 x n), ``v1`` high priority (exact when feasible); ``j2`` (m2 x n), ``v2``
    low priority weighted by the diagonal ``w_a``; ``w_b`` the diagonal of W_B.
    ``damping`` regularises ``J_1W J_1W^T`` (0 is (22c) exactly).
    """
    s = 1.0 / np.sqrt(w_b)  # W_B^-1/2
    return pdik_weighted(j1 * s, v1, j2 * s, v2, w_a, s, damping)  # (22a), (22b)


def pdik_weighted(
    j1w: np.ndarray,
    v1: np.ndarray,
    j2w: np.ndarray,
    v2: np.ndarray,
    w_a: np.ndarray,
    s: np.ndarray,
    damping: float = 0.0,
) -> np.ndarray:
    """:func:`pdik` from ``J_1W = J_1 W_B^-1/2`` and ``J_2W`` (22a-b), ``s`` the diagonal of
    ``W_B^-1/2``: the controller weights all its task rows in one product."""
    # ``a.dot(b)``: the values of ``a @ b`` (the same BLAS call) at less per-call cost.
    a = j1w.dot(j1w.T)
    if damping:
        a = a + _scaled_identity(a.shape[0], damping)
    j1w_pinv = solve(a, j1w).T  # (22c): J^T (J J^T)^-1
    x1 = j1w_pinv.dot(v1)
    jt = j2w - j2w.dot(j1w_pinv).dot(j1w)  # (22d): J_2W (I - J_1W^+ J_1W)
    jtw = jt.T * w_a  # J~^T W_A
    x2 = solve(jtw.dot(jt) + _identity(j1w.shape[1]), jtw.dot(v2 - j2w.dot(x1)))  # (22e)
    return s * (x1 + x2)
