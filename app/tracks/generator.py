"""Write pointer tracks the way an operator moves: raise, wait for the foot to leave the
ground, carry, lower below the ground, pause. Used for the tracks in ``recordings/``."""

from __future__ import annotations

import math

import numpy as np

from app.tracks.builder import PAPER, RATE_HZ, Stance, TrackBuilder


def stand(duration: float = 10.0, stance: Stance = PAPER) -> TrackBuilder:
    return TrackBuilder(stance=stance).hold(duration)


def lift_and_hold(hold: float = 3.0, stance: Stance = PAPER) -> TrackBuilder:
    b, k, y = TrackBuilder(stance=stance).hold(1.0), stance.scale, stance.y("r")
    b.move("r", (0.0, y, 0.07 * k), 0.25).hold(0.65 + hold)
    b.move("r", (0.0, y, -0.03 * k), 0.5)
    return b.hold(1.0)


def steps_in_place(n: int = 4, stance: Stance = PAPER) -> TrackBuilder:
    b = TrackBuilder(stance=stance).hold(1.0)
    for i in range(n):
        side = "r" if i % 2 == 0 else "l"
        b.step(side, *stance.nominal(side)[:2])
    return b


def walk_forward(n: int = 6, length: float = 0.2, stance: Stance = PAPER) -> TrackBuilder:
    """``n`` steps forward, ``length`` [m of the paper's robot] each, the right foot first."""
    b = TrackBuilder(stance=stance).hold(1.0)
    for i in range(n):
        side = "r" if i % 2 == 0 else "l"
        b.step(side, length * stance.scale * (i + 1), stance.y(side))
    return b


def side_steps(n: int = 2, width: float = 0.1, stance: Stance = PAPER) -> TrackBuilder:
    """Side steps to the right: the right foot leads, the left follows."""
    b = TrackBuilder(stance=stance).hold(1.0)
    shift = 0.0
    for i in range(n):
        side = "r" if i % 2 == 0 else "l"
        if side == "r":
            shift += width * stance.scale
        b.step(side, 0.0, stance.y(side) - shift)
    return b


def _beside(centre: tuple[float, float], heading: float, side: str, half_width: float) -> tuple[float, float]:
    """Sole centre ``half_width`` [m] to ``side`` of ``centre`` across ``heading`` [rad]."""
    sign = 1.0 if side == "l" else -1.0
    return centre[0] - sign * half_width * math.sin(heading), centre[1] + sign * half_width * math.cos(heading)


def turn_steps(
    b: TrackBuilder,
    centre: tuple[float, float],
    heading: float,
    angle: float,
    per_step: float = math.radians(30.0),
    half_width: float | None = None,
    carry: float = 1.2,
    **step_kw: float,
) -> float:
    """Turn in place about ``centre`` from ``heading`` by ``angle`` [rad]: the foot on the
    side of the turn opens first by ``per_step``, the other closes to ``per_step`` past it,
    and so on, until both soles point along ``heading + angle``, ``half_width`` [m] to each
    side of ``centre`` (default: 4 cm x scale wider than the stance, 0.20 m on the paper's
    robot: two soles ``per_step`` apart in heading need the room, see
    ``controller.references.keep_feet_apart``). Each
    carry takes ``carry`` [s]: a closing sole turns by twice ``per_step`` and the swing
    sole's rotation is limited to ``omega_lim`` (0.8 rad/s). Returns the new heading."""
    goal = heading + angle
    if half_width is None:
        half_width = b.stance.half_width + 0.04 * b.stance.scale
    first = "l" if angle > 0.0 else "r"
    order = (first, "r" if first == "l" else "l")
    yaw = {"l": heading, "r": heading}
    k = 0
    while any(abs(yaw[s] - goal) > 1e-9 for s in order):
        side, other = order[k % 2], order[(k + 1) % 2]
        step_to = yaw[other] + math.copysign(per_step, angle)
        yaw[side] = goal if (step_to - goal) * angle >= 0.0 else step_to
        b.step(side, *_beside(centre, yaw[side], side, half_width), carry=carry, yaw=yaw[side], **step_kw)
        k += 1
    return goal


