"""Prioritized differential IK, eq. (19)-(23), with the Chan-Dubey weights W_B.

Solves  min ||J_2 u - v_d2||^2_{W_A} + ||u||^2_{W_B}  s.t.  J_1 u = v_d1  (20) by (21)-(22):

    u = W_B^-1/2 [ J_1W^+ v_d1 + J~_2W^# (v_d2 - J_2W J_1W^+ v_d1) ]

(with ERRATA.md's reading of the J_2W term).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from controller.linalg import solve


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
    return ChanDubey(q_min, q_max, outside, cap).weights(q, qdot)


class ChanDubey:
    """:func:`chan_dubey_weights` with its thresholds' midpoints and squared ranges computed
    once: the controller asks every step, joint by joint in plain floats (twelve of them cost
    less than the dozen numpy calls of the vector form, with the same values)."""

    def __init__(self, q_min: np.ndarray, q_max: np.ndarray, outside: float = 1.0, cap: float = np.inf) -> None:
        lo, hi = np.asarray(q_min, dtype=float).tolist(), np.asarray(q_max, dtype=float).tolist()
        self._joints = [(a, b, 0.5 * (a + b), (b - a) * (b - a)) for a, b in zip(lo, hi, strict=True)]
        self.outside, self.cap = float(outside), float(cap)

    def weights(self, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """Diagonal of W_B at joint angles ``q`` [rad] moving at ``qdot`` [rad/s]."""
        outside, cap, w = self.outside, self.cap, []
        for (lo, hi, mid, range2), qi, vi in zip(self._joints, q.tolist(), qdot.tolist(), strict=True):
            if (qi - mid) * vi > 0.0:  # moving away from the midpoint
                wi = range2 / (4.0 * (hi - qi) * (qi - lo)) if lo < qi < hi else outside
                w.append(cap if cap < wi else wi)  # min(wi, cap)
            else:
                w.append(1.0 if cap >= 1.0 else cap)
        return np.array(w)

    def inv_sqrt_weights(self, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """``W_B^-1/2``, ``1 / np.sqrt(self.weights(q, qdot))`` in the same loop (IEEE square
        root and division are correctly rounded: ``math.sqrt`` gives numpy's floats)."""
        outside, cap, s = self.outside, self.cap, []
        inside = 1.0 / math.sqrt(1.0 if cap >= 1.0 else cap)
        for (lo, hi, mid, range2), qi, vi in zip(self._joints, q.tolist(), qdot.tolist(), strict=True):
            if (qi - mid) * vi > 0.0:  # moving away from the midpoint
                wi = range2 / (4.0 * (hi - qi) * (qi - lo)) if lo < qi < hi else outside
                s.append(1.0 / math.sqrt(cap if cap < wi else wi))
            else:
                s.append(inside)
        return np.array(s)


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
