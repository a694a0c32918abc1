"""Where the swing sole may go in single support (``Deviations.reach_clamp``): the pointer's
target kept apart from the support sole, inside the swing workspace and the leg's reach, the
COM lowered when a pointer below asks for more reach, and the ground under the target."""

from __future__ import annotations

import math
from collections.abc import Callable

from controller.deviations import Deviations
from controller.modes import Mode
from controller.references import clamp_to_reach_xyz, clamp_to_workspace_xyz, keep_feet_apart_xyz
from controller.rotations import max2, min2, wrap_angle

Ground = Callable[[list[float]], float | None]  # the ground level [m] under a point, None: unknown


class SwingWorkspace:
    """State across steps: ``h_lower`` [m], how far the COM height of (15b) is lowered for
    reach; ``ground_target`` [m], the ground under the swing target (None: unknown);
    ``behind_liftoff`` [m], how far behind the support sole the swing sole lifted off."""

    def __init__(self, dev: Deviations, foot_length: float, foot_width: float, dt: float) -> None:
        self.dev, self.foot, self.dt = dev, (foot_length, foot_width), dt
        self.reset()

    def reset(self) -> None:
        self.h_lower = 0.0
        self.ground_target: float | None = None
        self.behind_liftoff = 0.0

    def lifted_off(self, behind: float) -> None:
        """At e_TS: the swing sole lifted ``behind`` [m] behind the support sole (< 0: ahead)."""
        self.behind_liftoff = max2(0.0, behind)

    def target(
        self,
        mode: Mode,
        p_s_ref: list[float],
        sole: dict[str, list[float]],
        hip: list[float],
        support_yaw: float,
        support_heading: float,
        relative_yaw: float,
        z_liftoff: float,
        ground: Ground,
    ) -> tuple[list[float], bool]:
        """The swing target [m] (world) of this step in ``mode`` and whether it was clamped;
        ``sole``: the soles' centres, ``hip``: the swing leg's hip; ``support_yaw``
        [rad]: the support sole's heading asked (its reach and the feet apart), ``support_heading``
        [rad]: the one it has (the workspace); ``relative_yaw`` [rad]: the swing sole's heading
        asked, from the support sole's. In D the lowering returns."""
        d = self.dev
        if not mode.single:
            if mode is Mode.D:
                self.h_lower = max2(0.0, self.h_lower - d.reach_lower_rate * self.dt)
            return p_s_ref, False
        if not d.reach_clamp:
            if d.ground_map:
                self.ground_target = ground(p_s_ref)
            return p_s_ref, False
        support, length, width = sole[mode.support], *self.foot
        pointer_below = p_s_ref[2] < sole[mode.other][2] - 0.01
        side = 1.0 if mode.other == "l" else -1.0

        def apart(p: list[float]) -> list[float]:
            return keep_feet_apart_xyz(
                p,
                support,
                side,
                length,
                width,
                min_apart=d.feet_min_apart,
                support_yaw=support_yaw,
                relative_yaw=wrap_angle(relative_yaw),
            )

        target, high = apart(p_s_ref), False
        if d.swing_height_max is not None:
            target, high = clamp_to_workspace_xyz(
                target,
                support,
                support_heading,
                d.swing_height_max,
                d.swing_height_back_slope,
                d.swing_height_min,
                d.swing_reach_ahead,
                max2(d.swing_reach_behind, self.behind_liftoff if d.swing_reach_behind_liftoff else 0.0),
                z_liftoff + d.swing_height_min if d.ground_map else -math.inf,
                side,
                math.inf if d.swing_reach_out is None else d.swing_reach_out,
                d.swing_reach_out_raised,
            )
            if high and d.keep_apart_after_workspace:  # the clamp may have moved it beside the support sole
                target = apart(target)
        drop = d.reach_lower_max - self.h_lower if pointer_below else 0.0
        floor = support[2]
        if d.ground_map:
            self.ground_target = ground(target)
            floor = floor if self.ground_target is None else self.ground_target
        target, sideways, beyond = clamp_to_reach_xyz(
            target, hip, d.reach_max, d.reach_lateral, drop, floor, support_yaw, d.ankle_height
        )
        if beyond and pointer_below:  # lowering the COM lengthens the reach, not the abduction
            self.h_lower = min2(d.reach_lower_max, self.h_lower + d.reach_lower_rate * self.dt)
        return target, sideways or beyond or high