def turn_in_place(
    angle: float = math.pi / 2,
    stance: Stance = PAPER,
    per_step: float = math.radians(30.0),
    carry: float = 1.2,
    lower: float = 0.4,
) -> TrackBuilder:
    """Turn in place by ``angle`` [rad] (left for positive) in ``per_step`` steps (4 steps of
    30 degrees for 90), each carried in ``carry`` [s] and lowered in ``lower`` [s]. The
    shipped ``turn_in_place_90`` turns slowly (1.2 s); an operator turning at a natural pace
    carries and turns at once (0.6 s) and lowers right away (0.35 s): ``turn_at_pace``."""
    b = TrackBuilder(stance=stance).hold(1.0)
    turn_steps(b, (0.0, 0.0), 0.0, angle, per_step, carry=carry, lower=lower)
    return b.hold(1.0)


def turn_at_pace(angle: float = math.pi / 2, stance: Stance = PAPER) -> TrackBuilder:
    """:func:`turn_in_place` as an operator turns the ring: each 30-degree step (a sole turned
    by up to 60 degrees) carried and turned in 0.6 s, lowered in 0.35 s."""
    return turn_in_place(angle, stance, carry=0.6, lower=0.35)


def square_at_pace(stance: Stance = PAPER) -> TrackBuilder:
    """:func:`walk_square` with its four turns made at an operator's pace (:func:`turn_at_pace`)."""
    return walk_square(stance=stance, carry=0.6, lower=0.35)


def walk_square(
    side_length: float = 0.6,
    stride: float = 0.2,
    turn: float = math.pi / 2,
    stance: Stance = PAPER,
    carry: float = 1.2,
    lower: float = 0.4,
) -> TrackBuilder:
    """A closed square: four straight sides of ``side_length`` [m] walked in ``stride`` [m]
    steps (both of the paper's robot; the last one brings the feet together), each followed
    by a turn in place by ``turn`` [rad] (left) about the midpoint of the feet, each turning
    step carried in ``carry`` [s] and lowered in ``lower`` [s]; ends where it started."""
    b = TrackBuilder(stance=stance).hold(1.0)
    side_length, stride = side_length * stance.scale, stride * stance.scale
    centre, heading = (0.0, 0.0), 0.0
    for _ in range(4):
        n = round(side_length / stride)
        c, s = math.cos(heading), math.sin(heading)
        for i in range(n + 1):
            side = "r" if i % 2 == 0 else "l"
            ahead = min(stride * (i + 1), side_length)
            spot = (centre[0] + c * ahead, centre[1] + s * ahead)
            b.step(side, *_beside(spot, heading, side, stance.half_width), yaw=heading)
        centre = (centre[0] + c * side_length, centre[1] + s * side_length)
        heading = turn_steps(b, centre, heading, turn, carry=carry, lower=lower)
    return b.hold(1.0)


def stair_step(b: TrackBuilder, side: str, x: float, y: float, from_ground: float, to_ground: float) -> TrackBuilder:
    """One step from a tread at ``from_ground`` onto (x, y) on a tread at ``to_ground`` [m]:
    raise 7 cm above the higher of the two, carry level (so the toe clears the riser), lower
    3 cm below the new tread, pause 2 s. The sole lands later than on flat ground: over
    ground no sole has stood on the controller descends at 0.15 m/s (Deviations.ground_map);
    with a pause of 1.3 s the next foot was raised 0.6 s after a landing, while the COM was
    still on its way, e_TS fired at once with the COM 0.22 m behind the new support sole
    and the robot fell back (seeds 2 and 4)."""
    k = b.stance.scale
    top = max(from_ground, to_ground) + 0.07 * k
    p = b.pos[side]
    b.move(side, (p[0], p[1], top), 0.35).hold(0.65)
    b.move(side, (x, y, top), 0.8)
    b.move(side, (x, y, to_ground - 0.03 * k), 0.6)
    return b.hold(2.0)


