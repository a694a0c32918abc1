"""An operator quicker than the robot (issue 18), the other way round from tests/test_late_step.py:
a pointer raised, carried and lowered while its foot still carries the robot (the other foot
in the air) leaves that foot's step pending, and the robot makes it once back in D
(``Deviations.pending_step``). Lowered where its foot stands, it asks nothing. The pure rule,
then the real simulator and controller."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.session.loop import Session, SessionConfig
from app.session.sources import SampleSource
from app.tracks.builder import TrackBuilder
from controller import ControllerConfig
from controller.modes import Mode
from controller.step_asks import PendingSteps

ON = ControllerConfig.default()


def test_a_support_foots_pointer_raised_outside_d_starts_its_step_in_d_only_if_moved() -> None:
    p = PendingSteps()
    assert p.raised(Mode.D, True, False, lambda side: True) == (True, False)  # in D: the paper's raise
    assert not p.side["l"]
    assert p.raised(Mode.SR, True, False, lambda side: True) == (True, False)  # left foot swings: nothing noted
    assert not p.side["l"]
    assert p.raised(Mode.SL, True, False, lambda side: True) == (True, False)  # left foot carries the robot
    assert p.side["l"]
    assert p.raised(Mode.D, False, True, lambda side: side == "l") == (True, False)  # before the right one raised
    p.started("l")
    assert not p.side["l"]
    p.raised(Mode.TR, False, True, lambda side: True)  # the right foot carries: noted
    assert p.raised(Mode.D, False, False, lambda side: False) == (False, False)  # lowered over its sole: dropped
    assert not p.side["r"]


def _gesture_during_the_other_swing(
    x: float, yaw: float | None, carry: float, lower: float, right: tuple[float, float] = (0.15, -0.16)
) -> TrackBuilder:
    """The right foot stepped to ``right`` (0.15 m forward) and held up; while it is in the
    air the left pointer is raised, carried to ``x`` (turned to ``yaw``) in ``carry`` [s] and
    lowered in ``lower`` [s]; only then the right pointer is lowered."""
    b = TrackBuilder().hold(1.0)
    b.move("r", (0.0, -0.16, 0.07), 0.25).hold(0.65).move("r", (*right, 0.07), 0.6)
    b.move("l", (0.0, 0.16, 0.07), 0.15).move("l", (x, 0.16, 0.07), carry, yaw).move("l", (x, 0.16, -0.03), lower)
    return b.move("r", (*right, -0.03), 0.3).hold(4.0)


def _run(b: TrackBuilder, cfg: ControllerConfig, seed: int) -> tuple[Session, list[str]]:
    s = Session(SampleSource(b.samples), SessionConfig.seeded(cfg, seed))
    events: list[str] = []
    s.listeners.append(lambda s, out: events.append(out.event) if out.event else None)
    s.run_until(b.t)
    return s, events


@pytest.mark.parametrize(
    ("seed", "x", "yaw", "carry", "lower", "right"),
    [
        (0, 0.3, None, 0.3, 0.15, (0.15, -0.16)),
        (3, 0.3, None, 0.5, 0.25, (0.15, -0.16)),
        (1, 0.25, None, 0.2, 0.1, (0.15, -0.16)),
        (2, 0.0, 0.3, 0.4, 0.2, (0.15, -0.16)),
        (0, 0.35, None, 0.3, 0.15, (0.2, -0.3)),  # from a wide stance: the transfer unloads the sole
        (1, 0.3, None, 0.3, 0.15, (0.15, -0.28)),
    ],
)
def test_a_step_asked_while_its_foot_carried_the_robot_is_made_after_the_landing(
    seed: int, x: float, yaw: float | None, carry: float, lower: float, right: tuple[float, float]
) -> None:
    b = _gesture_during_the_other_swing(x, yaw, carry, lower, right)
    s, events = _run(b, ON, seed)
    m = s.metrics
    assert not m.fell and m.steps == 2, (m.fall_reason, m.steps, events)
    assert events[-3:] == ["e_DTR", "e_TS", "e_SDR"], events  # the left foot's step, after the right one
    assert m.landing_error_m[-1] < ON.dev.late_step_tol, m.landing_error_m  # given up 1-2 cm short at worst
    if yaw is not None:  # a turn asked with the ring alone is a step too
        assert abs(m.landing_yaw_error_rad[-1]) < 0.05, m.landing_yaw_error_rad
        assert math.isclose(s.sim.heading(s.sim.sole_site["l"]), yaw, abs_tol=0.05)


def test_without_the_rule_that_step_is_lost() -> None:
    s, events = _run(_gesture_during_the_other_swing(0.3, None, 0.3, 0.15), ON.with_dev(pending_step=False), 0)
    assert s.metrics.steps == 1 and not s.metrics.fell and events[-1] == "e_SDL", events
    assert s.sim.sole_position("l")[0] < 0.03  # the left foot stayed; its pointer lies 0.3 m ahead


def test_a_pointer_lowered_back_over_its_foot_asks_for_nothing() -> None:
    s, events = _run(_gesture_during_the_other_swing(0.0, None, 0.3, 0.15), ON, 0)
    assert s.metrics.steps == 1 and not s.metrics.fell and events[-1] == "e_SDL", events
    assert s.controller.mode is Mode.D


@settings(max_examples=4, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(0.15, 0.35), st.floats(0.15, 0.6), st.floats(0.05, 0.3), st.integers(0, 4))
def test_whatever_the_pace_of_a_gesture_in_the_other_foots_swing_its_step_is_made(
    x: float, carry: float, lower: float, seed: int
) -> None:
    s, events = _run(_gesture_during_the_other_swing(x, None, carry, lower), ON, seed)
    m = s.metrics
    assert not m.fell and m.steps == 2, (m.fall_reason, m.steps, events)
    assert m.landing_error_m[-1] < ON.dev.late_step_tol, m.landing_error_m
