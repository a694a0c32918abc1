"""The estimated COM's velocity, for the COM shifter (37) of a robot whose feet can roll
(``Deviations.com_velocity_follow_tau``) and of a pushed robot (``Deviations.push_velocity_band``)."""

from __future__ import annotations

import math

import numpy as np

from controller.deviations import Deviations
from controller.rotations import low_pass_alpha


class ComRate:
    """The horizontal velocity [m/s] of the estimated COM: its change over each control
    period ``dt`` [s], low-passed with time constant ``tau`` [s]. The COM estimate takes the
    base attitude from the IMU, so a sole that rolls on its edge moves it; the COM velocity
    through the joint encoders (12) does not see that."""

    def __init__(self, dt: float, tau: float) -> None:
        self.dt, self.alpha = dt, low_pass_alpha(dt, tau)
        self.reset()

    def reset(self) -> None:
        self._prev: tuple[float, float] | None = None
        self.value = (0.0, 0.0)

    def update(self, x: float, y: float) -> tuple[float, float]:
        """The velocity after this step's COM estimate (``x``, ``y``) [m] (zero at the first);
        plain floats: numpy's per-call cost is many times this arithmetic."""
        if self._prev is not None:
            (px, py), (vx, vy), a, dt = self._prev, self.value, self.alpha, self.dt
            self.value = (vx + a * ((x - px) / dt - vx), vy + a * ((y - py) / dt - vy))
        self._prev = (x, y)
        return self.value


class PushLatch:
    """Whether the robot is being pushed (``Deviations.push_velocity_band``): set when the
    estimated COM velocity leaves the commanded v_Gd by more than ``band`` [m/s], released
    once they agree within ``release`` times ``band``."""

    def __init__(self, band: float, release: float = 0.2) -> None:
        self.band, self.release = band, release * band
        self.on = False

    def update(self, gap: float) -> bool:
        """After this step's gap ``|v_G - v_Gd|`` [m/s]: pushed or not."""
        self.on = gap > (self.release if self.on else self.band)
        return self.on


class ComFollow:
    """The commanded v_Gd following the estimated COM's velocity, and the velocity (37) damps
    then: always where the soles roll (``Deviations.com_velocity_follow_tau``, slower in D by
    ``com_velocity_follow_slower_double``), or while a push is noticed
    (``Deviations.push_velocity_band``, the COM shifter only: ``shifter``). :meth:`active`
    says whether either rule is on (else nothing is estimated)."""

    def __init__(self, dev: Deviations, dt: float, shifter: bool) -> None:
        tau, band = dev.com_velocity_follow_tau, dev.push_velocity_band
        follow = tau is not None and math.isfinite(tau)
        self._alpha = low_pass_alpha(dt, tau) if follow else None
        self._alpha_d = low_pass_alpha(dt, tau * dev.com_velocity_follow_slower_double) if follow else None
        noticed = band is not None and math.isfinite(band) and shifter and not follow
        self.push_latch = PushLatch(band) if noticed else None
        self._push_alpha = low_pass_alpha(dt, dev.push_follow_tau)
        self.rate = ComRate(dt, dev.com_rate_tau) if follow or self.push_latch else None

    @property
    def pushed(self) -> bool:
        """Whether the push latch is on (``Deviations.push_velocity_band``)."""
        return self.push_latch is not None and self.push_latch.on

    @property
    def active(self) -> bool:
        return self.rate is not None

    def reset(self) -> None:
        if self.rate is not None:
            self.rate.reset()
        if self.push_latch is not None:
            self.push_latch.on = False

    def update(self, x: float, y: float, v_gd: np.ndarray, double: bool) -> np.ndarray | None:
        """After this step's COM estimate (``x``, ``y``) [m]: ``v_gd`` [m/s] moved toward the
        COM's velocity in place, and that velocity, where a rule follows it now; else None.
        ``double``: in D."""
        rx, ry = self.rate.update(x, y)
        alpha = self._alpha_d if double else self._alpha  # rolling soles
        if self.push_latch is not None:
            vx, vy = v_gd.tolist()
            alpha = self._push_alpha if self.push_latch.update(math.hypot(rx - vx, ry - vy)) else None
        if alpha is None:
            return None
        v = np.array([rx, ry])
        v_gd += alpha * (v - v_gd)
        return v