def stairs(stance: Stance = PAPER) -> TrackBuilder:
    """Terrain ``stairs``: step-to up three treads and down three, the right foot leading,
    both soles on each tread (0.35 m deep for 0.30 m soles), then onto the floor beyond.
    Each sole is placed 5 cm from the edge it could strike: going up, its toe 5 cm short of
    the next riser (the heel may overhang the drop behind); going down, its heel 5 cm past
    the edge it came over (the toe may reach the drop ahead); on the landing, in the
    middle. Leg odometry drifts by 1.5-3 cm over the course (the model's link lengths are
    off by up to a few percent), which a sole placed mid-tread, 2.5 cm from each edge, does
    not tolerate: a heel landed on the edge of the tread above. Everything scales with the
    stance's ``scale``, as the terrain ``stairs`` does for the robot it is built for."""
    from app.sim.terrain import STAIR_DEPTH, STAIR_RISE, STAIR_START

    b = TrackBuilder(stance=stance).hold(1.0)
    s, ground = stance.scale, 0.0
    # (level in rises, sole centre ahead of the tread's start [m]) of each tread, then the floor
    for i, (k, at) in enumerate(((1, 0.15), (2, 0.15), (3, 0.175), (2, 0.20), (1, 0.20), (0, 0.20))):
        x = (STAIR_START + i * STAIR_DEPTH + at) * s
        for side in ("r", "l"):
            stair_step(b, side, x, stance.y(side), ground, k * STAIR_RISE * s)
        ground = k * STAIR_RISE * s
    return b.hold(1.0)


def oscillate(b: TrackBuilder, side: str, axis: int, amplitude: float, speed: float, duration: float) -> TrackBuilder:
    """Swing a pointer back and forth along ``axis`` with peak speed ``speed`` [m/s]."""
    centre = b.pos[side].copy()
    omega = speed / amplitude
    n = max(1, round(duration * RATE_HZ))
    for i in range(1, n + 1):
        p = centre.copy()
        p[axis] += amplitude * np.sin(omega * i / RATE_HZ)
        b.pos[side] = p
        b._emit()
        b.t += 1.0 / RATE_HZ
    return b


def _at(stance: Stance, side: str, x: float, z: float, out: float = 0.0) -> tuple[float, float, float]:
    """A pointer ``x`` ahead, ``out`` further out than the stance and ``z`` up [m of the paper's
    robot], for the robot of ``stance``."""
    return (x * stance.scale, stance.y(side, out), z * stance.scale)


def careless_fast_swing(speed: float = 1.0, stance: Stance = PAPER) -> TrackBuilder:
    """Lift the right foot, swing it fast along x, then along y, then land it."""
    b, k = TrackBuilder(stance=stance).hold(1.0), stance.scale
    b.move("r", _at(stance, "r", 0.0, 0.08), 0.25).hold(0.65)
    oscillate(b, "r", 0, 0.15 * k, speed * k, 3.0)
    b.move("r", _at(stance, "r", 0.0, 0.08, 0.04), 0.3)
    oscillate(b, "r", 1, 0.05 * k, speed * 0.5 * k, 2.0)
    b.move("r", _at(stance, "r", 0.0, 0.08), 0.3).move("r", _at(stance, "r", 0.0, -0.03), 0.4)
    return b.hold(1.0)


def careless_quick_steps(n: int = 4, stance: Stance = PAPER) -> TrackBuilder:
    """Each next pointer raised right after the previous foot touches the ground."""
    b = TrackBuilder(stance=stance).hold(1.0)
    for i in range(n):
        side = "r" if i % 2 == 0 else "l"
        b.step(side, 0.1 * stance.scale * (i + 1), stance.y(side), wait=0.5, carry=0.5, pause=0.15)
    return b.hold(1.5)


