"""The catching step of a pushed robot: departures from the paper that let an operator's
step to the footprint the page shows catch a push beyond the double-support limit.

Part of :class:`controller.deviations.Deviations` (a base class of it: every field is
``Deviations.<name>``); :meth:`Deviations.none` turns them off with the rest.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class CatchDeviations:
    """The catching step, each field with its reason (docs/pushes-and-turns.md, measured by
    ``scripts/catching_step_trials.py``: the biped standing, a 0.1 s push at 1.5 s, an
    operator who reacts 0.15 s after the footprint shows and carries the foot to it in 0.2 s).

    ``catch_lift``: in TL/TR, once the estimated capture point ``p_G + v_G / omega`` (v_G the
    estimated COM's rate, as for ``push_velocity_band``) is outside the support polygon of
    both soles (``controller.catching.capture_outside``), e_TS fires at once: the raised foot
    lifts and the other sole, the one the push loads, supports (paper: e_TS waits for the ZMP
    within r_lift of the support sole's centre). Standing, pushed 35-40 N s ahead or back
    (beyond the double-support limit, 29.3 / 28.1 N s), the ZMP sits at the toes (heels) of
    both soles until the fall, so a transfer to a sole's centre never completed: the robot
    fell in TL 0.9 s after the push with the foot never lifted (seeds 0-4, every trial). With
    it the foot lifts 0.01-0.03 s after the operator raises its pointer. Only where the push
    latch of ``push_velocity_band`` is in effect ((37) on its own v_Gd: the paper's robot):
    on the G1 of assets/robots/, which follows the estimated COM's velocity, the capture point
    leaves the soles in the second transfer of walk_forward_6 (a fall the robot takes without
    it too), the foot lifted there and the robot fell in single support instead (at 5.56 s
    instead of 5.39 s), a change no one measured the humanoids for.

    ``catch_swing``: in the swing such a lift starts (a catching step), the lift-off
    clearance (``liftoff_clearance``) is not waited for and unknown ground under the target
    is taken at the support sole's level, so the landing approach (``landing_approach_gain``)
    brings the sole down fast (paper: neither rule; with them the catching sole came down at
    ``unknown_ground_speed``, 0.15 m/s, and its x, y motion stalled once the pointer was
    lowered before the sole had risen 3 cm, while the estimate, the support sole rolled onto
    its toe, put it 1.5-3 cm lower than it was). With both, the operator's step lands 0.50-0.71
    s after the footprint showed, with the capture point 5.6-12.8 cm inside the new stance at
    35 N s (forward 4 of seeds 0-4, the fifth's footprint showed 1.4 s late; back 5 of 5);
    without them no trial landed.

    ``catch_stance``: after the touchdown of a catching step, as long as D lasts, the landed
    sole is the constraint (10) of the Jacobians (12)-(13) (paper: the left sole in D) and
    the other grounded sole, instead of being held still against it, is turned level by
    (17d) with R_S_ref = Rz(its own heading) at gain ``catch_level_gain`` [1/s] (bounded by
    omega_lim), its centre held. The catching step lands with both soles rolled, the rear one
    onto its toe (heel) by 0.08-0.12 rad, the landed one by 0.03-0.05; D held the two still
    against each other and took the rear, rolled one as fixed. Traced (35 N s ahead, seed 0):
    both soles rolled further onto their toes (to 0.20 and 0.15 rad, the centres of pressure
    at the toes) while (37) drove the COM back toward the midpoint; with the heels up the
    ZMP stayed on the toe lines, and when the heels came down, 1.3 s after the touchdown, the
    COM ran back at 1 m/s and the robot fell over the heels (0.9-1.9 s after every
    touchdown). With the rule the robot stands, soles flat (tilt < 0.02 rad), after 9 of the
    10 trials at 35 N s ahead or back (seeds 0-4; the tenth never steps: its footprint shows
    1.4 s late); without it 0 of 10. Both halves are needed (the landed sole the constraint,
    the other held still: 0 of 8; levelling both soles through the torso's rows with the left
    sole the constraint: 1-3 of 6), and r_ref stays the soles' midpoint (held at the capture
    point of the touchdown instead: 9 of 10 as well; held there without the rule: 1 of 6).
    Gain 3 or 4: 8 of 8 (seeds 0, 2-4 each way), 2: 6 of 8, 6: 5 of 8. None of the shipped
    tracks takes a catching step: none changes.
    """

    catch_lift: bool = True
    catch_swing: bool = True
    catch_stance: bool = True
    catch_level_gain: float = 3.0
