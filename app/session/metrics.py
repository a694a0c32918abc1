"""What a run did, measured: the summary that ``replay --json`` prints.

Ground truth (which soles really touch, foreign contacts) comes from the simulator; the
ZMP is the measured one, from the load cells, as the controller sees it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from controller.output import ControlOutput
from controller.support_polygon import convex_hull_xy, signed_margin_xy


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2-D points (Andrew's monotone chain)."""
    return np.array(convex_hull_xy(np.asarray(points).tolist()))


def signed_margin(point: np.ndarray, hull: np.ndarray | list[list[float]]) -> float:
    """Signed distance [m] from ``point`` to the edges of a CCW convex polygon (an array or
    :func:`convex_hull_xy`'s lists), positive inside (the distance to the nearest edge line;
    outside, minus the largest violation)."""
    px, py = point.tolist() if isinstance(point, np.ndarray) else point
    corners = hull.tolist() if isinstance(hull, np.ndarray) else hull  # plain floats: numpy scalars cost more
    return np.float64(
        signed_margin_xy(px, py, corners)
    )  # a numpy scalar as before, so the summary rounds it the same way


@dataclass
class RunMetrics:
    """Accumulates the summary over the control steps of one run."""

    steps: int = 0
    modes: list[list] = field(default_factory=list)
    time_to_lift_s: list[float] = field(default_factory=list)
    landing_error_m: list[float] = field(default_factory=list)
    landing_yaw_error_rad: list[float] = field(default_factory=list)  # true sole heading - heading asked
    min_zmp_margin_m: float = math.inf
    max_zmp_error_single_support_m: float = 0.0
    fell: bool = False
    fall_time_s: float | None = None
    fall_reason: str | None = None
    swing_obstacle_contacts: int = 0
    sole_riser_contacts: int = 0  # sole contacts on a block's side, below its top (stairs: a riser struck)
    settle_s: float = 0.1  # the first instants settle the robot from the keyframe onto the floor
    feet: dict[str, np.ndarray] = field(default_factory=dict)  # where the soles are (true) [m]
    heading_rad: float = 0.0  # the torso's heading (yaw about z, true) [rad]
    _t_request: float | None = None
    _mode: object = None  # the mode of the last entry of ``modes``

    def update(
        self,
        out: ControlOutput,
        support_polygon: np.ndarray | None,
        zmp: np.ndarray | None,
        swing_hits: int,
        single_support: bool,
    ) -> None:
        """One control step: ``zmp`` is the load-cell ZMP against the true ``support_polygon``;
        ``single_support`` is true while the swing sole really carries no load."""
        if out.mode is not self._mode:
            self._mode = out.mode
            self.modes.append([round(out.t, 4), out.mode.value])
        if out.event in ("e_DTL", "e_DTR"):
            self._t_request = out.t
        elif out.event == "e_TS" and self._t_request is not None:
            self.time_to_lift_s.append(round(out.t - self._t_request, 4))
            self._t_request = None
        elif out.event == "abort":
            self._t_request = None
        elif out.event in ("e_SDL", "e_SDR"):
            self.steps += 1
        measurable = support_polygon is not None and zmp is not None and len(support_polygon) >= 3
        if measurable and not self.fell and out.t >= self.settle_s:
            margin = signed_margin(zmp, support_polygon)
            if margin < self.min_zmp_margin_m:  # min(), cheaper than the builtin
                self.min_zmp_margin_m = margin
        if single_support and not self.fell:
            (zx, zy), (rx, ry) = out.zmp.tolist(), out.zmp_ref.tolist()
            error = math.sqrt((zx - rx) * (zx - rx) + (zy - ry) * (zy - ry))  # the values of np.linalg.norm
            if error > self.max_zmp_error_single_support_m:
                self.max_zmp_error_single_support_m = error
        self.swing_obstacle_contacts += swing_hits

    def record_pose(self, left: np.ndarray, right: np.ndarray, heading: float) -> None:
        """The true sole positions and torso heading of this control step (the last one stays)."""
        self.feet = {"left": left, "right": right}
        self.heading_rad = heading

    def record_landing(self, error: float) -> None:
        self.landing_error_m.append(round(error, 4))

    def record_landing_yaw(self, error: float) -> None:
        """Heading error [rad] of a landed sole: its true heading minus the pointer's yaw (or,
        without one, the heading the controller held for it)."""
        self.landing_yaw_error_rad.append(round(error, 4))

    def record_fall(self, t: float, reason: str) -> None:
        if not self.fell:
            self.fell, self.fall_time_s, self.fall_reason = True, round(t, 4), reason

    def summary(self) -> dict:
        return {
            "fell": self.fell,
            "fall_time_s": self.fall_time_s,
            "fall_reason": self.fall_reason,
            "steps": self.steps,
            "modes": self.modes,
            "time_to_lift_s": self.time_to_lift_s,
            "landing_error_m": self.landing_error_m,
            "landing_yaw_error_rad": self.landing_yaw_error_rad,
            "min_zmp_margin_m": None if math.isinf(self.min_zmp_margin_m) else round(self.min_zmp_margin_m, 4),
            "max_zmp_error_single_support_m": round(self.max_zmp_error_single_support_m, 4),
            "swing_obstacle_contacts": self.swing_obstacle_contacts,
            "sole_riser_contacts": self.sole_riser_contacts,
            "feet_final": {k: [round(float(v), 4) for v in p] for k, p in self.feet.items()},
            "heading_rad": round(self.heading_rad, 4),
        }