def carried_at_once(wide: float, carry: float, lower: float, stance: Stance = PAPER) -> TrackBuilder:
    """An operator who does not wait for the weight to move: a side step out by ``wide``
    [m of the paper's robot], then three steps 0.15 m apart (the last two 0.3 m strides),
    each pointer raised, carried in ``carry`` [s] and lowered in ``lower`` [s] at once."""
    b, k = TrackBuilder(stance=stance).hold(1.0), stance.scale
    out = stance.y("r") - wide * k
    b.step("r", 0.0, out)
    for i, (side, y) in enumerate((("l", stance.y("l")), ("r", out), ("l", stance.y("l")))):
        b.step(side, 0.15 * k * (i + 1), y, wait=0.0, carry=carry, lower=lower, pause=2.5)
    return b.hold(1.0)


def careless_out_of_reach(stance: Stance = PAPER) -> TrackBuilder:
    """Drag the right pointer far out of reach, forward then sideways, and land it there."""
    b = TrackBuilder(stance=stance).hold(1.0)
    b.move("r", _at(stance, "r", 0.0, 0.08), 0.25).hold(0.65)
    b.move("r", _at(stance, "r", 1.5, 0.10), 1.0).hold(1.0)
    b.move("r", _at(stance, "r", 0.3, 0.10, 1.04), 1.0).hold(1.0)
    b.move("r", _at(stance, "r", 1.0, 0.10), 1.0)
    b.move("r", _at(stance, "r", 1.0, -0.05), 0.5).hold(1.5)
    return b


def careless_high_pointer(stance: Stance = PAPER) -> TrackBuilder:
    """Drag the right pointer high: forward and up, then behind and up, then land it."""
    b = TrackBuilder(stance=stance).hold(1.0)
    b.move("r", _at(stance, "r", 0.0, 0.08), 0.25).hold(0.65)
    b.move("r", _at(stance, "r", 0.4, 0.6), 1.0).hold(3.0)
    b.move("r", _at(stance, "r", -0.2, 0.3), 1.0).hold(2.0)
    b.move("r", _at(stance, "r", 0.0, 0.08), 1.0).move("r", _at(stance, "r", 0.0, -0.03), 0.4)
    return b.hold(1.0)


CARELESS_COORDINATES = (-100.0, -37.5, 0.0, 12.0, 100.0)  # [m] from the message limits inwards


def pointer_held_and_brought_back(
    side: str, target: tuple[float, float, float], stance: Stance = PAPER
) -> TrackBuilder:
    """A careless pointer (the any-pointer property test, ``specs/pointer_*.toml``): lift
    ``side`` 7 cm (x scale), carry its pointer to ``target`` [m, as given] in 1 s, hold it
    there 3 s, bring it back over the foot's place, lower it below the ground and wait 3 s
    (a foot that had landed out of reach makes a late step back: ``Deviations.late_step_tol``)."""
    nominal, k = stance.nominal(side)[:2], stance.scale
    b = TrackBuilder(stance=stance).hold(1.0)
    b.move(side, (*nominal, 0.07 * k), 0.25).hold(0.65)
    b.move(side, target, 1.0).hold(3.0)
    b.move(side, (*nominal, 0.07 * k), 1.0).move(side, (*nominal, -0.03 * k), 0.4)
    return b.hold(3.0)


def scenario1_obstacle(stance: Stance = PAPER) -> TrackBuilder:
    """Fig. 7 (terrain ``scenario1``): the right foot stepped right-forward, around the
    blocks' end; the left foot raised, brought up to full height on its way forward, carried
    over the blocks and lowered; then the right foot re-aligned beside it. Each trailing
    foot is raised only a little before it moves forward: raising a flat sole high behind
    the body takes more ankle dorsiflexion than the leg has."""

    def at(side: str, x: float, z: float, out: float = 0.0) -> tuple[float, float, float]:
        return _at(stance, side, x, z, out)

    b = TrackBuilder(stance=stance).hold(1.0).move("r", at("r", 0.0, 0.06), 0.25).hold(0.65)
    b.move("r", at("r", 0.0, 0.06, 0.08), 0.4).move("r", at("r", 0.22, 0.06, 0.08), 0.6)
    b.move("r", at("r", 0.22, -0.03, 0.08), 0.4).hold(0.9)
    b.move("l", at("l", 0.0, 0.05), 0.25).hold(0.7)
    b.move("l", at("l", 0.08, 0.15), 0.5).move("l", at("l", 0.44, 0.15), 1.0)
    b.move("l", at("l", 0.44, -0.03), 0.5).hold(0.9)
    b.move("r", at("r", 0.22, 0.04, 0.08), 0.25).hold(0.65).move("r", at("r", 0.30, 0.11, 0.08), 0.4)
    b.move("r", at("r", 0.46, 0.11), 0.6)  # inward only once past the blocks
    return b.move("r", at("r", 0.46, -0.03), 0.4).hold(0.9)


