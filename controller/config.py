"""Every parameter of the controller in one frozen, documented configuration.

Two presets: :meth:`ControllerConfig.paper` (the equations and values as printed in the
paper) and :meth:`ControllerConfig.default` (the project's default). Every way in which the
default departs from the paper is a named field of :class:`Deviations`, with its reason
(``controller/deviations.py``), so that each one can be switched off alone (the README's
ablation does exactly that).

The field defaults are the values for the paper's 65 kg, 1.62 m robot (the paper's own, and
the deviations' as measured on it). For any robot, :meth:`ControllerConfig.for_robot` sets
every parameter that depends on the robot's size from its :class:`BodyDimensions`, by the
rules of :func:`size_rules`, each with its reason; on the paper's robot they give the field
defaults back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from controller.deviations import Deviations
from controller.errors import ConfigError
from controller.robot import BodyDimensions

G = 9.81  # gravitational acceleration [m/s^2]
PAPER_ZMP_ROOM = 0.12 / 0.765  # the paper's robot's sole half width over its COM height [-]
ROLLING_LACK = 2.0 / 3.0  # lacking more of that room: follow slower in D (Deviations.com_velocity_follow_slower_double)
SETTLE_ROOM = 0.44  # a transfer waits for v_Gd / omega within this share of the sole's half width
ANKLE_ROLL_ROOM = 0.3  # [rad]: an ankle roll threshold below this is spared (Deviations.ankle_roll_relief)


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
    a fall and stops commanding motion. ``robot``: the robot the size-tied parameters were
    set for by :meth:`sized_for` ("": not yet, the field defaults, the paper's robot's).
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
    robot: str = ""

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
        """The equations and values as printed in the paper (its size-tied values are its
        robot's until :meth:`sized_for` sets them for another: the paper ties H_G, L_H,
        L_W, r_lift, the gains and limits of (17)-(18) and (37) to the robot's size)."""
        return cls(dev=Deviations.none())

    @classmethod
    def default(cls) -> ControllerConfig:
        """The project's default: the paper plus the documented deviations."""
        return cls(modes=ModeMachine(lift_height=0.02))

    def sized_for(self, body: BodyDimensions, robot: str) -> ControllerConfig:
        """This configuration with every size-tied parameter set for ``body``, the dimensions
        of ``robot``, by :func:`size_rules` (the deviations' only where they are on: a rule
        switched off, None or 0 as :meth:`Deviations.none` has them, stays off). A configuration
        already sized stays as it is (a recording's, with its ``--set`` changes); one sized for
        another robot is refused."""
        if self.robot:
            if self.robot != robot:
                raise ConfigError(
                    f"this controller configuration was sized for the robot {self.robot!r}, not {robot!r}: "
                    "make one for this robot (ControllerConfig.default() or paper()) and run with it"
                )
            return self
        rules = size_rules(body)
        if self.modes.lift_height == 0.0:  # the paper's e_DT: "z becomes positive", whatever the size
            del rules["parts"]["modes"]["lift_height"]
        rules_dev = rules.pop("dev")
        relief = {k: rules_dev.pop(k) for k in ("zmp_inset", "torso_lean")}  # 0 is the paper's robot's, not off
        dev = {k: v for k, v in rules_dev.items() if getattr(self.dev, k) not in (None, 0.0)}
        if self.dev.ankle_roll_relief:
            dev.update(relief)
        parts = {name: replace(getattr(self, name), **values) for name, values in rules.pop("parts").items()}
        return replace(self, dev=replace(self.dev, **dev), **parts, **rules, robot=robot)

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


# ------------------------------------------------------------------------ size rules
def _thresholds(lower: tuple[float, ...], upper: tuple[float, ...], knee: tuple[int, ...]) -> tuple[tuple, tuple]:
    """Chan-Dubey thresholds of (23) inside each leg joint's range: 0.10 rad inside each end
    (at most a fifth of the half range, for a narrow joint such as a small robot's ankle
    roll), and the knees never below 0.30 rad: the straight knee is the leg Jacobian's
    singularity. On the paper's robot these are the thresholds it was tuned with but for
    the hip pitch (-1.80/0.60 instead of -1.75/0.55) and the knee's top (2.30 instead of
    2.25), ends its walks never reach."""
    q_min, q_max = [], []
    for i, (lo, hi) in enumerate(zip(lower, upper, strict=True)):
        inset = min(0.10, 0.1 * (hi - lo))
        q_min.append(max(lo + inset, 0.30) if i in knee else lo + inset)
        q_max.append(hi - inset)
    return tuple(q_min), tuple(q_max)


def size_rules(b: BodyDimensions) -> dict:
    """The size-tied parameters for the robot of ``b``, as replacements per part.

    The project's values were measured on the paper's robot (COM 0.765 m above the soles,
    legs 0.80 m from hip to ankle, soles 0.30 x 0.24 m, 0.32 m apart, 65 kg). Another robot
    takes each from its own size, by what the parameter is about:
    - lengths of the swing workspace and the reach, the swing's clearances and how far a
      lowered pointer must be from its foot to be a late step follow the leg
      (``b.leg_length``), the keep-apart distance the stance, the rotator's weights the sole;
    - the dynamics follow the COM height: ``omega^2 = g / H_G``, time scale
      ``tau = sqrt(H_G / g)``, velocity scale ``sqrt(g H_G)`` (a Froude scaling: a robot of
      another size walking alike takes its times in proportion to ``tau``); so the gains of
      (17)-(18) are the same multiples of ``1/tau``, ``k_p`` of (37) the same multiple of
      ``omega^2`` (the shape of the CT-ZMP response), and ``a_lim`` saturates the CT-ZMP
      offset ``a_lim / omega^2`` (0.062 m on the paper's robot) at the same fraction of the
      half stance (39 %: the ZMP's first move away from the target, in D, stays inside the
      other sole) and of the sole's half width (52 %: the ZMP that brakes the COM as it
      arrives over the support sole stays inside it), whichever is smaller (the paper:
      "based on ... the robot foot size to ensure that ZMP will not exceed the support
      polygon"; with the stance's alone the G1's 0.05 m wide sole saw the braking ZMP at
      its edge, 0.046 m out, and the robot toppled over it sideways after e_TS);
    - the body rotator's momentum bounds follow ``m g H_G`` (a rate) and
      ``m H_G sqrt(g H_G)`` (a momentum);
    - what follows the joints: the Chan-Dubey thresholds (:func:`_thresholds`) and the
      swing sole's heading bound (the hip yaw's range, at most 0.6 rad: the turns measured
      on the paper's robot were at most that per step);
    - forces (touchdown, landing) stay as they are: they are set by the load cells' noise
      and full scale, which every robot here shares; filter time constants likewise;
    - what follows the sole's ZMP room, its half width over the COM height (in the Froude
      units above, the room the ZMP has for the same motion; 0.157 on the paper's robot):
      the estimated COM velocity that (37) follows (``Deviations.com_velocity_follow_tau``)
      is off with the paper's robot's room or more and follows faster the less room the
      robot has, ``0.18 tau / lack`` with ``lack`` the share of that room it lacks (the COM
      shifter's only: preview control plans v_Gd from its own cart-table state); where it lacks
      more than ``ROLLING_LACK`` (2/3; the smaller humanoid of assets/robots/ lacks 0.72, the
      larger 0.50), three times slower in D (``Deviations.com_velocity_follow_slower_double``:
      there both soles rolled on their edges after a landing and the follow took the rolling
      over; measured on these two robots only, the threshold sits between them), and there a
      transfer waits in D until v_Gd / omega is within ``SETTLE_ROOM`` (0.44) of the sole's half
      width (``Deviations.transfer_settle_speed``, 0.05 m/s on the smaller humanoid: a transfer
      begun while (37) still carried the COM toward the new sole ran it over that sole's edge;
      at 0.04 and 0.06 m/s side steps 4 and 5 of 5, the turn 2 and 1 of 5, against 5 and 2, before
      ``swing_tilt_first``); the
      push it notices (``Deviations.push_velocity_band``) is a velocity, ``0.0913 sqrt(g H_G)``;
    - what follows the ankle roll's Chan-Dubey threshold ``q_roll`` (``Deviations.ankle_roll_relief``):
      the share it lacks of 0.3 rad, ``roll_lack = max(0, 1 - q_roll / 0.3)`` (0 on the paper's
      robot, 0.5 rad, and the larger humanoid of assets/robots/, 0.42; 0.30 on the smaller,
      0.209), sizes the torso's lean, ``0.5 roll_lack`` [rad], and the ZMP reference's inset,
      ``0.6 roll_lack`` of the sole's half width (there 0.15 rad and 5 mm, the values measured
      to lift on seeds 0-4).
    """
    g, h, leg, width = G, b.com_height, b.leg_length, b.stance_width
    w2, tau, speed = g / h, math.sqrt(h / g), math.sqrt(g * h)
    lack = 1.0 - (b.sole_width / 2 / h) / PAPER_ZMP_ROOM
    weight = b.mass * g
    knees = (3, 9)  # the knee is each leg's fourth joint (controller.robot.KNEE)
    q_min, q_max = _thresholds(b.q_lower, b.q_upper, knees)
    roll = min(-q_min[5], q_max[5], -q_min[11], q_max[11])  # the ankle rolls' thresholds [rad]
    roll_lack = max(0.0, 1.0 - roll / ANKLE_ROLL_ROOM)
    return {
        "fall_com_height": 0.588 * h,
        "parts": {
            "p": {"v_lim": 0.3651 * speed, "omega_lim": 0.2234 / tau, "k_v": 2.793 / tau, "k_omega": 2.793 / tau},
            "com": {"h_g": h, "k_p": 3.1193 * w2, "a_lim": min(0.39 * width / 2, 0.52 * b.sole_width / 2) * w2},
            "rotator": {"foot_length": b.sole_length, "foot_width": b.sole_width},
            "modes": {"lift_height": 0.025 * leg, "r_lift": b.sole_width / 2},
            "pdik": {"q_min": q_min, "q_max": q_max},
        },
        "dev": {
            "ankle_height": b.ankle_height,
            "reach_max": 0.925 * leg,
            "reach_lateral": 0.45 * leg,
            "reach_lower_max": 0.125 * leg,
            "reach_lower_rate": 0.07301 * speed,
            "swing_height_max": 0.3125 * leg,
            "swing_height_min": 0.0625 * leg,
            "swing_reach_ahead": 0.5 * leg,
            "swing_reach_behind": 0.375 * leg,
            "feet_min_apart": 0.625 * width,
            "swing_yaw_max": min(b.hip_yaw, 0.6),
            "liftoff_clearance": 0.0375 * leg,
            "late_step_tol": 0.0375 * leg,
            "landing_unlatch_height": 0.0375 * leg,
            "landing_speed": 0.018256 * speed,
            "landing_approach_gain": 2.793 / tau,
            "landing_yaw_hold_height": 0.0375 * leg,
            "landing_yaw_stall_s": 1.0743 * tau,
            "unknown_ground_speed": 0.054767 * speed,
            "unknown_ground_rise": 0.125 * leg,
            "ground_level_rate": 0.07301 * speed,
            "torso_acc_max": 0.15596 / tau**2,
            "rotator_ldot_max": 0.010250 * weight * h,
            "rotator_l_max": 0.0073421 * b.mass * h * speed,
            "rotator_swing_hold_height": 0.05 * leg,
            "rotator_delay": 0.7161 * tau,
            "rotator_swing_delay": 1.7902 * tau,
            "rotator_leak_tau": 1.7902 * tau,
            "com_velocity_follow_tau": 0.18 * tau / lack if lack > 1e-6 else math.inf,
            "com_velocity_follow_slower_double": 3.0 if lack > ROLLING_LACK else 1.0,
            "transfer_settle_speed": SETTLE_ROOM * b.sole_width / 2 / tau if lack > ROLLING_LACK else math.inf,
            "com_rate_tau": 0.07162 * tau,
            "push_velocity_band": 0.0913 * speed,
            "push_follow_tau": 0.3581 * tau,
            "torso_lean": 0.5 * roll_lack,
            "zmp_inset": 0.6 * roll_lack * b.sole_width / 2,
        },
    }
