"""The project's departures from the paper, each a named field with its reason and measurement.

:meth:`Deviations.none` is the paper exactly; :class:`controller.config.ControllerConfig`
holds one instance, and the README's ablation switches each field back alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Deviations:
    """The project's departures from the paper, each with its reason (all off = the paper).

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

    ``rotator_zmp``: which ZMP error drives (39a): "ct" (the paper's CT-ZMP, which is only
    the COM shifter's own transient and vanishes once it settles) or "measured" (the
    load-cell ZMP, so the rotator acts on the real errors caused by the swing leg).
    ``rotator_gain`` scales (39a); ``rotator_ldot_max`` [N m] and ``rotator_l_max``
    [kg m^2/s] bound the rate and the integrated momentum (before the swing foot yielded,
    0.5 gave 0.55 of the "off" error along x in scenario 4, 1.0 gave 0.50, 1.5 no more;
    before the landing fixes 1.0 made quick steps fall on 1-2 of 5 seeds, now on none);
    ``rotator_leak_tau`` [s] lets L_Gd decay toward zero (39c only zeroes the rate, so an
    accumulated L_Gd stays forever);
    ``rotator_delay`` [s] after e_TS before it integrates (the shifter's own transient);
    ``rotator_unsaturated_only``: no integration while the COM shifter's output is at
    a_lim: right after a transfer from the far foot the saturated shifter's CT-ZMP error
    made (39a) drive L_Gd to its bound in 0.1 s and the support foot rose off the floor
    (careless_quick_steps: 3 of 5 seeds fell with it, 0 of 5 without any rate).

    ``rotator_w_l_floor``: while the enabled rotator integrates (SL/SR after
    ``rotator_delay``), ``W_A,1-2`` of (39b) is at least this (roll L_x, pitch L_y) (paper:
    the (39b) weight alone, ``w_L e^2/L^2``, about 0.3-2 for the 1-2 cm errors of a fast
    swing, against 100 for the torso: the L task of PDIK (19b) was hardly realised, so the
    swing leg's own momentum went straight into the ZMP through the L_dot term of (2) and
    the rotator on or off made no difference). With a floor the PDIK holds L_G near L_Gd
    and the torso counter-rotates against the swing leg. Larger floors lose: above about
    10 the L task competes with the swing foot (foot trajectories differ) and the torso
    rotation pushes the leg joints onto their Chan-Dubey thresholds (23).
    ``rotator_torso_pitch_weight``: ``W_A,4`` (torso pitch) while the rotator integrates,
    instead of ``torso_weight_single`` (paper: eps, (39b)): the pitch is left free as in the
    paper so the torso can counter-rotate against a fore-aft swing. Roll and yaw keep
    ``torso_weight_single``: a free roll drifted by 0.2-0.3 rad after the lift transient
    and put the hip-roll joints on their thresholds, which made a sideways swing worse.
    ``rotator_swing_weight``: ``W_A,6-7`` (the swing foot's x and y rows) while the rotator
    integrates, from ``rotator_swing_delay`` [s] after e_TS, instead of ``w_s1`` (paper: its
    w_S1 = 30 throughout). At 300 the swing foot took all the free motion of PDIK and the
    momentum task that the rotator drives was hardly realised (scenario 4, 5 seeds: 0.50 /
    0.84 of the "off" error along x / y). Along x the free torso pitch realises L_y, so the
    fore-aft rows need to yield less than the sideways ones, where the torso's roll is held:
    (150, 70) gives 0.45 / 0.44 with the feet within 1.7 / 0.8 cm RMS of the "off" run;
    (100, 100) 0.42 / 0.55; (150, 50) 0.45 / 0.39 but landings up to 1.9 cm off; below 100
    the fore-aft swing differs by more than 2 cm. Not in the first 0.5 s: the COM is still
    arriving, and a foot lifted behind the body drifted 5.7 cm instead of 2.6.
    ``rotator_swing_hold_height`` [m]: within this height above the ground under the swing
    target (``ground_map``; over unknown ground, the support sole's level) the swing foot
    stops yielding, its x, y weights returning linearly to ``w_S1`` as it comes down (None:
    it yields until touchdown). Over unknown ground the sole comes down its last 7 cm at
    ``unknown_ground_speed``, 0.27 s longer in single support, and a yielding sole drifted
    up to 1.3 cm sideways meanwhile: landings 1.67 cm off (walk_forward_6, seed 4) and
    1.81 cm (careless_quick_steps, seed 1). Held, the worst landing of seeds 0-4 over the
    shipped tracks other than stairs, walk_square and careless_out_of_reach (short by design)
    is 1.11 cm (walk_forward_6: the rest is leg odometry, 1.1 cm over six steps).
    0.05 m also holds the landings, but walk_square seed 4 fell (e_TS at once after e_DTR
    on step 28, as 0.03 m and 0.06 m did); 0.04 m walks it on seeds 0-4.
    ``rotator_pitch_free_tilt`` [rad]: from this tilt of the torso on, the free pitch of
    ``rotator_torso_pitch_weight`` returns to ``torso_weight_single``, linearly over
    ``rotator_pitch_free_band`` [rad] (paper: W_A,4 = eps whatever the tilt). A sole held
    behind and up (careless_high_pointer: 0.2 m behind, 0.11 m up, then brought forward)
    puts the swing ankle on its dorsiflexion threshold (-0.91 rad) and PDIK used the free
    pitch instead: the torso folded forward to 0.63-0.71 rad on seeds 0-4 (fall limit 0.7;
    seed 4 fell, and reached 0.70 before issue 11's rules too); with 0.5 it peaks at 0.51 on
    each seed. Pointers far ahead and up ((100, 0, 12) m and the like) and one held 0.46 m
    out and 0.15 m up fell the same way and stand now. Scenario 4's counter-rotation peaks at
    0.36-0.46 rad and is untouched.
    None of these options applies with the rotator disabled ("off" of scenario 4: (39b)
    always).

    ``reach_clamp``: the swing-foot target is clamped to ``reach_max`` [m] from the swing
    hip (``reach_lateral`` [m] sideways, the hip's abduction), kept out of the support
    sole's footprint, and never crosses to the support foot's side; while beyond reach with
    the pointer below the foot the COM height target is lowered at
    ``reach_lower_rate`` [m/s] by at most ``reach_lower_max`` [m] so that the foot can
    still land, and restored in double support (paper: no rule; the foot hovers with a
    straight knee and the robot can be pulled over). Reach is judged where the pointer
    meets the support sole's level: judged at the pointer itself, 3 cm under the floor,
    every 0.2 m step lowered the COM by 4 cm before touchdown; raising it again in D lifted
    the landed foot 5-8 mm off the floor for 0.4 s, the robot stood on one sole that rocked
    and slid 4 mm a step, and leg odometry carried that into the next landing (walk: 2.3 cm
    off after six steps; 1.0 cm now, seed 0). ``reach_lateral`` 0.36 m: at 0.32 the
    side steps of 0.1 m (a 0.42 m stance) landed 2.4 cm inside their pointers; the hip-roll
    thresholds of (23) still bound the abduction. The feet now follow the pointers to the
    side, which also makes the sideways swing of scenario 4 a larger disturbance (RMS
    error with the rotator off 12.7 mm at 0.32 and w_s1 100, 23.5 mm now, seed 0).

    ``swing_height_max`` [m], ``swing_height_back_slope`` [m/m], ``swing_height_min`` [m]:
    the swing workspace's height. In single support the swing target is at most
    ``swing_height_max`` above the support sole when it is level with or ahead of it (along
    the support sole's heading), and behind it that bound falls by ``swing_height_back_slope``
    per metre, to no less than ``swing_height_min`` (paper: no rule; the reach clamp alone let
    the foot go up to the hip's height plus the reach). Measured (seed 0, right pointer moved
    there in 1 s and held 3 s): ahead, a sole held 0.30 m up stands (at 0, 0.30 and 0.45 m
    ahead) and 0.37 m up at 0.3 m ahead falls in 2 s, as do 0.57 m at 0.4 m ahead and a
    pointer 1.5 m up; behind, the flat sole needs more ankle dorsiflexion than the leg has
    and the torso pitches over: 0.19 m up at 0.2 m behind and 0.27 m at 0.15 m behind fall,
    0.11 m at 0.3 m behind stands; the bound 0.30 + 1.0 x (0.15 at 0.15 m behind, 0.10 at
    0.2 m) keeps the 0.07 m lift of a trailing foot 0.2 m behind (walk_forward_6) and the
    0.15 m of scenario 1's trailing foot 0.14 m behind. ``swing_reach_ahead`` and
    ``swing_reach_behind`` [m] bound the target's offset along the support sole's heading:
    the reach clamp is judged from the swing hip, which moves with the torso, so a pointer
    far ahead and up ((2, 0, 0.5) m) pulled the foot from 0.56 to 0.65 m ahead as the torso
    pitched back, which let it go further, and the robot fell after 3 s; 0.53 m ahead at
    0.3 m up holds (torso tilt at most 0.30 rad over 5 s). Landing spots within reach are
    never that far. Behind: 0.30 m, but never ahead of where the sole lifted off
    (``swing_reach_behind_liftoff``: the stairs' trailing sole lifts 0.35 m behind, and a
    bound ahead of it dragged its toe into the riser, 127 contact-steps over seeds 0-4). At
    0.50 m, pointers swept far behind ((-37.5, 0, 0), (-100, 0, 0), (-37.5, -37.5, 0) m)
    put the sole 0.37-0.5 m behind, the torso pitched to 0.45-0.47 rad by touchdown and the
    robot fell from that stance in D or on the way back (property-test sweep, seed 0).
    ``feet_min_apart`` [m]: ahead of or behind the support sole the swing
    target still keeps this far to its own side (the keep-apart rule of ``reach_clamp``
    alone let it go onto the support sole's line: a left pointer sent far behind and to the
    right, (-37.5, -100, 0) m, landed the foot straight behind the right one and the robot
    fell from that stance on the way back). 0.20 m (was 0.12): pointers sent far ahead and
    across ((1.0, 0.5, 0) m right, (12, -37.5, -37.5) m left) landed the sole 0.4 m ahead and
    0.12 m beside the other one, and the robot fell on the way back (7.0-7.4 s, seed 0;
    (1.0, 0.5, 0) also before issue 11). 0.20 m is below every shipped track's stance.
    ``swing_reach_out`` [m]: the target's offset across the support sole toward its own side
    is at most this (the reach clamp's 0.36 m from the hip let a left sole be held 0.46 m out
    from the right one, 0.10-0.15 m up: the hip and ankle roll joints sat on their
    Chan-Dubey thresholds (0.5 / -0.5 rad), the foot stayed 7 cm short and PDIK rolled the
    torso over by 40 degrees in 3 s, seed 0; found by the property test once the code's new
    constants changed what hypothesis draws; at 0.42 m a pointer held at 0.26 m stood at 0.05-0.25 m
    up, one dragged from 0.30 m onto that bound did not). ``swing_reach_out_raised`` [m]: the
    same bound from 2 ``swing_height_min`` (0.10 m) above the support sole up, linearly
    between: 0.36 m held every case above; 0.42 m near the ground keeps the side_steps
    stance. Both None (off) by default: with (0.42, 0.36) the sideways swing of scenario 4
    (0.44 m out, 0.08 m up) is clamped, its "rotator off" RMS error drops from 24 to 13 mm
    and the rotator's ratio from 0.46 to 0.64 (seeds 0-2), so the scenario no longer shows
    the paper's effect; a bound that keeps both is not found yet. Only with ``reach_clamp``.

    ``keep_apart_after_workspace``: the keep-apart rule (``feet_min_apart``) is applied again
    after the swing workspace has clamped the target (paper: no rule; before it, keep-apart
    ran first only). Keep-apart allows ``feet_min_apart`` beside the support sole only far
    ahead or behind it, and the workspace then moved the target along the support sole's
    heading back into the band beside it, where the soles need ``width + gap`` (0.26 m): a
    left pointer far behind and across ((-1.13, -1.27, 0.01) m, seed 0) was clamped to
    0.30 m behind and 0.20 m beside the right sole, the soles' boxes overlapped by 3 cm each
    way, the left sole landed on the right one's heel (0.03 m up, measured in the
    simulation) and tipped it over 13 degrees in D; the robot fell at 5.1 s. Only when the
    workspace acted, so every track whose targets stay inside it is unchanged.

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

    ``com_velocity_source``: the COM velocity in (37): "measured" (kinematics and joint
    encoder differences, low-passed with ``com_velocity_tau``) or "desired" (the shifter's
    own integrated v_Gd). The paper writes the actual ``p_dot_G``.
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
    rotator_zmp: str = "ct"
    rotator_gain: float = 1.0
    rotator_ldot_max: float | None = 5.0
    rotator_l_max: float | None = 1.0
    rotator_leak_tau: float | None = 0.5
    rotator_delay: float = 0.2
    rotator_unsaturated_only: bool = True
    rotator_w_l_floor: tuple[float, float] | None = (5.0, 3.0)
    rotator_torso_pitch_weight: float | None = 0.001
    rotator_swing_weight: tuple[float, float] | None = (150.0, 70.0)
    rotator_pitch_free_tilt: float | None = 0.5
    rotator_pitch_free_band: float = 0.1
    rotator_swing_delay: float = 0.5
    rotator_swing_hold_height: float | None = 0.04
    reach_clamp: bool = True
    reach_max: float = 0.74
    reach_lateral: float = 0.36
    reach_lower_rate: float = 0.2
    reach_lower_max: float = 0.10
    swing_height_max: float | None = 0.25
    swing_height_back_slope: float = 0.7
    swing_height_min: float = 0.05
    swing_reach_ahead: float = 0.40
    swing_reach_behind: float = 0.30
    swing_reach_behind_liftoff: bool = True
    swing_reach_out: float | None = None
    swing_reach_out_raised: float | None = None
    feet_min_apart: float = 0.20
    keep_apart_after_workspace: bool = True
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
    com_velocity_source: str = "desired"
    com_velocity_tau: float = 0.01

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
            lift_capture_point=False,
        )
