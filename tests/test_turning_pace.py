"""Turning at an operator's pace (issue 18): a sole carried and turned at once and lowered
right away lands with the heading asked, because its descent waits above the ground until
it has turned (``Deviations.landing_yaw_tol``). The shaper's rule on made-up inputs, then
the real simulator and controller on simulation time: the 90-degree turn at pace, a closed
square walked that way (seed 0 here; seeds 0-4: scripts/turning_pace.py), and a property
test over the pace of the turn and of the lowering."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.session.loop import Session, SessionConfig
from app.session.sources import SampleSource
from app.tracks.generator import SHIPPED, TrackBuilder, turn_in_place, walk_square
from controller import ControllerConfig
from controller.deviations import Deviations
from controller.rotations import mean_yaw, wrap_angle
from controller.swing import SwingShaper

DT = 0.005
TOL = 0.05  # [rad] what the issue asks of every landing
ON = ControllerConfig.default()
OFF = ON.with_dev(landing_yaw_tol=None)

# ------------------------------------------------------------------ the shaper alone


def _descend(dev: Deviations, yaw_of_t, ground: float | None = 0.0, z0: float = 0.07, t_end: float = 1.5):
    """The swing sole asked down at 0.5 m/s from ``z0`` and following its command exactly;
    its heading at time t is ``yaw_of_t(t)``, R_S_ref's 0.5 rad. The heights it passes [m]."""
    shaper = SwingShaper(dev, DT)
    shaper.lifted_off(0.0)
    z, heights = z0, []
    for i in range(round(t_end / DT)):
        v = shaper.shape(np.array([0.0, 0.0, -0.5]), True, z, 0.0, 0.0, True, ground, yaw_of_t(i * DT), 0.5)
        z += float(v[2]) * DT
        heights.append(z)
    return np.array(heights)


def test_the_descent_waits_above_the_ground_until_the_sole_has_turned() -> None:
    dev = Deviations()
    turning = _descend(dev, lambda t: min(0.5, 0.8 * t))  # turning at omega_lim: there at 0.625 s
    wait = turning[: round(0.55 / DT)]
    assert wait.min() > dev.landing_yaw_hold_height - 1e-3  # held at the hold height
    assert turning[-1] < 0.0  # and down once turned (0.04 rad left at 0.575 s)
    paper = _descend(Deviations.none(), lambda t: min(0.5, 0.8 * t))
    assert paper[round(0.3 / DT)] < 0.0  # the paper's sole is down long before it has turned


def test_a_sole_that_stops_turning_is_not_held_for_ever() -> None:
    dev = Deviations()
    stuck = _descend(dev, lambda t: min(0.3, 0.8 * t))  # a joint at its limit: 0.2 rad short
    t_stuck = 0.3 / 0.8 + dev.landing_yaw_stall_s
    assert stuck[round((t_stuck - 0.05) / DT)] > dev.landing_yaw_hold_height - 1e-3
    assert stuck[-1] < 0.0


def test_the_hold_brings_a_sagging_sole_back_up_but_never_lifts_one_that_is_lifting_off() -> None:
    dev = dataclasses.replace(Deviations(), swing_acc_max=None, liftoff_clearance=None)
    hold = dev.landing_yaw_hold_height
    shaper = SwingShaper(dev, DT)
    shaper.lifted_off(0.0)
    for ground in (0.0, None):  # known ground, or unknown (the support sole's level)
        v = shaper.shape(np.array([0.0, 0.0, -0.5]), True, 0.01, 0.0, 0.0, True, ground, 0.0, 0.5)
        assert v[2] == 0.0  # lifting off, 1 cm up, 0.5 rad to turn: not lowered, not lifted
    shaper.shape(np.array([0.0, 0.0, 0.3]), True, hold + 0.02, 0.0, 0.0, True, 0.0, 0.0, 0.5)  # risen
    for ground in (0.0, None):
        v = shaper.shape(np.array([0.0, 0.0, -0.5]), True, 0.01, 0.0, 0.0, True, ground, 0.0, 0.5)
        assert v[2] == pytest.approx(dev.landing_approach_gain * (hold - 0.01))  # sagged: back up


# ------------------------------------------------------------------ closed loop


def _run(b: TrackBuilder, cfg: ControllerConfig, seed: int = 0) -> Session:
    s = Session(SampleSource(b.samples), SessionConfig.seeded(cfg, seed))
    s.run_until(b.t + 0.5)
    return s


def _worst_landing(s: Session) -> float:
    return max(abs(e) for e in s.metrics.landing_yaw_error_rad)


