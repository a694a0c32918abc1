"""The swing sole's landing heading: departures from the paper about when a turning sole lands.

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
    """

    landing_yaw_tol: float | None = 0.04
    landing_yaw_hold_height: float = 0.03
    landing_yaw_stall_s: float = 0.3
