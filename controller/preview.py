"""Kajita's preview control of the ZMP (Kajita et al. 2003; Kajita's book, section 4.4).

Cart-table model in discrete time T with the jerk as input and an integrator on the ZMP
error (the book's eq. 4.76-4.80): gains from the discrete algebraic Riccati equation with
weights Q (on the integrated error) and R (on the jerk). In step-by-step teleoperation the
future reference is unknown, so, as the paper does, the current reference ZMP enters the
tail of a FIFO of length N and the controller previews that buffer: a change of the
reference reaches the head, and so the error term, N T later.
"""

from __future__ import annotations

import numpy as np

from controller.config import G


def cart_table(z_c: float, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Discrete cart-table model: state [p, p_dot, p_ddot], jerk input, ZMP output."""
    a = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    b = np.array([dt**3 / 6.0, dt * dt / 2.0, dt])
    c = np.array([1.0, 0.0, -z_c / G])
    return a, b, c


def solve_dare(
    a: np.ndarray, b: np.ndarray, q: np.ndarray, r: float, tol: float = 1e-12, max_iter: int = 200
) -> np.ndarray:
    """Discrete algebraic Riccati equation ``P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q``
    for a single input, by the structure-preserving doubling algorithm (numpy only)."""
    bb = np.outer(b, b) / r
    ak, gk, hk = a.copy(), bb.copy(), q.copy()
    n = a.shape[0]
    for _ in range(max_iter):
        w = np.linalg.inv(np.eye(n) + gk @ hk)
        a_next = ak @ w @ ak
        g_next = gk + ak @ w @ gk @ ak.T
        h_next = hk + ak.T @ hk @ w @ ak
        if np.max(np.abs(h_next - hk)) <= tol * max(1.0, np.max(np.abs(h_next))):
            return h_next
        ak, gk, hk = a_next, g_next, h_next
    raise RuntimeError("the Riccati iteration did not converge: check Q > 0 and R > 0")


def preview_gains(
    z_c: float, dt: float, n: int, q: float = 1.0, r: float = 1e-6
) -> tuple[float, np.ndarray, np.ndarray]:
    """Integral gain G_I, state gain G_x (3) and preview gains G_p(1..N) of the book's (4.80)."""
    a, b, c = cart_table(z_c, dt)
    at = np.zeros((4, 4))  # augmented: [sum of ZMP error, x]
    at[0, 0] = 1.0
    at[0, 1:] = c @ a
    at[1:, 1:] = a
    bt = np.concatenate([[c @ b], b])
    qt = np.zeros((4, 4))
    qt[0, 0] = q
    p = solve_dare(at, bt, qt, r)
    s = r + bt @ p @ bt
    k = (bt @ p @ at) / s
    g_i, g_x = k[0], k[1:]
    ac = at - np.outer(bt, k)
    x = -ac.T @ p @ np.array([1.0, 0.0, 0.0, 0.0])
    g_p = np.empty(n)
    g_p[0] = -g_i
    for j in range(1, n):
        g_p[j] = (bt @ x) / s
        x = ac.T @ x
    return float(g_i), g_x, g_p


class PreviewController:
    """Kajita's preview controller as a COM generator fed by a FIFO of reference ZMPs.

    ``step(r_ref, p, v)`` pushes the current reference into the FIFO and returns the
    desired COM acceleration (x, y) of the internal cart-table model [m/s^2].
    """

    def __init__(self, z_c: float, dt: float, n: int, q: float = 1.0, r: float = 1e-6) -> None:
        self.dt, self.n = dt, n
        self.a, self.b, self.c = cart_table(z_c, dt)
        self.g_i, self.g_x, self.g_p = preview_gains(z_c, dt, n, q, r)
        self.reset(None)

    def reset(self, p: np.ndarray | None) -> None:
        self.x: np.ndarray | None = None if p is None else np.array([[p[0], 0.0, 0.0], [p[1], 0.0, 0.0]])
        self.err = np.zeros(2)
        self.fifo: np.ndarray | None = None
        self.head = 0

    def step(self, r_ref: np.ndarray, p: np.ndarray, v: np.ndarray) -> np.ndarray:
        if self.x is None:
            self.x = np.array([[p[0], v[0], 0.0], [p[1], v[1], 0.0]])
        if self.fifo is None:  # the past reference was the current one all along
            self.fifo = np.tile(np.asarray(r_ref, dtype=float)[:2], (self.n + 1, 1))
        self.fifo[self.head] = r_ref[:2]
        self.head = (self.head + 1) % (self.n + 1)
        idx = (self.head + np.arange(self.n + 1)) % (self.n + 1)  # oldest (current) first
        window = self.fifo[idx]
        current, future = window[0], window[1:]
        acc = np.empty(2)
        for axis in range(2):
            xs = self.x[axis]
            zmp = float(self.c @ xs)
            self.err[axis] += zmp - current[axis]
            jerk = -self.g_i * self.err[axis] - float(self.g_x @ xs) - float(self.g_p @ future[:, axis])
            self.x[axis] = self.a @ xs + self.b * jerk
            acc[axis] = self.x[axis][2]
        return acc