def scenario2_lift(t_raise: float = 0.57, stance: Stance = PAPER) -> TrackBuilder:
    """Figs. 9-10: from D, the right pointer crosses the lift threshold at ``t_raise``."""
    b = TrackBuilder(stance=stance).hold(t_raise - 0.1)
    return b.move("r", _at(stance, "r", 0.0, 0.07), 0.25).hold(3.0)


def scenario3_switch(t_raise_left: float, stance: Stance = PAPER) -> TrackBuilder:
    """Figs. 11-12: SL, the right foot lowered (e_SDL), then the left pointer raised so that
    it crosses the lift threshold at about ``t_raise_left``."""
    b = TrackBuilder(stance=stance).hold(0.1).move("r", _at(stance, "r", 0.0, 0.07), 0.25)
    b.hold(max(0.0, 0.75 - b.t)).move("r", _at(stance, "r", 0.0, -0.03), 0.25)
    b.hold(max(0.0, t_raise_left - 0.1 - b.t)).move("l", _at(stance, "l", 0.0, 0.07), 0.25)
    return b.hold(4.5 - b.t)


def scenario4_fast_swing(axis: int, stance: Stance = PAPER) -> TrackBuilder:
    """Figs. 13-14: the lifted right foot swung fast back and forth along x (axis 0, 1 m/s)
    or y (axis 1, 0.5 m/s, away from the support foot), then held (x scale)."""
    b, k = TrackBuilder(stance=stance).hold(1.0), stance.scale
    b.move("r", _at(stance, "r", 0.0, 0.08, 0.0 if axis == 0 else 0.06), 0.25).hold(1.2)
    oscillate(b, "r", axis, (0.15 if axis == 0 else 0.06) * k, (1.0 if axis == 0 else 0.5) * k, 3.0)
    return b.hold(0.5)


SCENARIO_TRACKS = {
    "scenario1_obstacle": scenario1_obstacle,
    "scenario2_lift": scenario2_lift,
    "scenario3_switch_1.2s": lambda stance=PAPER: scenario3_switch(1.2, stance=stance),
    "scenario3_switch_1.7s": lambda stance=PAPER: scenario3_switch(1.7, stance=stance),
    "scenario3_switch_2.2s": lambda stance=PAPER: scenario3_switch(2.2, stance=stance),
    "scenario4_swing_x": lambda stance=PAPER: scenario4_fast_swing(0, stance=stance),
    "scenario4_swing_y": lambda stance=PAPER: scenario4_fast_swing(1, stance=stance),
}
TRACK_TERRAIN = {"scenario1_obstacle": "scenario1", "stairs": "stairs"}  # the others are written for flat ground
SCENARIO4_WINDOW = (2.75, 5.45)  # [s]: the fast swing, after its first 0.3 s

SHIPPED = {
    "stand_10s": stand,
    "lift_hold_right": lift_and_hold,
    "steps_in_place_4": steps_in_place,
    "walk_forward_6": walk_forward,
    "side_steps_2": side_steps,
    "careless_fast_swing": careless_fast_swing,
    "careless_quick_steps": careless_quick_steps,
    "careless_out_of_reach": careless_out_of_reach,
    "careless_high_pointer": careless_high_pointer,
    "turn_in_place_90": turn_in_place,
    "turn_at_pace_90": turn_at_pace,
    "walk_square": walk_square,
    "square_at_pace": square_at_pace,
    "stairs": stairs,
    **SCENARIO_TRACKS,
}
