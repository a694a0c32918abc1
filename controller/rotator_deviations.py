"""The body rotator's departures from the paper (eq. 39).

Part of :class:`controller.deviations.Deviations` (a base class of it: every field is
``Deviations.<name>`` as before); :meth:`Deviations.none` turns them off with the rest.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RotatorDeviations:
    """The body rotator's departures from the paper (eq. 39), each with its reason.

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
    """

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
