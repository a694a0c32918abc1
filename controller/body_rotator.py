"""Body rotator, eq. (39a-d): desired angular-momentum rate and the weights W_A."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from controller.config import BodyRotator, G
from controller.deviations import Deviations
from controller.rotations import max2, min2, sat_scalar


def rotator_rate(mass: float, r_ref: np.ndarray, zmp: np.ndarray) -> np.ndarray:
    """Eq. (39a): ``[mg (r_ref_y - z_y), -mg (r_ref_x - z_x)]`` [N m].

    ``zmp`` is the CT-ZMP ``p_G - a_Gd/omega^2`` in the paper; the project's default feeds
    the measured ZMP (``Deviations.rotator_zmp``).
    """
    return np.array(rotator_rate_xy(mass, r_ref, zmp))


def rotator_rate_xy(mass: float, r_ref: Sequence[float], zmp: Sequence[float]) -> tuple[float, float]:
    """:func:`rotator_rate` on plain floats."""
    mg = mass * G
    return mg * (r_ref[1] - zmp[1]), -mg * (r_ref[0] - zmp[0])


def task_weights(
    cfg: BodyRotator,
    dev: Deviations,
    single: bool,
    zmp_error: np.ndarray,
    out: np.ndarray,
    rotating: bool = False,
    yielding: bool = False,
    tilt: float = 0.0,
) -> np.ndarray:
    """Diagonal of W_A (8) for v_d2 = [L_Gdxy, omega_Bd, v_Sd], eq. (39b) or (39d).

    ``zmp_error`` = ``r_ref - r`` (x, y) [m]. With x forward (this project), the roll
    momentum L_x moves the ZMP sideways (y), so the y error normalised by the foot width
    weighs L_x, and the x error by the foot length weighs L_y (see ERRATA.md on axes).
    ``rotating``: the enabled rotator is integrating (39a) (SL/SR, past
    ``Deviations.rotator_delay``); then ``Deviations.rotator_w_l_floor`` and
    ``rotator_torso_pitch_weight`` apply; ``yielding``: rotating and past
    ``Deviations.rotator_swing_delay``, when ``rotator_swing_weight`` applies. A disabled
    rotator never rotates: (39b) always. ``tilt`` [rad]: the torso's tilt from upright;
    from ``Deviations.rotator_pitch_free_tilt`` on, the free pitch weight returns to the
    torso's over ``rotator_pitch_free_band`` [rad] (linearly: no jump).
    """
    out[:] = task_weights_floats(cfg, dev, single, zmp_error, rotating, yielding, tilt)
    return out


def task_weights_floats(
    cfg: BodyRotator,
    dev: Deviations,
    single: bool,
    zmp_error: Sequence[float],
    rotating: bool = False,
    yielding: bool = False,
    tilt: float = 0.0,
) -> tuple[float, ...]:
    """:func:`task_weights` as eight plain floats."""
    if single or not cfg.enabled:  # disabled rotator: W_A always as (39b), section V-E
        wl1 = cfg.w_l * zmp_error[1] ** 2 / cfg.foot_width**2
        wl2 = cfg.w_l * zmp_error[0] ** 2 / cfg.foot_length**2
        if dev.w_l_cap is not None:
            wl1, wl2 = min2(wl1, dev.w_l_cap), min2(wl2, dev.w_l_cap)
        w0, w1 = max2(wl1, cfg.eps), max2(wl2, cfg.eps)
        wb = cfg.eps if dev.torso_weight_single is None else dev.torso_weight_single
        w3 = wb
        if rotating and dev.rotator_w_l_floor is not None:
            w0, w1 = max2(w0, dev.rotator_w_l_floor[0]), max2(w1, dev.rotator_w_l_floor[1])
        if rotating and dev.rotator_torso_pitch_weight is not None:
            w3 = dev.rotator_torso_pitch_weight
            if dev.rotator_pitch_free_tilt is not None:  # the torso is not let fold over
                share = (tilt - dev.rotator_pitch_free_tilt) / dev.rotator_pitch_free_band
                w3 += (wb - w3) * min2(max2(share, 0.0), 1.0)
        w5 = w6 = w7 = cfg.w_s1 if dev.w_s1 is None else dev.w_s1
        if yielding and dev.rotator_swing_weight is not None:
            w5, w6 = dev.rotator_swing_weight  # the swing foot's horizontal rows (x, y)
        return w0, w1, wb, w3, wb, w5, w6, w7
    eps, w_b, w_s2 = cfg.eps, cfg.w_b, cfg.w_s2
    return eps, eps, w_b, w_b, w_b, w_s2, w_s2, w_s2


class AngularMomentumIntegrator:
    """``L_Gd`` as the time integral of ``L_dot_Gd`` (section IV-D), with the project's
    optional rate and magnitude bounds and leak toward zero (``Deviations.rotator_*``)."""

    def __init__(self, dev: Deviations) -> None:
        self.dev = dev
        self.value = np.zeros(2)

    def reset(self) -> None:
        self.value[:] = 0.0

    def update(self, rate: Sequence[float], dt: float) -> np.ndarray:
        """``L_Gd`` after ``dt`` [s] at ``rate`` (x, y) [N m]; a new array."""
        self.update_xy(rate, dt)
        return self.value

    def update_xy(self, rate: Sequence[float], dt: float) -> tuple[float, float]:
        """:meth:`update`, returning ``L_Gd`` as plain floats too."""
        d = self.dev
        rx, ry = rate
        if d.rotator_ldot_max is not None:  # (18) per component
            lim = d.rotator_ldot_max
            rx, ry = sat_scalar(lim, rx), sat_scalar(lim, ry)
        vx, vy = self.value.tolist()
        vx, vy = vx + rx * dt, vy + ry * dt
        if d.rotator_leak_tau is not None:
            k = dt / d.rotator_leak_tau
            vx, vy = vx - vx * k, vy - vy * k
        if d.rotator_l_max is not None:
            lim = d.rotator_l_max
            vx, vy = sat_scalar(lim, vx), sat_scalar(lim, vy)
        self.value = np.array([vx, vy])
        return vx, vy
