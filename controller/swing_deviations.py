"""The swing sole's attitude and landing heading: departures from the paper about when a turning sole lands.

Part of :class:`controller.deviations.Deviations` (a base class of it: every field is
``Deviations.<name>``); :meth:`Deviations.none` turns them off with the rest.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SwingDeviations:
    """The swing sole's landing heading, each field with its reason.

    ``landing_yaw_tol`` [rad] (None: off): in single support, while the swing sole's
    heading is more than this from the heading of R_S_ref (the pointer's yaw, bounded by
    ``swing_yaw_max``: what (17d) turns it to), its descent stops
    ``landing_yaw_hold_height`` [m] above the ground under the swing target (the support
    sole's level over unknown ground): the downward velocity command of (17c) is at most
    ``landing_approach_gain`` [1/s] times the height above that hold level (10 1/s when the
    approach is off), so it slows to it and stays, and goes on down, as (17c) and the
    landing approach ask, once the heading is within the tolerance (paper: (17c) and (17d)
    are independent, so a sole lowered before it has turned lands short of its heading).
    (17d) turns the sole at no more than ``omega_lim`` (0.8 rad/s): a 60-degree turn takes
    1.3 s, and an operator who carries and turns the ring at once (0.6 s) and lowers it
    right away (0.35 s) landed the soles of turn_at_pace_90 0.28-0.32 rad short (seeds
    0-4; heading 1.42 rad for 1.57), and those of square_at_pace 0.23-0.34 rad short
    (issue 18: a longer square fell). A sole that sags below the hold level (while (17d)
    turns it at omega_lim the low-priority height task was not held: it sank at 9 cm/s
    with v_z = 0 commanded) is brought back up to it, but not before it has risen above it
    since lift-off (a sole lifting off is never pushed up, nor held down). A sole that
    stops turning toward its heading (a joint at its limit) would wait for ever: the hold
    lets go once it has turned less than 0.01 rad toward it in ``landing_yaw_stall_s``
    [s]. 0.04 rad: (17d)'s P gain closes the rest (time constant 1/k_omega, 0.1 s) during
    the last 3 cm of descent. Measured (scripts/turning_pace.py, seeds 0-4): see
    docs/pushes-and-turns.md. A faster turn alone (the swing sole's omega limit at 1.6 or
    2.4 rad/s) also landed turn_at_pace_90 and square_at_pace within 0.01 rad, but a
    faster operator still outruns any limit, and it changes every turning track.

    A sole that has not yet risen to the hold level (the pointer lowered before the sole
    left the ground) is held where it has risen to (paper: no hold): on a square turned at
    0.4 s / 0.25 s (seed 0) the last sole rose 1.6 cm, sagged while (17d) turned it with
    v_z = 0 commanded, and landed 0.18 rad short; held at its highest it lands within 0.013.

    ``swing_tilt_first``: (17d) saturates the swing sole's tilt (x, y) first and gives its
    yaw what is left of omega_lim (:func:`controller.rotations.sat_tilt_first`; paper: (18)
    of the whole vector, keeping its direction). Turning at an operator's pace the yaw error
    is up to 1 rad, k_omega times it many times omega_lim, and the whole vector's saturation
    shrank the tilt correction with it: on a square whose turning steps are carried in
    0.4 s and lowered in 0.25 s (``walk_square(carry=0.4, lower=0.25)``, seed 0) the swing
    sole tilted 0.08 rad in the carry, landed 0.031 rad tilted and in D
    (``grounded_foot_hard``: a grounded sole keeps its attitude) rolled to 0.096 rad with
    the ankle roll at its 150 N m limit; the first straight step after the turn fell (24.1
    s). With it the swing sole stays within 0.02 rad of level. Over squares at other paces
    (docs/pushes-and-turns.md, seeds 0-4) 11 of 25 runs fell before it and the two rules
    beside it, 5 of 35 over seven paces with them (the right turns at 0.3-0.5 s). Of the
    shipped tracks only the turning ones move (turn_in_place_90, turn_at_pace_90,
    square_at_pace, walk_square: the largest landing error 0.1-0.4 cm smaller, the headings
    within 0.001 rad of before).
    """

    swing_tilt_first: bool = True
    landing_yaw_tol: float | None = 0.04
    landing_yaw_hold_height: float = 0.03
    landing_yaw_stall_s: float = 0.3
