"""The capture point and, when it leaves the support polygon, where a step would catch the robot.

The capture point ``xi = p_G + v_G / omega`` (:func:`app.session.pushes.capture_point`) is
where the ZMP would have to be for the COM to come to rest above it (linear inverted
pendulum, ``omega = sqrt(g / z_G)``). Inside the support polygon the controller can hold
the robot where it stands; outside, no ZMP it can make stops the COM, and the operator has
to step. :func:`catching_step` suggests that step: in single support the lifted foot,
otherwise the foot on the side the capture point has left toward (across the soles' mean
heading; for a push straight ahead or back, the foot further from it), set down with its
sole centre ``BEYOND`` past the capture point (it keeps moving away while the step is made),
no further than ``REACH`` from where it stands, never closer than the stance's width across
the other sole (a foot does not cross over), with the heading it has. The session measures
it on the simulator's truth (the page shows the operator what is).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from app.session.metrics import signed_margin
from app.session.pushes import capture_point

G = 9.81
BEYOND = 0.05  # [m of the paper's robot] past the capture point, along its way out
REACH = 0.45  # [m of the paper's robot] the longest step suggested


@dataclass(frozen=True)
class CatchStep:
    """A suggested footprint: ``side`` ("l"/"r") set down at ``position`` (x, y) [m] with
    heading ``yaw`` [rad]."""

    side: str
    position: tuple[float, float]
    yaw: float


@dataclass(frozen=True)
class Capture:
    """The capture point (x, y) [m], its signed distance to the support polygon [m]
    (negative: outside) and the step that would catch the robot (None while inside)."""

    point: tuple[float, float]
    margin: float
    step: CatchStep | None


def catching_step(
    xi: np.ndarray,
    feet: dict[str, np.ndarray],
    feet_yaw: dict[str, float],
    half_width: float,
    scale: float = 1.0,
    swing: str | None = None,
) -> CatchStep:
    """Where ``side`` should land to catch a robot whose capture point ``xi`` (x, y) [m] has
    left the support polygon of the soles at ``feet`` (centres) with headings ``feet_yaw``;
    ``half_width`` [m]: half the stance; ``scale``: the robot's size against the paper's;
    ``swing``: the lifted foot in single support (it is the one that can step)."""
    xi = np.asarray(xi[:2], dtype=float)
    mid = 0.5 * (feet["l"][:2] + feet["r"][:2])
    heading = math.atan2(
        math.sin(feet_yaw["l"]) + math.sin(feet_yaw["r"]), math.cos(feet_yaw["l"]) + math.cos(feet_yaw["r"])
    )
    left_axis = np.array([-math.sin(heading), math.cos(heading)])
    across = float((xi - mid) @ left_axis)
    if swing is not None:
        side = swing
    elif abs(across) > half_width:
        side = "l" if across > 0.0 else "r"
    else:  # ahead or behind: the foot further from the capture point
        side = max(("l", "r"), key=lambda s: float(np.linalg.norm(feet[s][:2] - xi)))
    other = "r" if side == "l" else "l"
    away = xi - mid
    norm = float(np.linalg.norm(away))
    target = xi + (BEYOND * scale * away / norm if norm > 1e-9 else 0.0)
    sign = 1.0 if side == "l" else -1.0
    gap = float((target - feet[other][:2]) @ left_axis) * sign
    if gap < 2.0 * half_width:  # keep to its own side of the other sole
        target = target + (2.0 * half_width - gap) * sign * left_axis
    step = target - feet[side][:2]
    length = float(np.linalg.norm(step))
    if length > REACH * scale:
        target = feet[side][:2] + step * (REACH * scale / length)
    return CatchStep(side, (float(target[0]), float(target[1])), float(feet_yaw[side]))


def measure_capture(
    sim, support: np.ndarray, half_width: float, scale: float = 1.0, swing: str | None = None
) -> Capture:
    """The capture point of the simulated robot (its true COM and COM velocity) against the
    ``support`` polygon (CCW), with the catching step when it is outside (by the ``swing``
    foot in single support)."""
    mujoco.mj_subtreeVel(sim.model, sim.data)
    body = sim.base_body
    com, vel = sim.data.subtree_com[body], sim.data.subtree_linvel[body]
    xi = capture_point(com, vel, math.sqrt(G / max(float(com[2]), 1e-3)))
    margin = float(signed_margin(xi, support))
    step = None
    if margin < 0.0:
        feet = {s: sim.sole_position(s) for s in ("l", "r")}
        yaw = {s: sim.heading(sim.sole_site[s]) for s in ("l", "r")}
        step = catching_step(xi, feet, yaw, half_width, scale, swing)
    return Capture((float(xi[0]), float(xi[1])), margin, step)
