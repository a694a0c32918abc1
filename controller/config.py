"""Every parameter of the controller in one frozen, documented configuration.

Two presets: :meth:`ControllerConfig.paper` (the equations and values as printed in the
paper) and :meth:`ControllerConfig.default` (the project's default). Every way in which the
default departs from the paper is a named field of :class:`Deviations`, with its reason
(``controller/deviations.py``), so that each one can be switched off alone (the README's
ablation does exactly that).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from controller.deviations import Deviations
from controller.errors import ConfigError

G = 9.81  # gravitational acceleration [m/s^2]


@dataclass(frozen=True)
class SaturatedP:
    """Saturated P controllers, eq. (17)-(18).

    ``v_lim`` [m/s] and ``omega_lim`` [rad/s] bound the COM height, swing-foot and
    rotation velocity commands; ``k_v``, ``k_omega`` [1/s] are their gains (inverse time
    constants). Paper, section III-C: 1 m/s, 0.8 rad/s, 10/s, 10/s.
    """

    v_lim: float = 1.0
    omega_lim: float = 0.8
    k_v: float = 10.0
    k_omega: float = 10.0


@dataclass(frozen=True)
class ComShifter:
    """COM shifter, eq. (37)-(38).

    ``a_lim`` [m/s^2] bounds the desired COM acceleration, ``k_p`` [1/s^2] is the position
    gain; the damping gain is ``k_d = k_p/omega + omega`` (38), ``omega = sqrt(g/H_G)``
    [1/s], which cancels the slow pole of (28) against the zero at ``-omega``.
    ``h_g`` [m] is the reference COM height of (15b). Paper: 0.8, 40, 0.765 (k_d = 14.75).
    """

    a_lim: float = 0.8
    k_p: float = 40.0
    h_g: float = 0.765

    @property
    def omega(self) -> float:
        """Natural frequency of the cart-table model, ``sqrt(g / H_G)`` [1/s]."""
        return math.sqrt(G / self.h_g)

    @property
    def k_d(self) -> float:
        """Damping gain of eq. (38) [1/s]."""
        return self.k_p / self.omega + self.omega


@dataclass(frozen=True)
class BodyRotator:
    """Body rotator, eq. (39a-d), and the weights ``W_A`` of the low-priority task.

    ``w_l`` [kg^-2 m^-4] scales the angular-momentum weights by the squared ZMP error over
    the foot length ``foot_length`` (``L_H``) or width ``foot_width`` (``L_W``) [m];
    ``w_b`` weighs the torso attitude in D/TL/TR, ``w_s1``/``w_s2`` [rad^2/m^2] the
    swing-foot position in single/double support, ``eps`` is the floor weight.
    ``enabled=False`` is the paper's "body rotator disabled" of scenario 4:
    ``L_dot_Gd = 0`` and ``W_A`` always as in (39b).
    """

    enabled: bool = True
    w_l: float = 400.0
    w_b: float = 100.0
    w_s1: float = 30.0
    w_s2: float = 100.0
    eps: float = 0.001
    foot_length: float = 0.30
    foot_width: float = 0.24


@dataclass(frozen=True)
class ModeMachine:
    """Mode machine, Fig. 4 and eq. (14).

    ``lift_height`` [m]: a pointer counts as raised (e_DTL/e_DTR) when it is this far above
    its own grounded sole (the paper: "z becomes positive", i.e. 0). ``r_lift`` [m]: the
    e_TS radius of (14e) when ``Deviations.r_lift_from_stance`` is off (paper: 0.12 m).
    """

    lift_height: float = 0.0
    r_lift: float = 0.12


@dataclass(frozen=True)
class Pdik:
    """Prioritized differential IK, eq. (19)-(23).

    ``q_min``/``q_max`` [rad]: Chan-Dubey thresholds of (23) for the 12 leg joints in model
    order (left hip yaw, roll, pitch, knee, ankle pitch, roll, then the right leg); they lie
    inside the joint ranges and keep the knee away from the straight-knee singularity.
    ``damping``: a small regularisation of ``J_1W J_1W^T`` in (22c) so the right inverse
    exists near singular configurations (0 reproduces (22c) exactly).
    """

    q_min: tuple[float, ...] = (
        -0.5, -0.60, -1.75, 0.30, -0.9, -0.50,
        -0.5, -0.80, -1.75, 0.30, -0.9, -0.50,
    )  # fmt: skip
    q_max: tuple[float, ...] = (
        0.5, 0.80, 0.55, 2.25, 0.7, 0.50,
        0.5, 0.60, 0.55, 2.25, 0.7, 0.50,
    )  # fmt: skip
    damping: float = 1e-9


@dataclass(frozen=True)
class ControllerConfig:
    """The whole controller: its parts (with the paper's equation numbers) and deviations.

    ``dt`` [s]: control period T (paper: 5 ms). ``com_generator``: "com_shifter" (the
    paper's) or "preview" (Kajita's preview control, for the comparison of scenario 2).
    ``fall_tilt`` [rad] and ``fall_com_height`` [m]: beyond these the controller declares
    a fall and stops commanding motion.
    """

    dt: float = 0.005
    p: SaturatedP = field(default_factory=SaturatedP)
    com: ComShifter = field(default_factory=ComShifter)
    rotator: BodyRotator = field(default_factory=BodyRotator)
    modes: ModeMachine = field(default_factory=ModeMachine)
    pdik: Pdik = field(default_factory=Pdik)
    dev: Deviations = field(default_factory=Deviations)
    com_generator: str = "com_shifter"
    preview_n: int = 240
    fall_tilt: float = 0.7
    fall_com_height: float = 0.45

    def __post_init__(self) -> None:
        choices = {
            "com_generator": (self.com_generator, ("com_shifter", "preview")),
            "dev.rotator_zmp": (self.dev.rotator_zmp, ("ct", "measured")),
            "dev.com_velocity_source": (self.dev.com_velocity_source, ("desired", "measured")),
        }
        for name, (value, allowed) in choices.items():
            if value not in allowed:
                raise ConfigError(f"{name} = {value!r}: choose one of {allowed}")
        if not self.com.k_p > self.com.omega**2:
            raise ConfigError(f"com.k_p = {self.com.k_p} must exceed omega^2 = {self.com.omega**2:.2f} (eq. 38)")
        if self.dt <= 0.0 or self.preview_n < 1:
            raise ConfigError("dt must be positive and preview_n at least 1")
        if len(self.pdik.q_min) != 12 or len(self.pdik.q_max) != 12:
            raise ConfigError("pdik.q_min and pdik.q_max need one threshold per leg joint (12)")

    @classmethod
    def paper(cls) -> ControllerConfig:
        """The equations and values as printed in the paper."""
        return cls(dev=Deviations.none())

    @classmethod
    def default(cls) -> ControllerConfig:
        """The project's default: the paper plus the documented deviations."""
        return cls(modes=ModeMachine(lift_height=0.02))

    def with_(self, **changes: object) -> ControllerConfig:
        """A copy with top-level fields replaced (``cfg.with_(com_generator="preview")``)."""
        return replace(self, **changes)

    def with_dev(self, **changes: object) -> ControllerConfig:
        """A copy with deviation fields replaced (``cfg.with_dev(reach_clamp=False)``)."""
        return replace(self, dev=replace(self.dev, **changes))

    @property
    def q_min(self) -> np.ndarray:
        return np.asarray(self.pdik.q_min)

    @property
    def q_max(self) -> np.ndarray:
        return np.asarray(self.pdik.q_max)
