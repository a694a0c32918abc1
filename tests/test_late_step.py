"""An operator quicker than the robot (issue 18): a pointer raised, carried and lowered
before its foot has left the floor is a step the robot was late for, not a cancel, where it
was lowered away from the foot (``Deviations.late_step_tol``): the transfer completes, the
sole rises to the heading hold's level, is held there until it is over its target, then
lands. Lowered where the foot stands, it still cancels. The shaper's rule on made-up inputs,
then the real simulator and controller."""

from __future__ import annotations

import numpy as np
import pytest

from app.session.loop import Session, SessionConfig
from app.session.sources import SampleSource
from app.tracks.builder import TrackBuilder
from controller import ControllerConfig
from controller.swing import SwingShaper

DT = 0.005
ON = ControllerConfig.default()


def test_a_late_step_rises_to_the_hold_level_and_lands_only_once_over_its_target() -> None:
    dev = ON.dev
    shaper = SwingShaper(dev, DT)
    shaper.lifted_off(0.0)
    shaper.late = True
    z, xy_error, heights = 0.0, 0.3, []
    for _ in range(400):  # (17c) asks down: the pointer is on the ground 0.3 m away
        v_sd = np.array([min(1.0, 10.0 * xy_error), 0.0, -0.3])
        v = shaper.shape(v_sd, True, z, 0.0, 0.0, False, 0.0, 0.0, 0.0, xy_error)
        z += float(v[2]) * DT
        xy_error = max(0.0, xy_error - float(v[0]) * DT)
        heights.append(z)
        if not shaper.late:
            break
    level = max(dev.landing_yaw_hold_height, 1.5 * dev.liftoff_clearance)
    assert not shaper.late and xy_error <= dev.late_step_tol / 3  # released over its target
    assert max(heights) == pytest.approx(level, abs=2e-3) and min(heights) >= 0.0  # up first, never down
    v = shaper.shape(np.array([0.0, 0.0, -0.3]), True, z, 0.0, 0.0, False, 0.0, 0.0, 0.0, xy_error)
    assert v[2] < 0.0  # then it lands


def test_a_late_step_whose_target_the_sole_cannot_quite_reach_lands_after_the_stall_time() -> None:
    shaper = SwingShaper(ON.dev, DT)
    shaper.lifted_off(0.0)
    shaper.late = True
    z, t = 0.0, 0.0
    while shaper.late and t < 3.0:  # the sole stays 2 cm from its target, whatever it is asked
        v = shaper.shape(np.array([0.1, 0.0, -0.3]), True, z, 0.0, 0.0, False, 0.0, 0.0, 0.0, 0.02)
        z, t = z + float(v[2]) * DT, t + DT
    assert not shaper.late and 0.6 <= t < 1.5, t  # held up while rising, then for the stall time
    assert z > ON.dev.landing_yaw_hold_height / 2
    v = shaper.shape(np.array([0.1, 0.0, -0.3]), True, z, 0.0, 0.0, False, 0.0, 0.0, 0.0, 0.02)
    assert v[2] < 0.0  # then it lands


def _quick_steps(lowered_at_the_foot: bool = False) -> TrackBuilder:
    """Four steps of 0.15 m, each raised, carried in 0.2 s and lowered in 0.1 s (all of it
    over before a transfer from rest ends, 0.45 s), the operator waiting 2.5 s for the robot
    after each; ``lowered_at_the_foot``: every pointer lowered where its foot stands."""
    b = TrackBuilder().hold(1.0)
    for i, (side, y) in enumerate((("r", -0.16), ("l", 0.16), ("r", -0.16), ("l", 0.16))):
        x = float(b.pos[side][0]) if lowered_at_the_foot else 0.15 * (i + 1)
        b.step(side, x, y, wait=0.0, carry=0.2, lower=0.1, pause=2.5)
    return b.hold(1.0)


@pytest.mark.parametrize("seed", [0, 3])
def test_steps_asked_faster_than_the_robot_steps_are_all_made_where_they_were_asked(seed: int) -> None:
    b = _quick_steps()
    s = Session(SampleSource(b.samples), SessionConfig.seeded(ON, seed))
    s.run_until(b.t)
    m = s.metrics
    assert not m.fell and m.steps == 4, (m.fall_reason, m.steps)
    assert max(m.landing_error_m) < 0.02, m.landing_error_m


def test_without_the_rule_each_of_those_steps_is_cancelled() -> None:
    b = _quick_steps()
    s = Session(SampleSource(b.samples), SessionConfig.seeded(ON.with_dev(late_step_tol=None), 0))
    aborts: list[str] = []
    s.listeners.append(lambda s, out: aborts.append(out.mode.name) if out.event == "abort" else None)
    s.run_until(b.t)
    assert s.metrics.steps == 0 and len(aborts) == 4 and not s.metrics.fell, (s.metrics.steps, aborts)


def test_a_pointer_lowered_where_its_foot_stands_still_cancels() -> None:
    b = _quick_steps(lowered_at_the_foot=True)
    s = Session(SampleSource(b.samples), SessionConfig.seeded(ON, 0))
    aborts: list[str] = []
    s.listeners.append(lambda s, out: aborts.append(out.mode.name) if out.event == "abort" else None)
    s.run_until(b.t)
    assert s.metrics.steps == 0 and len(aborts) == 4 and not s.metrics.fell, (s.metrics.steps, aborts)
