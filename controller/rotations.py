"""Small pure functions: saturation (18), rotation logarithm (40), quaternions, filters."""

from __future__ import annotations

import math

import numpy as np

_IDENTITY = np.eye(3)


def sat(limit: float, x: np.ndarray) -> np.ndarray:
    """Saturation, eq. (18): ``limit * x / max(limit, ||x||)``; keeps the direction of ``x``."""
    n = math.sqrt(float(x.dot(x)))
    return x if n <= limit else x * (limit / n)


def sat_xyz(limit: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """:func:`sat` of a 3-vector as plain floats (the same values: a controller step saturates
    several 3-vectors, and numpy's per-call cost is many times this arithmetic)."""
    n = math.sqrt(x * x + y * y + z * z)
    if n <= limit:
        return x, y, z
    k = limit / n
    return x * k, y * k, z * k


def sat_tilt_first(limit: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """Eq. (18) for an angular velocity with its tilt (x, y) first: the tilt saturated at
    ``limit``, the yaw ``z`` clipped to what is left, ``sqrt(limit^2 - |tilt|^2)``
    (:func:`sat` keeps the direction instead, so a large yaw error shrinks the tilt
    correction with it; ``Deviations.swing_tilt_first``). The same as :func:`sat` within
    the limit; never longer than ``limit``."""
    if x * x + y * y + z * z <= limit * limit:
        return x, y, z
    tilt = math.hypot(x, y)
    if tilt > limit:
        k = limit / tilt
        return x * k, y * k, 0.0
    return x, y, sat_scalar(math.sqrt(limit * limit - tilt * tilt), z)


def sat_scalar(limit: float, x: float) -> float:
    """Eq. (18) for a scalar: clip ``x`` to ``[-limit, limit]``."""
    return limit if x > limit else -limit if x < -limit else x


def min2(a: float, b: float) -> float:
    """``min(a, b)``, the same result (``a`` unless ``b < a``) at a fraction of the builtin's
    cost per call: a control step takes dozens of them."""
    return b if b < a else a


def max2(a: float, b: float) -> float:
    """``max(a, b)``, the same result (``a`` unless ``b > a``), cheaper (see :func:`min2`)."""
    return b if b > a else a


def clip(x: np.ndarray, limit: float) -> np.ndarray:
    """``np.clip(x, -limit, limit)``, the same values without ``np.clip``'s Python overhead."""
    return np.minimum(np.maximum(x, -limit), limit)


def log_rotation(R: np.ndarray, atol: float = 1e-12) -> np.ndarray:
    """Rotation vector ``(ln R)^vee`` of eq. (40) [rad].

    The special cases of (40): the identity gives zero; the three half turns about the axes
    give ``pi`` times that axis. Otherwise ``atan2(||l||, tr R - 1) l / ||l||`` with
    ``l = (R - R^T)^vee``. Near a half turn about another axis ``||l||`` vanishes; the axis
    is then taken from the diagonal of ``R`` (the general limit of (40)).
    """
    return np.array(log_rotation_xyz(R, atol))


def log_rotation_xyz(R: np.ndarray, atol: float = 1e-12) -> tuple[float, float, float]:
    """:func:`log_rotation` as three plain floats."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    lx, ly, lz = r21 - r12, r02 - r20, r10 - r01  # l = (R - R^T)^vee
    ln = math.sqrt(lx * lx + ly * ly + lz * lz)
    tr = r00 + r11 + r22
    if ln > 1e-9:
        k = math.atan2(ln, tr - 1.0) / ln
        return k * lx, k * ly, k * lz
    if tr > 0.0:  # R == I (up to rounding)
        return 0.0, 0.0, 0.0
    # Half turn: R = 2 a a^T - I; a from the largest diagonal entry, sign from l if any.
    d = np.diag(R)
    k = int(np.argmax(d))
    a = (R[:, k] + _IDENTITY[:, k]) / math.sqrt(2.0 * (1.0 + d[k]))
    x, y, z = (math.pi * a).tolist()
    return x, y, z


def quat_wxyz_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion ``[w, x, y, z]`` (normalised here)."""
    w, x, y, z = q.tolist()
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    xx, yy, zz, xy, xz, yz, wx, wy, wz = x * x, y * y, z * z, x * y, x * z, y * z, w * x, w * y, w * z
    return np.array(
        [
            *(1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)),
            *(2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)),
            *(2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)),
        ]
    ).reshape(3, 3)  # from a flat list: numpy reads it faster than nested ones


def low_pass_alpha(dt: float, tau: float) -> float:
    """Coefficient of a first-order low-pass ``y += alpha (x - y)`` with time constant ``tau``."""
    return 1.0 if tau <= 0.0 else dt / (tau + dt)


def wrap_angle(a: float) -> float:
    """``a`` [rad] wrapped into ``[-pi, pi)``."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def yaw_of(R: np.ndarray) -> float:
    """Heading [rad] of a rotation matrix: the angle of its x axis projected on the ground,
    ``atan2(R_10, R_00)`` (exact for ``R = Rz(yaw) Ry(pitch) Rx(roll)`` with |pitch| < pi/2)."""
    return math.atan2(R.item(1, 0), R.item(0, 0))


def rot_z(yaw: float) -> np.ndarray:
    """Rotation by ``yaw`` [rad] about the world's z axis."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def mean_yaw(a: float, b: float) -> float:
    """The heading halfway between ``a`` and ``b`` [rad] along the shorter arc (the circular
    mean of two angles), wrapped into ``[-pi, pi)``."""
    return wrap_angle(a + 0.5 * wrap_angle(b - a))


_ROT_Z: dict[float, np.ndarray] = {}


def rot_z_shared(yaw: float) -> np.ndarray:
    """``rot_z(yaw)``, one shared array per heading for the few headings of the last
    steps (a support sole's heading is constant through single support): read only."""
    r = _ROT_Z.get(yaw)
    if r is None:
        if len(_ROT_Z) >= 16:
            _ROT_Z.clear()
        r = _ROT_Z[yaw] = rot_z(yaw)
        r.flags.writeable = False
    return r
