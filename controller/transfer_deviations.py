"""The start of a step: departures from the paper about when D hands over to TL/TR, and
which steps a pointer lowered early or raised at the wrong time still asks for.

Part of :class:`controller.deviations.Deviations` (a base class of it: every field is
``Deviations.<name>``); :meth:`Deviations.none` turns them off with the rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class TransferDeviations:
    """When a transfer may start and which steps are made, each field with its reason.

    ``transfer_settle_speed`` [m/s] (None: off; inf: on, never waiting): in D a raised
    pointer starts its transfer (e_DTL/e_DTR, (14a-b)) only once the commanded COM velocity
    v_Gd of (37) is at most this (paper: at once). Sized by the sole's ZMP room
    (:func:`controller.config.size_rules`): inf on the paper's robot and wherever the sole
    has at least a third of the paper's robot's room; on the G1 (soles 0.058 m wide under a
    0.65 m COM) 0.05 m/s.
    Measured on the G1 (assets/robots/README.md, seed 0 of side_steps_2): the shipped tracks
    raise the next pointer 0.87 s after a landing, while (37) is still carrying the COM from
    the sole that carried it toward the midpoint; the transfer then began with the COM
    moving 0.18 m/s toward the new support sole, (37) saturated toward it and the COM
    reached 0.31 m/s, which a_lim (0.23 m/s^2) could not stop over the sole: the robot fell
    over the new sole's outer edge in the second transfer on every seed of walk_forward_6,
    side_steps_2, turn_in_place_90 and stairs. With it (seeds 0-4, ``scripts/robots_walk.py``)
    side_steps_2 5 of 5 (second lift 0.49-0.71 s after e_DTR; 3 of 5 standing 3 s after the
    track: the support sole tips over in D), turn_in_place_90 1 of 5 (2 of
    5 before ``swing_tilt_first``), walk_forward_6 and stairs still 0 of 5 (what they fall
    of next: the README); before ``swing_tilt_first`` 0.04 m/s: side 4, turn 2 of 5; 0.06 m/s:
    side 5, turn 1 of 5; 0.0496 (sized): 5 and 2.

    ``late_step_tol`` [m]: a pointer raised and lowered again before its foot has left the
    floor cancels the step only where lowered within this of the sole (or turned by as much
    at its tip); farther away it is a late step (paper: no abort; ``abort_transfer`` and
    ``abort_before_liftoff``: a cancel wherever lowered). The transfer completes, and after
    e_TS the sole rises to the heading hold's level (at least 1.5 ``liftoff_clearance``
    above where it lifted off), is held there until within a third of this of its target
    (released at this, landings were up to 3.4 cm off) and lands (``SwingShaper.late``).
    Raised right after a landing across a turn's wide stance, an operator's 0.65 s step
    ended before the 0.78 s transfer and was lost (a square at 0.4 / 0.25 s turning right,
    seed 0). With it the squares at paces no track ships pass 31 of 35 (26), 2 falls (5);
    shipped tracks replay bit for bit (on the humanoids, 7 of 42 that fall either way do
    not); the pointer sweeps (1850 runs) fall twice (0): a foot at the lateral reach steps
    back, lands pitched and rolls in D (README). Once lowered away it stays a late step,
    even where the grounded sole then pivots toward the heading asked (a turn asked with the
    ring alone was cancelled half way). A late step's sole that comes no nearer its target
    by 5 mm in 0.6 s lands where it is (``controller.swing.TARGET_STALL_S``): from a wide
    stance the support leg left the swing sole 1.5-3 cm from a target the workspace allows,
    and it was held up for ever (3 of the 4 steps asked during the other foot's swing with
    the right foot out at 0.28-0.30 m).

    ``pending_step`` (with ``late_step_tol``): a pointer raised while its foot carries the
    robot (the other foot lifting or in the air) and lowered before that foot has landed
    leaves a step pending (``controller.step_asks.PendingSteps``); back in D it starts that
    foot's transfer as a raised pointer would, if lowered more than ``late_step_tol`` from
    its sole (a late step), and is dropped if within it (a cancel). Paper: the support
    foot's pointer is not looked at in single support, so a quick operator's whole gesture,
    made while the other foot was still landing, was lost: the foot stayed and its pointer
    lay 0.3 m ahead of it (tests/test_pending_step.py). With it that step is made after the
    landing, within 2 cm and 0.05 rad (four gestures of 0.45-0.9 s, seeds 0-3; 2.2 cm from a
    wide stance, given up as above). With it on and off the same 147 shipped runs (21 biped
    tracks x seeds 0-4, the humanoids' 42 on seed 0) end in the same final states: their
    operators wait for the robot. The late step's two amendments above changed one of 60
    squares (12 paces x seeds 0-4, ``scripts/turning_pace.py``; right 0.3 / 0.3 seed 3: 31
    of 32 steps and a landing 0.45 rad off before, all 32 within 0.011 rad now, by the stall
    rule) and one humanoid run (the G1's careless_quick_steps falls either way, at 6.43 and
    6.455 s).

    ``late_before_clear`` (with ``late_step_tol``): in single support, a pointer lowered to
    within ``lift_height`` of the level its sole lifted off from, more than
    ``late_step_tol`` from the sole, before the sole has risen ``liftoff_clearance``, makes
    the step a late step too (:func:`controller.step_asks.lowered_early`): the sole rises to
    the hold level and lands once over its target (paper: (17c) brings the sole down with
    the pointer). An operator who raises, carries and lowers in one gesture, without waiting
    for the weight to move (0.2-0.6 s carries, 0.1-0.3 s lowerings), has the pointer down
    0.1-0.4 s after e_TS, while the sole has risen 0.9-2.5 cm of its 3 cm clearance and,
    until clear, hardly moves sideways (``liftoff_clearance``): it was set down on its way,
    24-28 cm from its pointer at the 0.3 m strides. Measured on 18 such runs (a side step
    out by 0-10 cm, then three steps 0.15 m apart, seeds 0-1; tests/test_carry_at_once.py):
    before, 12 landed a foot more than 2 cm from its pointer and 10 more than 10 cm; with it
    4, none more than 3.3 cm (``python scripts/carry_at_once.py``; those overshoot: a sole
    released at its clearance 25 cm from its target catches up at ``v_lim``, which the
    swing's acceleration limit brakes too late), no falls. It changes none of the 105
    shipped biped runs (21 tracks x seeds 0-4: the same final states), one of the humanoids'
    42 (seed 0: the G1's careless_quick_steps, which falls either way) and one of the G1's
    50 careless pointers (16 of 50 pass, 17 without it; the Talos' 36 of 50 either way), and
    of 60 squares (``scripts/turning_pace.py``) 13 end otherwise, with the same 3 falls and
    no worse landing: right 0.3 / 0.3 seed 2 lands its last sole within 0.009 rad of its
    heading (0.35 rad before), 0.45 / 0.15 seed 0 within 1.4 cm (7.7 cm). The pointer sweeps
    (``specs/pointer_box.toml``, ``pointer_limits.toml``, 1850 runs, seeds 0-4), whose
    pointers go below the ground far away, end 782 runs otherwise: 2 falls either way, no
    foot left up, no landing farther by more than 2 mm. Tried beside it and not kept:
    capping the swing sole's approach at what the acceleration limit can stop, sqrt(2 0.75
    swing_acc_max d): the 18 runs within 1.8 cm, but 60 shipped runs moved, scenario 1's
    worst ZMP margin went from -1.5 to -2.6 cm and a square at 0.3 / 0.3 fell (seed 1);
    capped only once the pointer is down, it came too late to change the overshoot. A late
    step also where the pointer is put down more than twice ``late_step_tol`` away after the
    sole rose clear: the 18 within 2.2 cm, but 15 shipped runs moved and square_at_pace seed
    2 fell (docs/pushes-and-turns.md).
    """

    transfer_settle_speed: float | None = math.inf
    late_step_tol: float | None = 0.03
    pending_step: bool = True
    late_before_clear: bool = True
