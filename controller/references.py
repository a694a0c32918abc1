"""Reference generator, eq. (15a-e), and the project's reach rule for the swing foot."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from controller.modes import Mode
from controller.rotations import max2, min2, rot_z_shared


class References(NamedTuple):
    """The five reference quantities of section III-C (world frame); a named tuple, one is
    built every control step."""

    r_ref: np.ndarray  # reference ZMP (x, y) [m], (15a)
    p_gz_ref: float  # reference COM height [m], (15b)
    p_s_ref: np.ndarray  # "S" foot reference position [m], (15d)
    clamped: bool  # the swing target was beyond reach and was clamped
    yaw_b_ref: float = 0.0  # heading of R_B_ref = Rz(yaw_b_ref) of (17b) [rad] (paper: 0, R_B_ref = I)
    yaw_s_ref: float = 0.0  # heading of R_S_ref = Rz(yaw_s_ref) of (17d) [rad] (paper: 0, R_S_ref = I)


def zmp_reference(mode: Mode, p_l: np.ndarray, p_r: np.ndarray) -> np.ndarray:
    """Eq. (15a): the midpoint of the soles in D, the support sole in TL/SL and TR/SR."""
    return np.array(zmp_reference_xy(mode, p_l.tolist(), p_r.tolist()))


def zmp_reference_xy(mode: Mode, p_l: Sequence[float], p_r: Sequence[float], inset: float = 0.0) -> tuple[float, float]:
    """:func:`zmp_reference` on plain floats: ``(x, y)`` from the soles' ``(x, y, ...)``;
    ``inset`` [m]: in TL/SL and TR/SR the support sole's centre moved that far toward the
    other sole (``Deviations.ankle_roll_relief``; 0: eq. (15a))."""
    if mode is Mode.D:
        return 0.5 * (p_l[0] + p_r[0]), 0.5 * (p_l[1] + p_r[1])
    p, o = (p_l, p_r) if mode.support == "l" else (p_r, p_l)
    if inset == 0.0:
        return p[0], p[1]
    dx, dy = o[0] - p[0], o[1] - p[1]
    n = math.hypot(dx, dy)
    k = min(inset, 0.5 * n) / n if n > 0.0 else 0.0
    return p[0] + k * dx, p[1] + k * dy


def r_lift_of_stance(p_l: Sequence[float], p_r: Sequence[float], half_width: float, fraction: float) -> float:
    """e_TS radius of (14e) with ``Deviations.r_lift_from_stance``: ``min(L_W/2, fraction d)``
    with ``d`` half the distance between the sole centres ``p_l``, ``p_r`` [m]."""
    return min2(half_width, fraction * 0.5 * math.hypot(p_l[0] - p_r[0], p_l[1] - p_r[1]))


def offset_toward(ex: float, ey: float, frm: Sequence[float], to: Sequence[float]) -> float:
    """The length [m] of the offset (ex, ey) along the horizontal direction from ``frm`` to
    ``to`` (0 where the two points coincide)."""
    dx, dy = to[0] - frm[0], to[1] - frm[1]
    n = math.hypot(dx, dy)
    return (ex * dx + ey * dy) / n if n > 0.0 else 0.0


def swing_reference(
    mode: Mode, p_l: np.ndarray, p_r: np.ndarray, dev_l: np.ndarray | None, dev_r: np.ndarray | None
) -> np.ndarray:
    """Eq. (15d): the swing pointer in SL/SR, the other (grounded) sole's own position else.

    A missing pointer (never received) holds the swing foot where it is.
    """
    if mode is Mode.SL:
        return (dev_r if dev_r is not None else p_r).copy()
    if mode is Mode.SR:
        return (dev_l if dev_l is not None else p_l).copy()
    return (p_r if mode.other == "r" else p_l).copy()


def clamp_to_reach(
    target_sole: np.ndarray,
    hip: np.ndarray,
    reach: float,
    lateral: float = np.inf,
    drop: float = 0.0,
    floor_z: float = -np.inf,
    yaw: float = 0.0,
    ankle_height: float = 0.0,
) -> tuple[np.ndarray, bool, bool]:
    """Clamp a sole target so that its ankle lies within ``lateral`` [m] of the hip joint
    sideways (the hip's abduction range) and within ``reach`` [m] of it; returns the target
    and whether each of the two clamps acted.

    Reach is judged where the target meets ``floor_z`` [m] (the support sole's height: the
    ground is taken as flat): a pointer pushed below the ground to land the foot keeps its
    depth, so the foot presses down until touchdown, as long as the ground under the foot is
    in reach. Beyond reach the horizontal offset is shortened only as far as a hip lowered
    by ``drop`` [m] (what the COM can still be lowered) would need, and the target is moved
    onto the reach of the hip as it is: a far pointer held low makes the foot hover above
    the furthest landing spot while the COM goes down, and then land there.

    ``lateral`` is measured across ``yaw`` [rad], the heading of the support sole (the frame
    the hip's abduction turns with); the reach itself does not depend on the heading.
    ``ankle_height`` [m]: the ankle axes above the sole (the reach is the hip's to the ankle).
    """
    out, sideways, beyond = clamp_to_reach_xyz(
        target_sole.tolist(), hip.tolist(), reach, lateral, drop, floor_z, yaw, ankle_height
    )
    return np.array(out), sideways, beyond


def clamp_to_reach_xyz(
    target_sole: list[float],
    hip: list[float],
    reach: float,
    lateral: float = np.inf,
    drop: float = 0.0,
    floor_z: float = -np.inf,
    yaw: float = 0.0,
    ankle_height: float = 0.0,
) -> tuple[list[float], bool, bool]:
    """:func:`clamp_to_reach` on plain floats (numpy's per-call cost is many times the
    arithmetic); the rotations stay numpy products, as BLAS computes them."""
    (tx, ty, tz), (hx, hy, hz) = target_sole, hip
    d = [tx + 0.0 - hx, ty + 0.0 - hy, tz + ankle_height - hz]  # target + (0, 0, ankle_height) - hip
    if yaw != 0.0:
        d = rot_z_shared(-yaw).dot(d).tolist()
    sideways = bool(abs(d[1]) > lateral)
    d[1] = min2(max2(d[1], -lateral), lateral)
    on_floor = max2(d[2], floor_z + ankle_height - hz)
    horizontal = math.hypot(d[0], d[1])
    beyond = not horizontal * horizontal + on_floor * on_floor <= reach * reach
    if beyond:
        low = on_floor + drop  # the same spot seen from the lowered hip
        if abs(low) >= reach:
            d[0] = d[1] = 0.0
        elif horizontal > 0.0:
            k = min2(1.0, math.sqrt(reach * reach - low * low) / horizontal)
            d[0], d[1] = d[0] * k, d[1] * k
        vertical = math.sqrt(max2(reach * reach - (d[0] ** 2 + d[1] ** 2), 0.0))
        d[2] = -vertical if on_floor < -vertical else min2(d[2], vertical)
    if yaw != 0.0:
        d = rot_z_shared(yaw).dot(d).tolist()
    return [hx + d[0], hy + d[1], hz + d[2] - ankle_height], sideways, beyond


def swing_height_bound(forward: float, h_max: float, back_slope: float, h_min: float) -> float:
    """Highest sole target above the support sole [m] for a target ``forward`` [m] ahead of
    the support sole (along its heading; negative behind): ``h_max`` ahead and beside it,
    falling by ``back_slope`` [m/m] behind it, never below ``h_min``. Continuous in
    ``forward``; ``Deviations.swing_height_max`` says why each number."""
    return max2(h_min, h_max + back_slope * min2(forward, 0.0))


def clamp_to_workspace(
    target_sole: np.ndarray,
    support_sole: np.ndarray,
    support_yaw: float,
    h_max: float,
    back_slope: float,
    h_min: float,
    ahead: float = math.inf,
    behind: float = math.inf,
    lowest_top: float = -math.inf,
    side: float = 0.0,
    outward: float = math.inf,
    outward_raised: float | None = None,
) -> tuple[np.ndarray, bool]:
    """The swing target with its offset along the support sole's heading (``support_yaw``
    [rad]) within ``[-behind, ahead]`` [m] of the support sole and its height above that
    sole bounded by :func:`swing_height_bound`; returns the target and whether a bound
    acted. Each bound is a clip of one coordinate, so the clamp is continuous, and the
    sideways offset is left to the reach and keep-apart rules. The height bound is never
    below ``lowest_top`` [m] (world z): a sole that lifts off a tread higher than the
    support sole may always rise a little above where it stood. With ``side`` (+1 for a
    left swing sole, -1 for a right one) its offset across the support sole toward its own
    side is at most ``outward`` [m] up to ``h_min`` above the support sole and at most
    ``outward_raised`` [m] (default: the same) from ``2 h_min`` up, linearly between (a
    clip whose bound moves with the clipped height by at most (outward - outward_raised) /
    h_min per metre: still continuous)."""
    out, acted = clamp_to_workspace_xyz(
        target_sole.tolist(),
        support_sole.tolist(),
        support_yaw,
        h_max,
        back_slope,
        h_min,
        ahead,
        behind,
        lowest_top,
        side,
        outward,
        outward_raised,
    )
    return (np.array(out) if acted else target_sole), acted


def clamp_to_workspace_xyz(
    target_sole: list[float],
    support_sole: list[float],
    support_yaw: float,
    h_max: float,
    back_slope: float,
    h_min: float,
    ahead: float = math.inf,
    behind: float = math.inf,
    lowest_top: float = -math.inf,
    side: float = 0.0,
    outward: float = math.inf,
    outward_raised: float | None = None,
) -> tuple[list[float], bool]:
    """:func:`clamp_to_workspace` on plain floats; an unchanged target is returned as it came."""
    c, s = math.cos(support_yaw), math.sin(support_yaw)
    (tx, ty, tz), (sx, sy, sz) = target_sole, support_sole
    dx, dy = tx - sx, ty - sy
    forward, lateral = c * dx + s * dy, -s * dx + c * dy
    f = min2(max2(forward, -behind), ahead)
    top = max2(sz + swing_height_bound(f, h_max, back_slope, h_min), lowest_top)
    if outward_raised is not None and side != 0.0:
        raised = (min2(tz, top) - sz - h_min) / h_min
        outward += (outward_raised - outward) * min2(max2(raised, 0.0), 1.0)
    wide = side * lateral > outward
    if wide:
        lateral = side * outward
    if f == forward and tz <= top and not wide:
        return target_sole, False
    return [sx + c * f - s * lateral, sy + s * f + c * lateral, min2(tz, top)], True


def keep_feet_apart(
    target_sole: np.ndarray,
    support_sole: np.ndarray,
    side: float,
    length: float,
    width: float,
    gap: float = 0.02,
    taper: float = 0.10,
    min_apart: float = 0.0,
    support_yaw: float = 0.0,
    relative_yaw: float = 0.0,
) -> np.ndarray:
    """Keep a swing target on its own side (``side`` +1 for the left foot, -1 for the
    right) and out of the support sole's footprint plus ``gap`` [m], so that the operator
    cannot ask one foot to land on, or cross through, the other.

    Beside the support sole the target stays ``width + gap`` [m] to its side; beyond its
    toe or heel that distance tapers linearly to ``min_apart`` [m] over ``taper`` [m], so
    the target never jumps when the pointer passes the sole's end.

    Sides, toe and heel are those of the support sole, whose heading is ``support_yaw``
    [rad]; a swing sole turned by ``relative_yaw`` [rad] against it takes the extent of its
    turned rectangle across and along the support sole (``L/2 |sin| + W/2 |cos|`` and
    ``L/2 |cos| + W/2 |sin|``) in place of its own half width and half length. Both zero:
    the world's axes and parallel soles.
    """
    return np.array(
        keep_feet_apart_xyz(
            target_sole.tolist(),
            support_sole.tolist(),
            side,
            length,
            width,
            gap,
            taper,
            min_apart,
            support_yaw,
            relative_yaw,
        )
    )


def keep_feet_apart_xyz(
    target_sole: list[float],
    support_sole: list[float],
    side: float,
    length: float,
    width: float,
    gap: float = 0.02,
    taper: float = 0.10,
    min_apart: float = 0.0,
    support_yaw: float = 0.0,
    relative_yaw: float = 0.0,
) -> list[float]:
    """:func:`keep_feet_apart` on plain floats."""
    (tx, ty, tz), (sx, sy, _) = target_sole, support_sole
    c, s = math.cos(support_yaw), math.sin(support_yaw)
    dx, dy = tx - sx, ty - sy
    along, across = c * dx + s * dy, -s * dx + c * dy
    ca, sa = abs(math.cos(relative_yaw)), abs(math.sin(relative_yaw))
    half_across = 0.5 * (length * sa + width * ca)  # the swing sole's extent across the support sole
    half_along = 0.5 * (length * ca + width * sa)
    beside = 0.5 * width + half_across + gap  # = width + gap for parallel soles
    ends = 0.5 * length + half_along + gap  # = length + gap for parallel soles
    lateral = side * across  # lateral distance toward the swing side
    beyond = abs(along) - ends  # past the toe or heel [m]
    share = 1.0 if beyond <= 0.0 else max2(0.0, 1.0 - beyond / taper) if taper > 0.0 else 0.0
    min_dy = min_apart + (beside - min_apart) * share
    if lateral < min_dy:
        across = side * min_dy
        if support_yaw == 0.0:
            ty = sy + across
        else:
            tx, ty = sx + c * along - s * across, sy + s * along + c * across
    return [tx, ty, tz]
