"""The project's departures from the paper, each a named field with its reason and measurement.

:meth:`Deviations.none` is the paper exactly; :class:`controller.config.ControllerConfig`
holds one instance, and the README's ablation switches each field back alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controller.catch_deviations import CatchDeviations
from controller.rotator_deviations import RotatorDeviations
from controller.swing_deviations import SwingDeviations
from controller.transfer_deviations import TransferDeviations
from controller.workspace_deviations import WorkspaceDeviations


@dataclass(frozen=True)
class Deviations(RotatorDeviations, WorkspaceDeviations, SwingDeviations, TransferDeviations, CatchDeviations):
    """The project's departures from the paper, each with its reason (all off = the paper).
    The body rotator's are in :class:`~controller.rotator_deviations.RotatorDeviations`, the
    swing workspace's in :class:`~controller.workspace_deviations.WorkspaceDeviations`, the
    swing sole's landing heading in :class:`~controller.swing_deviations.SwingDeviations`, the
    step's start (late and pending steps) in :class:`~controller.transfer_deviations.TransferDeviations`, the
    catching step's in :class:`~controller.catch_deviations.CatchDeviations`.

    ``grounded_foot_hard``: in D/TL/TR the grounded "S" foot is a contact: its velocity and
    angular velocity are held at zero in the high-priority task, instead of the low-priority
    v_Sd of (19b) with w_S2 and the attitude P control (17d) toward R_S_ref = I. As printed,
    the competing torso task made the grounded foot slide and the real COM velocity reached
    only about 60 % of the command (feasibility study, 2); and once the robot's heading had
    drifted by a few degrees, (17d) spun the grounded foot at omega_lim and tore the robot
    out of its stance right after a touchdown (measured: careless_quick_steps, seed 2).

    ``torso_weight_single``: ``W_A,3-5`` in SL/SR (paper: eps). With eps the torso drifts
    until the robot falls (feasibility study, 4); 10 keeps it near upright, 100 also
    through the careless-operator tracks.

    ``w_s1``: swing-foot weight in single support (paper 30; None keeps it). Single support
    leaves PDIK six free joint velocities for the eight rows of (19b) (L_G, the torso, the
    swing foot), so the weights decide who gives way. At 100 the lifted foot drifted 3 cm
    toward the support foot in the 0.4 s after e_TS (6 cm for a trailing foot) while the
    COM was still arriving; 300: 1-2 cm, and every shipped landing within 2 cm. 1000 tracks
    tighter still but the fast swings of scenario 4 then throw the ZMP further (RMS 30
    against 27 mm with the rotator off). With the paper's 30 quick steps fall (ablation).

    ``zmp_filter_tau`` [s]: first-order low-pass of the load-cell ZMP used by e_TS and by
    the weights of (39b) (paper: the raw ZMP). One noisy sample fired e_TS early and the
    raw noise doubled the 99th-percentile ZMP error (feasibility study, 6 and second round).

    ``w_l_cap``: upper bound on ``W_A,1-2`` (paper: none); a large error otherwise makes the
    angular-momentum task override the COM-height and foot tasks at once.
    ``w_l_tau`` [s]: first-order low-pass of ``W_A,1-2`` (paper: none). The weight follows
    the measured ZMP, which answers the same control step: a weight that jumps between
    steps makes the commanded momentum jump, which moves the ZMP, which moves the weight,
    and the support leg chattered at the control rate until the robot fell.

    ``touchdown_hysteresis``: e_SDL/e_SDR fire only after the swing sole was unloaded
    (below ``touchdown_arm_n`` for ``touchdown_arm_s``) and then carries more than
    ``touchdown_fire_n`` for ``touchdown_fire_samples`` samples (20 ms: a foot that lands on a
    corner bounces for 10 ms at a few hundred N). The paper only says
    "detected through load cells"; at e_TS the lifting foot still carries 100-185 N.

    ``swing_acc_max`` [m/s^2]: rate limit on the swing-foot velocity command v_Sd in
    single support (paper: none; the pointer is usually already 5-7 cm up at e_TS, so (17c)
    asks for 0.7 m/s in one control step and the reaction threw the ZMP to the toe).

    ``torso_acc_max`` [rad/s^2]: rate limit on the torso's angular velocity command
    omega_Bd of (17b) (paper: none). While the rotator acts the torso pitch is free, and a
    quick step ends with the torso up to 0.13 rad off upright; at touchdown its weight
    returns and (17b) asked for omega_lim at once: the hip pitch commands jumped by
    0.8 rad/s in one control step, both soles unloaded for 5 ms and the worst ZMP margin
    of the shipped tracks over five seeds was -3.7 cm (careless_quick_steps); with 2 it is
    -1.6 cm, and scenario 4 is unchanged.

    ``liftoff_clearance`` [m]: after e_TS the swing foot's horizontal velocity command is
    scaled by how far the foot has risen since, up to this height (paper: none). An operator
    who has already carried the pointer ahead asks (17c) for a mostly horizontal velocity at
    lift; the foot, still carrying 70-130 N, was dragged along the floor and the robot fell
    back onto it (careless_quick_steps, seed 4).

    ``landing_speed`` [m/s]: once the armed swing sole carries more than ``landing_n`` [N]
    (six sigma of the summed cell noise, so noise alone never latches it), its downward
    velocity command is limited to this until the mode changes (paper: the P controller (17c) keeps
    pushing toward the pointer, which is below the ground; the servo integrators wound up
    against the floor in the 20 ms before e_SD and the robot vaulted off its feet).
    ``landing_unlatch_height`` [m]: the latch is released once the sole carries less than
    ``touchdown_arm_n`` again and has risen more than this above where it was latched (a
    bounce is millimetres; paper: no
    latch; without the release a sole that brushed the floor 0.4 m ahead, 89 N, pointer
    (12, 0, 0) m, then lifted and carried back, came down at 0.05 m/s from 7 cm and had not
    landed 1.4 s after the pointer was lowered).

    ``landing_approach_gain`` [1/s]: in single support the swing sole descends at most at
    ``landing_speed + gain * h``, with h its height above the support sole (paper: (17c)
    alone, which drives a sole toward a pointer 3 cm below the floor at 0.3 m/s on
    contact: impacts up to 1250 N that unloaded both soles for 10 ms and put the
    load-cell ZMP on the stance heel; with 10 the landing sole carries at most 280 N
    before e_SD, for touchdowns 0.06 s later). Above 10 cm the foot moves as (17c) asks.
    It needs ``landing_speed`` (its end speed), and it takes the ground as flat: a foot
    stepping onto a block meets it faster, one stepping down is slowed early.

    ``r_lift_from_stance``: ``r_lift = min(L_W/2, r_lift_fraction * d)`` with ``d`` the
    distance from the midpoint of the feet to the support sole, instead of the fixed 0.12 m.
    The paper's rule is that r is inside the support foot at lift; its 0.12 m equals both
    L_W/2 and 0.57 d at its 0.42 m stance, and at a narrower stance a fixed 0.12 m fires
    while the COM has barely moved.

    ``turning``: the references of (17b) and (17d) turn about z (paper: R_B_ref = R_S_ref = I,
    so every step keeps the heading the robot started with and it can never round a
    corner). In single support the swing sole's R_S_ref is ``Rz(yaw)`` with the pointer's
    yaw (without one, the heading last asked for that foot, or the one it had after the
    reset, so a track without yaw keeps every heading), bounded to ``swing_yaw_max`` [rad]
    either side of the support sole's heading. The torso's R_B_ref is ``Rz`` of the mean
    of the two soles' measured headings: constant in double support, so the torso turns
    after a turning step lands, and following the swing sole as it turns in single
    support, so that each hip yaw joint takes about half of the feet's relative yaw
    instead of all of it. The keep-apart rule, the sideways reach and the swing workspace
    are measured in the support sole's frame, and keep-apart allows for the turned swing
    sole's footprint. Without it turn_in_place_90 turns nothing (heading 0).
    ``swing_yaw_max`` 0.6 rad: the hip yaw joints' range is +-0.6 rad with Chan-Dubey
    thresholds of (23) at +-0.5 rad; with the torso at the mean heading each hip takes half
    of the relative yaw, and the 30-degree steps of turn_in_place_90 peak at 0.33 rad.

    ``ground_map``: the ground under each sole is estimated from where it landed (leg
    odometry): the controller keeps the footprints the soles have stood on (centre, level,
    heading; ``ground_known_margin`` [m] around each counts as the same ground), and the
    reach rule and the landing approach take the ground under the swing target from them
    (paper: no ground model; before this rule both took the support sole's level, so a
    foot stepping onto an 8 cm tread met it at 0.85 m/s and one stepping down was slowed
    8 cm too early). Over ground no sole has stood on, the swing sole descends no faster than
    ``unknown_ground_speed`` [m/s] until the load cells report touchdown, and the reach
    rule keeps the support sole's level; higher than ``unknown_ground_rise`` [m] above the
    support sole (a step up is not expected higher) the landing approach's faster limit
    applies, measured from there (at 0.15 m/s from any height, a pointer carried from 0.25 m
    up ahead to behind the body left the sole too high behind it and the robot fell:
    careless_high_pointer, seeds 1 and 4). The swing workspace's height bound is then never
    below the swing sole's lift-off level plus ``swing_height_min``: stepping down stairs the
    trailing sole stands 8 cm above the support sole and 0.35 m behind it, where the bound
    (0.05 m above the support sole) pushed it into its tread after e_TS and the robot fell.
    ``com_height_follows_ground``: the reference COM height of (15b) is ``h_g`` above a
    level that moves at no more than ``ground_level_rate`` [m/s] toward, in single support,
    the support sole's level or the one the swing sole lifted off from if that is higher,
    and in D, TL and TR the level it had, kept within the two soles' levels (paper: ``h_g``
    above z = 0, so on a 0.24 m landing the knees would have to bend by 0.24 m more).
    Stepping down, the trailing sole stands a tread higher and 0.35 m behind: a COM
    lowered to the mean of the soles in D, or to the support sole in single support, put
    the trailing ankle at its Chan-Dubey threshold (-0.91 rad pitch) while it lifted and the
    robot fell (seed 0, on the first step down); kept at the upper tread's level until the
    trailing sole has come down, the course is walked on seeds 0-4 with the ankle at
    -0.90 to -0.91 rad (joint range -1.0). Stepping up, the level follows the upper sole
    only once the trailing one has lifted, so the trailing leg is not stretched.

    ``limit_weight_outside``: Chan-Dubey weight for a joint beyond its threshold and moving
    further out (paper: 1, which frees a joint exactly when it should be held).
    ``limit_weight_max``: cap on (23), which is infinite at the threshold.

    ``abort_transfer``: in TL/TR, lowering the raised pointer again returns to D (paper: the
    transfer always completes). The foot is still on the ground, so the operator can undo.

    ``abort_before_liftoff``: in SL/SR, lowering the swing pointer again returns to D
    ("abort") while the swing sole has not left the floor: its touchdown detector has not
    armed (it was never unloaded for ``touchdown_arm_s``) and it carries more than
    ``touchdown_fire_n`` (paper: the lift always completes). Without it a pointer lowered
    0.03 s after e_TS (on its way back down to -0.03 m) left the sole on the floor with
    200-240 N on it: e_SD needs an armed detector, which needs an unloaded sole, so the
    robot stayed in SR with the swing foot pushed into the floor and the torso pitching
    back (24 degrees after 1.2 s) until the track ended (pointer (1.32, -1.27, -0.15) m left,
    seed 0). It is ``abort_transfer`` one mode later: the foot is still down, so it counts
    as landed where it stands (its heading and footprint). Only with
    ``touchdown_hysteresis`` (without it the detector is armed from the start).

    ``lift_capture_point``: e_TS (14e) also asks the capture point ``xi = p_G + v_Gd /
    omega`` to be within ``r_lift`` of ``r_ref`` (paper: the ZMP alone). From rest the
    ZMP test implies it: under (37)-(38) the capture point error decays at the ZMP's rate and
    is 1/(1 + k_p / omega^2) = 0.24 of its error (and 0.7-1.5 cm when the ZMP test fires, the
    shifter saturating). A transfer asked while the COM still moves (a step right after a
    long one lands) meets the ZMP radius with the COM moving away: pointer (12, 100, 0) m
    left, seed 0, landed 0.42 m ahead, e_DTR fired 0.44 s later while the COM was still
    crossing from the right sole at 0.48 m/s, e_TS the next tick with the capture point
    0.23 m from the right sole (its toe is 0.15 m ahead of its centre): the lifted foot had
    to come down again, e_SDR and e_DTR fired together and the robot fell in D at 7.9 s.

    ``lift_capture_toward_swing``: with ``lift_capture_point``, e_TS also waits while that
    capture point lies more than this share of ``r_lift`` past r_ref toward the foot to be
    lifted (None: off; paper: the ZMP alone). A foot raised right after the other landed,
    while D's reference still drew the COM toward the midpoint, met both radii with the COM
    moving toward the lifted foot: on a square turned at an operator's pace
    (``walk_square(carry=0.3, lower=0.3)``, seed 3, the first straight step after the
    second turn) e_TS fired 0.005 s into TL with the COM 0.02 m past the sole's centre at
    0.20 m/s and the capture point 0.07 m past it (r_lift 0.093 at the turn's 0.41 m
    stance); the ZMP went to the sole's inner edge, the sole rolled onto it, the COM came
    back at 0.18 m/s, ran past the outer edge and the robot fell at 46.1 s. With it that
    run walks its square. The capture point of a transfer from rest lies on the support
    sole's far side, so no shipped track waits (the final states of the 18 shipped tracks
    of the three robots unchanged); bounding the whole error instead (a capture radius of
    half r_lift) made the larger humanoid fall in walk_forward_6.

    ``com_velocity_source``: the COM velocity in (37): "measured" (kinematics and joint
    encoder differences, low-passed with ``com_velocity_tau``) or "desired" (the shifter's
    own integrated v_Gd). The paper writes the actual ``p_dot_G``.

    ``com_velocity_follow_tau`` [s]: where finite, (37) damps the velocity of the estimated
    COM (its rate, low-passed with ``com_rate_tau`` [s]) and the commanded v_Gd follows that
    velocity with this time constant (paper: the actual p_dot_G, without the follow; inf:
    "desired" alone, the paper's robot's tuning). The COM estimate takes the base attitude
    from the IMU, so it moves when the soles roll on an edge; the encoder velocity of (12)
    and v_Gd do not. On soles with less ZMP room than the paper's robot's (half width over
    COM height: 0.157 on the paper's robot, about half and a quarter of it on the two
    humanoids of assets/robots/) the 1-2 cm
    ZMP errors of a transfer put a sole on its edge: both feet rolled together (the legs a
    parallelogram: 0.02-0.15 rad), the real COM ran 0.04-0.3 m/s off v_Gd while (37),
    damping v_Gd, saw nothing. On the soles with half the room (their own contact, MuJoCo
    priority 1) and this off (inf), walk_forward_6 fell on seeds 0-4 after 1-4 steps;
    following at 0.1 s it walks them all, landings within 1.1 cm (side_steps_2 walks either
    way; turn_in_place_90 and stairs fall either way: assets/robots/README.md, measured by
    ``scripts/robots_walk.py --set com_velocity_follow_tau=inf``). Measured before, on
    contacts mixed with the floor's: the follow needs the damping of the estimated velocity
    with it (damping the followed v_Gd alone: the turn fell on seed 0) and vice versa (the
    estimated velocity alone, not followed: fell at the first lift, 3.3 s). Sized by the
    ZMP room the robot lacks against the paper's robot (:func:`controller.config.size_rules`):
    off (inf) on the paper's robot, where it changes little and the tuned "desired" stays
    (with it, stairs seed 0 landed up to 2.8 cm off instead of 1.8). (37)'s only, never with
    preview control (``Controller``): that integrates v_Gd from its own cart-table state,
    which the follow moved v_Gd off unseen and nothing brought back. Followed, preview control
    (N = 240) fell in scenario 2 on both humanoids, never lifting: on the larger the v_Gd it
    commanded ran 0.05 m/s backward from D on and 0.1-0.3 m/s sideways past its own plan (0.01
    m/s at the sole), the COM went 9 cm back to the heel's edge while the ZMP error stayed
    0.07-0.12 m against r_lift = 0.038 m; without it both lift 1.265-1.30 s (seeds 0-4; the
    FIFO's N T = 1.2 s and the ramp), as the paper's robot does (1.235 s).

    ``com_velocity_follow_slower_double``: in D the follow of ``com_velocity_follow_tau`` has
    this many times its time constant (paper: no follow; 1: the same in every mode). On the
    smaller humanoid of assets/robots/ the robot fell in D 2.3-2.6 s after every landing
    (lift_hold_right with 6 s more of standing: 0 of seeds 0-4), never standing alone. Traced
    (MuJoCo, seed 0): r_ref of D at the midpoint, (37) accelerated the COM from the landed-on
    sole at a_lim; from the midpoint on both soles' lateral centres of pressure sat at their
    edges (2.9 cm of 2.9), both soles rolled together (0.02-0.04 rad/s) and the real COM ran
    10-15 % faster than v_Gd and the encoders' velocity of (12) (the joints tracked their
    commands). Followed at 0.065 s, v_Gd took that velocity over and cancelled the braking of
    (37): asked to brake at a_lim = 0.23 m/s^2 with the CT-ZMP 1.5-2 cm beyond the COM, the COM
    crossed the midpoint at 0.16 m/s and kept accelerating (0.16 -> 0.21 m/s) past the other
    sole's centre until it tipped over its outer edge. Followed 3 times slower in D (0.195 s
    instead of 0.065 s): lift_hold_right + 12 s of standing 5 of 5 (0.13 s and 0.5 s also 5 of
    5; v_Gd not following in D at all (inf): 4 of 5, one fall after 13.8 s; r_ref of D
    approaching the midpoint at 0.03 m/s instead: 5 of 5, at 0.05 m/s 4 of 5). It does not make
    that robot's next transfer stand (assets/robots/README.md). Sized by the ZMP room
    (:func:`controller.config.size_rules`): only where the robot lacks more than two thirds of
    the paper's robot's room; the larger humanoid (it lacks half) stands and walks without it,
    and at 3 times its own follow (0.3 s) its walk_forward_6 fell on 1 of seeds 0-2.

    ``ankle_roll_relief``: where the ankle roll's range is narrow, the support ankle is
    spared in the transfer and single support by ``zmp_inset`` [m] (r_ref of (15a) in
    TL/TR/SL/SR is the support sole's centre moved that far toward the other sole) and
    ``torso_lean`` [rad] (R_B_ref of (17b) tipped toward the sole the COM moves onto, by
    ``torso_lean`` times the COM's place between the sole centres, -1 .. 1:
    :func:`controller.lean.lean_rotation`, continuous through every mode change; paper:
    r_ref the sole centre, R_B_ref upright). Both are sized by the ankle roll's Chan-Dubey
    threshold (:func:`controller.config.size_rules`): 0 where it is 0.3 rad or more (the
    paper's robot's 0.5, the larger humanoid's of assets/robots/ 0.42), so nothing changes
    there. With the base upright the COM over a sole asks the ankle roll for about atan(hip
    roll axis to the base's centre / leg): on the smaller humanoid of assets/robots/ (0.116
    m, threshold 0.209 of +-0.2618 rad) 0.21-0.24 rad in single support, the foot then
    rolled onto its outer edge at the joint's end and the robot fell over it after the
    touchdown (lift_hold_right: 3 of 5 seeds without either; the inset alone 0.005 m: 5 of
    5; the lean alone 0.15 rad: 3 of 5; both: 5 of 5, landings within 0.1 cm). The lean
    moves the upper body's weight over the support sole and the support hip toward the
    base's centre; the inset keeps the COM 5 mm inside the sole's centre (of 29 mm of room).
    Neither makes that robot's second transfer (a step onto the landed sole) stand:
    walk_forward_6 and side_steps_2 still fall there (assets/robots/README.md).

    ``push_velocity_band`` [m/s]: where (37) runs on its own v_Gd (the follow above off), a
    push is noticed: once the estimated COM's velocity (its rate, as for the follow) leaves
    v_Gd by more than this, (37) damps that velocity and v_Gd follows it with
    ``push_follow_tau`` [s], until the two agree within a fifth of the band
    (:class:`controller.com_velocity.PushLatch`; paper: the actual p_dot_G always; None:
    never). A push changes the COM's velocity and not v_Gd, so (37) saw only the COM's
    position move: it drove the ZMP to the toe, then swung the COM back through the heel at
    0.4 m/s, and the paper's robot fell backward a second after a 19 N s push forward
    (docs/pushes-and-turns.md). With the band (0.25 m/s there, ``0.0913 sqrt(g H_G)``) the
    largest 0.1 s push withstood standing went from 18.8 to 28.9 N s forward and back, 39.8
    to 60.9 left and 39.1 to 63.3 right (seed 0; ``biped-teleop push-limits``), about where
    the capture point reaches the soles' edge; 25 N s forward or back and 55 N s left
    thrown without it and withstood with it on seeds 0-4. Sized above what the shipped
    tracks ask: their largest gap, seeds 0-4, is 0.21 m/s (careless_quick_steps), median
    0.02, so none of them changes. 0.3 m/s noticed a 21.9 N s push, too late. Not with
    preview control, which plans from its own state: fed the followed velocity it withstood
    less (22.3 instead of 34.8 N s forward, 33.6 instead of 66.0 right).
    """

    grounded_foot_hard: bool = True
    torso_weight_single: float | None = 100.0
    w_s1: float | None = 300.0
    zmp_filter_tau: float = 0.03
    w_l_cap: float | None = 200.0
    w_l_tau: float = 0.1
    touchdown_hysteresis: bool = True
    touchdown_arm_n: float = 30.0
    touchdown_arm_s: float = 0.1
    touchdown_fire_n: float = 100.0
    touchdown_fire_samples: int = 4
    swing_acc_max: float | None = 4.0
    torso_acc_max: float | None = 2.0
    liftoff_clearance: float | None = 0.03
    landing_speed: float | None = 0.05
    landing_n: float = 60.0
    landing_unlatch_height: float | None = 0.03
    landing_approach_gain: float | None = 10.0
    r_lift_from_stance: bool = True
    r_lift_fraction: float = 0.45
    turning: bool = True
    swing_yaw_max: float = 0.6
    ground_map: bool = True
    ground_known_margin: float = 0.02
    unknown_ground_speed: float = 0.15
    unknown_ground_rise: float = 0.10
    com_height_follows_ground: bool = True
    ground_level_rate: float = 0.2
    limit_weight_outside: float = 1e4
    limit_weight_max: float = 1e4
    abort_transfer: bool = True
    abort_before_liftoff: bool = True
    lift_capture_point: bool = True
    lift_capture_toward_swing: float | None = 0.5
    com_velocity_source: str = "desired"
    com_velocity_tau: float = 0.01
    com_velocity_follow_tau: float | None = math.inf
    com_rate_tau: float = 0.02
    com_velocity_follow_slower_double: float = 1.0
    push_velocity_band: float | None = 0.25
    push_follow_tau: float = 0.1
    ankle_roll_relief: bool = True
    zmp_inset: float = 0.0
    torso_lean: float = 0.0

    @classmethod
    def none(cls) -> Deviations:
        """The paper exactly: every deviation off."""
        return cls(
            grounded_foot_hard=False,
            torso_weight_single=None,
            w_s1=None,
            zmp_filter_tau=0.0,
            w_l_cap=None,
            w_l_tau=0.0,
            touchdown_hysteresis=False,
            landing_speed=None,
            landing_approach_gain=None,
            swing_acc_max=None,
            torso_acc_max=None,
            liftoff_clearance=None,
            r_lift_from_stance=False,
            rotator_zmp="ct",
            rotator_ldot_max=None,
            rotator_l_max=None,
            rotator_leak_tau=None,
            rotator_delay=0.0,
            rotator_unsaturated_only=False,
            rotator_w_l_floor=None,
            rotator_torso_pitch_weight=None,
            rotator_swing_weight=None,
            rotator_pitch_free_tilt=None,
            reach_clamp=False,
            swing_height_max=None,
            feet_min_apart=0.0,
            keep_apart_after_workspace=False,
            turning=False,
            ground_map=False,
            com_height_follows_ground=False,
            limit_weight_outside=1.0,
            limit_weight_max=math.inf,
            abort_transfer=False,
            abort_before_liftoff=False,
            late_step_tol=None,
            pending_step=False,
            late_before_clear=False,
            lift_capture_point=False,
            lift_capture_toward_swing=None,
            com_velocity_follow_tau=None,
            push_velocity_band=None,
            catch_lift=False,
            catch_swing=False,
            catch_stance=False,
            ankle_roll_relief=False,
            landing_yaw_tol=None,
            swing_tilt_first=False,
            transfer_settle_speed=None,
        )