def test_a_90_degree_turn_at_pace_lands_every_sole_with_the_heading_asked() -> None:
    b = SHIPPED["turn_at_pace_90"]()
    s = _run(b, ControllerConfig.default())
    m = s.metrics
    assert not m.fell and m.steps == 4
    assert _worst_landing(s) < TOL, m.landing_yaw_error_rad
    heading = mean_yaw(s.sim.heading(s.sim.sole_site["l"]), s.sim.heading(s.sim.sole_site["r"]))
    assert abs(wrap_angle(heading - math.pi / 2)) < TOL


def test_without_the_rule_the_turn_at_pace_lands_short() -> None:
    s = _run(SHIPPED["turn_at_pace_90"](), OFF)
    assert _worst_landing(s) > 0.2  # 0.28 rad on seed 0: (17d) turns at omega_lim, the sole came down first


def test_a_square_walked_turning_faster_than_the_shipped_pace_comes_back_where_it_started() -> None:
    """Four 90-degree turns in four steps each, each turning step carried in 0.4 s and
    lowered in 0.25 s (the shipped square_at_pace: 0.6 and 0.35; paces and seeds 0-4:
    scripts/turning_pace.py). Before ``swing_tilt_first`` it fell at step 8; before the
    heading hold kept a sole that had not yet risen 3 cm where it had risen to, its last
    sole sagged from 1.6 cm while turning and landed 0.18 rad short."""
    b = walk_square(carry=0.4, lower=0.25)
    s = _run(b, ControllerConfig.default(), seed=0)
    m = s.metrics
    assert not m.fell and m.steps == 32, m.fall_reason
    assert _worst_landing(s) < TOL, m.landing_yaw_error_rad
    sim = s.sim
    mid = 0.5 * (sim.sole_position("l")[:2] + sim.sole_position("r")[:2])
    assert np.linalg.norm(mid) < 0.10  # it started about the origin
    heading = mean_yaw(sim.heading(sim.sole_site["l"]), sim.heading(sim.sole_site["r"]))
    assert abs(wrap_angle(heading)) < TOL


def _tilt(s: Session, side: str) -> float:
    """The true tilt [rad] of a sole from level (MuJoCo's site frame)."""
    return math.acos(min(1.0, float(s.sim.data.site_xmat[s.sim.sole_site[side]][8])))


@pytest.mark.parametrize(("tilt_first", "t_end"), [(True, 12.0), (False, 26.0)])
def test_without_tilt_first_a_sole_turned_at_pace_tilts_and_the_square_falls(tilt_first: bool, t_end: float) -> None:
    """``Deviations.swing_tilt_first``: (17d) saturated as one vector gave a large yaw error
    most of omega_lim and starved the tilt correction (the square at 0.4 s / 0.25 s, seed 0)."""
    b = walk_square(carry=0.4, lower=0.25)
    s = Session(SampleSource(b.samples), SessionConfig.seeded(ON.with_dev(swing_tilt_first=tilt_first), 0))
    tilts: list[float] = []
    s.listeners.append(lambda s, out: tilts.append(_tilt(s, out.mode.other)) if out.mode.single else None)
    s.run_until(t_end)
    if tilt_first:  # through the first turn (steps 5-8): the swing sole stays level
        assert max(tilts) < 0.03 and not s.metrics.fell, max(tilts)
    else:  # it tilts 0.08 rad in the carry, lands tilted, rolls in D and the robot falls at step 8
        assert max(tilts) > 0.06 and s.metrics.fell, (max(tilts), s.metrics.fell)


def test_a_foot_raised_while_the_com_still_moves_toward_it_waits_for_the_capture_point() -> None:
    """``Deviations.lift_capture_toward_swing``: the first straight step after the second
    turn of a square walked at 0.3 s / 0.3 s (seed 3) was raised while the COM still moved
    toward it. Without the rule e_TS fired with the capture point 0.07 m past the support
    sole's centre and the robot fell at 46.1 s; with it every step so far lands."""
    b = walk_square(carry=0.3, lower=0.3)
    s = Session(SampleSource(b.samples), SessionConfig.seeded(ON, 3))
    s.run_until(47.0)
    m = s.metrics
    assert not m.fell, m.fall_reason
    assert m.steps == 17 and max(m.landing_error_m) < 0.02, m.landing_error_m


@settings(max_examples=3, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(0.3, 1.0), st.floats(0.1, 0.5))
def test_whatever_the_pace_of_the_turn_and_of_the_lowering_each_sole_lands_turned(carry: float, lower: float) -> None:
    """A 60-degree turn in place (the second sole turns by 60 degrees in one step) carried
    in ``carry`` [s] and lowered in ``lower`` [s]."""
    b = turn_in_place(math.radians(60), carry=carry, lower=lower)
    s = _run(b, ControllerConfig.default())
    m = s.metrics
    assert not m.fell and m.steps == 3, (carry, lower, m.fall_reason)
    assert _worst_landing(s) < TOL, (carry, lower, m.landing_yaw_error_rad)
