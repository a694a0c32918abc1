"""The estimated COM's velocity, for the COM shifter (37) of a robot whose feet can roll
(``Deviations.com_velocity_follow_tau``) and of a pushed robot (``Deviations.push_velocity_band``)."""

from __future__ import annotations

import numpy as np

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
        self._prev: np.ndarray | None = None
        self.value = np.zeros(2)

    def update(self, com_xy: np.ndarray) -> np.ndarray:
        """The velocity after this step's COM estimate ``com_xy`` [m] (zero at the first)."""
        if self._prev is not None:
            self.value = self.value + self.alpha * ((com_xy - self._prev) / self.dt - self.value)
        self._prev = com_xy.copy()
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
