"""What one control step gives: the command and what a person or a plot wants to see of it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from controller.estimator import Estimate
from controller.modes import Mode
from controller.references import References


@dataclass
class ControlOutput:
    """One control step's command and what a person or a plot wants to see of it.

    :func:`control_output` builds it with positional arguments (keywords cost more than the
    rest of that function): add a new field at the end."""

    t: float
    u: np.ndarray  # leg joint velocity commands [rad/s] (12)
    mode: Mode
    event: str | None
    status: str
    fell: bool
    zmp: np.ndarray  # measured ZMP (x, y) [m]
    zmp_ref: np.ndarray
    ct_zmp: np.ndarray
    com: np.ndarray
    com_vel: np.ndarray
    a_gd: np.ndarray
    l_gd: np.ndarray
    swing_ref: np.ndarray
    swing: np.ndarray
    sole: dict[str, np.ndarray] = field(default_factory=dict)
    r_lift: float = 0.0
    clamped: bool = False
    v_sd: np.ndarray = field(default_factory=lambda: np.zeros(3))  # swing-foot velocity command of (17c) [m/s]
    yaw_b_ref: float = 0.0  # heading of R_B_ref [rad] (Deviations.turning)
    yaw_s_ref: float = 0.0  # heading of R_S_ref [rad], the swing sole's in single support


def control_output(
    t: float,
    u: np.ndarray,
    mode: Mode,
    fell: bool,
    e: Estimate,
    event: str | None,
    status: str,
    refs: References,
    a: tuple[float, float],
    r_lift: float,
    omega: float,
    l_gd: np.ndarray | None = None,
    com_vel: np.ndarray | None = None,
    v_sd: np.ndarray | None = None,
) -> ControlOutput:
    """The :class:`ControlOutput` of a step that commands ``u`` in ``mode`` from the estimate
    ``e`` and the references ``refs``, with (37)'s acceleration ``a`` [m/s^2] (its CT-ZMP (26)
    at ``omega`` [1/s])."""
    (cx, cy, _), (ax, ay), w2 = e.com.tolist(), a, omega * omega
    return ControlOutput(  # positional: 21 keywords would cost more than the rest of this function
        t,
        u,
        mode,
        event,
        status,
        fell,
        e.zmp,
        refs.r_ref,  # zmp_ref
        np.array([cx - ax / w2, cy - ay / w2]),  # ct_zmp (26)
        e.com,
        np.zeros(3) if com_vel is None else com_vel,
        np.array([ax, ay]),  # a_gd
        np.zeros(2) if l_gd is None else l_gd.copy(),
        refs.p_s_ref,  # swing_ref
        e.sole[mode.other],  # swing: the estimate's sole positions are new arrays every step
        dict(e.sole),
        r_lift,
        refs.clamped,
        np.zeros(3) if v_sd is None else v_sd,
        refs.yaw_b_ref,
        refs.yaw_s_ref,
    )
