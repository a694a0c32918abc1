"""The swing foot's velocity (17c) shaped in single support (``Deviations``): the lift-off
clearance, the acceleration limit, the landing approach and speed, over unknown
ground a slow descent until touchdown, and a landing that waits for the sole's heading and,
in a late step, for its target."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from controller.deviations import Deviations
from controller.rotations import max2, min2, sat_xyz, wrap_angle

HEADING_PROGRESS = 0.01  # [rad] turned toward the heading that counts as progress (landing_yaw_stall_s)
TARGET_PROGRESS = 0.005  # [m] nearer its target that counts as progress for a late step
TARGET_STALL_S = 0.6  # [s] a late step's sole without progress lands where it is


class SwingShaper:
    """State of one swing phase: where it lifted off, what was commanded last, the landing
    latch. ``lifted_off`` at e_TS; ``mode_changed`` at every change of mode."""

    def __init__(self, dev: Deviations, dt: float) -> None:
        self.dev, self.dt = dev, dt
        self.reset()

    def reset(self) -> None:
        self.z_liftoff = 0.0  # swing sole height at lift-off [m]
        self.catching = False  # a catching step (Deviations.catch_swing)
        self.landing = False  # the landing latch: set at first load, held until the mode changes
        self._z_latched = 0.0  # swing sole height when the landing latch was set [m]
        self._cleared = True
        self._v_sd = (0.0, 0.0, 0.0)
        self.heading_hold = False  # the descent waits for the heading (landing_yaw_tol)
        self._yaw_prev: float | None = None  # the swing sole's heading at the last step [rad]
        self._turned = 0.0  # turned toward its heading since the last progress [rad]
        self._stalled_s = 0.0  # time since the last progress [s]
        self._risen = False  # the sole has been above the heading hold's level since lift-off
        self._z_peak = -math.inf  # the swing sole's highest since lift-off [m]
        self.late = False  # a late step: held up until over its target (Deviations.late_step_tol)
        self._xy_best, self._xy_stalled_s = math.inf, 0.0  # its approach: nearest [m], time without progress [s]

    def lifted_off(self, z: float, catching: bool = False) -> None:
        """At e_TS, the sole at height ``z`` [m]; ``catching``: a catching step lifted at once
        (``Deviations.catch_lift``)."""
        self.z_liftoff, self._cleared = z, False
        self.catching = catching and self.dev.catch_swing
        self._yaw_prev, self._turned, self._stalled_s, self._risen = None, 0.0, 0.0, False
        self._z_peak = z
        self.late = False
        self._xy_best, self._xy_stalled_s = math.inf, 0.0

    def cleared_at(self, z_sw: float) -> bool:
        """Whether the sole, now at height ``z_sw`` [m], has risen ``liftoff_clearance`` since
        e_TS (always without it, and in a catching step, which has none to wait for)."""
        c = self.dev.liftoff_clearance
        return c is None or self.catching or self._cleared or z_sw - self.z_liftoff >= c

    def mode_changed(self) -> None:
        self.landing = False

    def idle(self) -> None:
        """D/TL/TR: nothing to shape; the next swing's acceleration limit starts from rest."""
        self._v_sd = (0.0, 0.0, 0.0)
        self.heading_hold = False

    def shape(
        self,
        v_sd: Sequence[float],
        single: bool,
        z_sw: float,
        z_sup: float,
        force_sw: float,
        armed: bool,
        ground: float | None,
        yaw: float = 0.0,
        yaw_ref: float = 0.0,
        xy_error: float = 0.0,
    ) -> np.ndarray:
        """``v_sd`` [m/s] of (17c) shaped, as a new array; unchanged in D/TL/TR (``single``
        false).
        ``z_sw``, ``z_sup``: the swing and support soles' heights [m]; ``force_sw`` [N] the
        swing sole's load, ``armed`` its touchdown detector's state; ``ground`` [m] the
        level under the swing target (None: unknown ground); ``yaw`` and ``yaw_ref`` [rad]
        the swing sole's heading and that of R_S_ref (17d); ``xy_error`` [m] its horizontal
        distance to its target (``late``)."""
        dev, dt = self.dev, self.dt
        self.heading_hold = False
        vx, vy, vz = v_sd  # plain floats: numpy's per-call cost is many times this arithmetic
        if not single:
            self.idle()
            return np.array([vx, vy, vz])
        if self.catching:  # no clearance to wait for; unknown ground: the support sole's level
            self._cleared, ground = True, z_sup if ground is None else ground
        if dev.liftoff_clearance is not None and not self._cleared:
            risen = z_sw - self.z_liftoff
            self._cleared = risen >= dev.liftoff_clearance
            k = min2(1.0, max2(0.0, risen / dev.liftoff_clearance))
            vx, vy = vx * k, vy * k
        if dev.swing_acc_max is not None:
            px, py, pz = self._v_sd
            ax, ay, az = sat_xyz(dev.swing_acc_max * dt, vx - px, vy - py, vz - pz)
            vx, vy, vz = px + ax, py + ay, pz + az
        approach = dev.landing_approach_gain is not None and dev.landing_speed is not None
        if ground is None:  # unknown ground: slowly until touchdown
            limit = dev.unknown_ground_speed
            if approach:  # fast while high above
                limit = max2(
                    limit, dev.landing_speed + dev.landing_approach_gain * (z_sw - z_sup - dev.unknown_ground_rise)
                )
            vz = max2(vz, -limit)
        elif approach:
            height = max2(0.0, z_sw - ground)
            vz = max2(vz, -(dev.landing_speed + dev.landing_approach_gain * height))
        base, hold = z_sup if ground is None else ground, -math.inf  # the level the sole is held at [m]
        if dev.landing_yaw_tol is not None:
            level = base + dev.landing_yaw_hold_height
            self._risen = self._risen or z_sw >= level
            self._z_peak = max2(self._z_peak, z_sw)
            if not self.landing and self._waits_for_heading(yaw, yaw_ref):
                hold = level if self._risen else self._z_peak  # not yet risen to it: held where it has
                self.heading_hold = True
        if self.late and dev.late_step_tol is not None:  # up to the hold level until over the target
            if not self._waits_for_target(xy_error, dev.late_step_tol / 3.0):  # over it (or stuck): land
                self.late = False
            else:
                clearance = 0.0 if dev.liftoff_clearance is None else 1.5 * dev.liftoff_clearance
                hold = max2(hold, max2(base + dev.landing_yaw_hold_height, self.z_liftoff + clearance))
        if hold > -math.inf:  # down to the hold level, back up to it after a sag
            gain = 10.0 if dev.landing_approach_gain is None else dev.landing_approach_gain
            vz = max2(vz, -gain * (z_sw - hold))
        if dev.landing_speed is not None:
            if self.landing and dev.landing_unlatch_height is not None:  # lifted clear again: no longer landing
                lifted = z_sw - self._z_latched > dev.landing_unlatch_height
                self.landing = not (lifted and force_sw < dev.touchdown_arm_n)
            if not self.landing and armed and force_sw > dev.landing_n:
                self.landing, self._z_latched = True, z_sw
            if self.landing:  # latched until the mode changes: no slamming after a bounce
                vz = max2(vz, -dev.landing_speed)
        self._v_sd = (vx, vy, vz)  # what was commanded: the next acceleration limit starts here
        return np.array([vx, vy, vz])

    def _waits_for_target(self, xy_error: float, within: float) -> bool:
        """Whether a late step's sole is still farther than ``within`` [m] from its target
        and nearing it (by ``TARGET_PROGRESS`` within the last ``TARGET_STALL_S`` once clear
        of the floor): one the legs cannot quite reach is given up, and the sole lands."""
        if xy_error <= within:
            return False
        if xy_error <= self._xy_best - TARGET_PROGRESS or not self._cleared:
            self._xy_best, self._xy_stalled_s = min2(xy_error, self._xy_best), 0.0
        else:
            self._xy_stalled_s += self.dt
        return self._xy_stalled_s < TARGET_STALL_S

    def _waits_for_heading(self, yaw: float, yaw_ref: float) -> bool:
        """Whether the sole is still beyond ``landing_yaw_tol`` of ``yaw_ref`` and turning
        toward it (by ``HEADING_PROGRESS`` within the last ``landing_yaw_stall_s``)."""
        dev = self.dev
        error = wrap_angle(yaw_ref - yaw)
        if self._yaw_prev is not None:
            self._turned += wrap_angle(yaw - self._yaw_prev) * (1.0 if error >= 0.0 else -1.0)
        self._yaw_prev = yaw
        if abs(error) <= dev.landing_yaw_tol:  # there: nothing to wait for, nothing stalled
            self._turned, self._stalled_s = 0.0, 0.0
            return False
        if self._turned >= HEADING_PROGRESS:
            self._turned, self._stalled_s = 0.0, 0.0
        else:
            self._stalled_s += self.dt
        return self._stalled_s < dev.landing_yaw_stall_s
