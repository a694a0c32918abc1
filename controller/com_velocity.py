"""The estimated COM's velocity, for the COM shifter (37) of a robot whose feet can roll
(``Deviations.com_velocity_follow_tau``) and of a pushed robot (``Deviations.push_velocity_band``)."""

from __future__ import annotations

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
