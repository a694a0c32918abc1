"""The swing workspace's departures from the paper: reach, height, extent and the other foot.

Part of :class:`controller.deviations.Deviations` (a base class of it: every field is
``Deviations.<name>`` as before); :meth:`Deviations.none` turns them off with the rest.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class WorkspaceDeviations:
    """The swing workspace's departures from the paper: reach, height, extent and the other foot, each with its reason.

    ``ankle_height`` [m]: the ankle pitch axis above the sole, the robot's (from its model,
    :func:`controller.config.size_rules`): the reach is judged from the hip to the ankle.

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
    """

    reach_clamp: bool = True
    ankle_height: float = 0.08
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
