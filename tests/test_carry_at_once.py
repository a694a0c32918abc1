"""An operator who does not wait for the weight to move (issue 18): the pointer is raised,
carried and lowered in one gesture, so it is down before the sole has risen clear of the
floor. The step is then a late step, held up until over its target
(``Deviations.late_before_clear``), instead of set down on its way. The pure rule, then the
real simulator and controller."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.session.loop import Session, SessionConfig
from app.session.sources import SampleSource
from app.tracks.generator import carried_at_once
from controller import ControllerConfig
from controller.step_asks import lowered_early
from controller.swing import SwingShaper

ON = ControllerConfig.default()
# [m] A landing on its pointer: the sole's catch-up once clear (at the speed limit, braked at
# the swing's acceleration limit) overshoots by up to 3.3 cm at the quickest paces measured.
LANDING_TOL = 0.04


def test_a_pointer_lowered_before_its_sole_is_clear_makes_the_step_late() -> None:
    lift = ON.modes.lift_height
    down, up = np.array([0.3, 0.0, 0.01]), np.array([0.3, 0.0, 0.07])
    assert lowered_early(down, False, False, True, 0.0, lift)  # in the air, not yet clear
    assert not lowered_early(down, False, False, False, 0.0, lift)  # clear: an ordinary descent
    assert not lowered_early(up, False, False, True, 0.0, lift)  # still up
    assert lowered_early(up, False, False, True, 0.10, lift)  # off a tread 10 cm up, lowered toward the floor
    assert not lowered_early(up, False, False, True, 0.07 - 1.01 * lift, lift)  # just above lift_height
    assert lowered_early(up, False, False, True, 0.07 - 0.99 * lift, lift)  # just within it
    assert not lowered_early(None, False, False, True, 0.0, lift)
    assert lowered_early(up, False, True, False, 0.0, lift)  # late_step_tol's: lowered before lift-off
    assert not lowered_early(up, True, True, False, 0.0, lift)


def test_a_sole_is_clear_once_risen_its_clearance_since_lift_off() -> None:
    shaper, c = SwingShaper(ON.dev, ON.dt), ON.dev.liftoff_clearance
    shaper.lifted_off(0.02)  # off a sole 2 cm up
    assert not shaper.cleared_at(0.02 + 0.9 * c) and shaper.cleared_at(0.02 + c)
    shaper.shape((0.0, 0.0, 0.0), True, 0.02 + c, 0.0, 0.0, False, 0.0)  # once risen clear, it stays clear
    assert shaper.cleared_at(0.02)
    shaper.lifted_off(0.0, catching=True)  # a catching step has no clearance to wait for
    assert shaper.cleared_at(0.0)
    none = SwingShaper(ON.with_dev(liftoff_clearance=None).dev, ON.dt)
    none.lifted_off(0.0)
    assert none.cleared_at(0.0)  # no clearance to wait for: clear at once


def _landings(cfg: ControllerConfig, wide: float, carry: float, lower: float, seed: int) -> list[float]:
    b = carried_at_once(wide, carry, lower)
    s = Session(SampleSource(b.samples), SessionConfig.seeded(cfg, seed))
    s.run_until(b.t)
    m = s.metrics
    assert not m.fell and m.steps == 4, (m.fall_reason, m.steps)
    return m.landing_error_m


@pytest.mark.parametrize(
    ("wide", "carry", "lower", "seed"),
    [(0.0, 0.4, 0.2, 0), (0.1, 0.6, 0.3, 1)],  # more paces: the property below
)
def test_a_step_carried_and_lowered_at_once_lands_on_its_pointer(
    wide: float, carry: float, lower: float, seed: int
) -> None:
    errors = _landings(ON, wide, carry, lower, seed)
    assert max(errors) < LANDING_TOL, errors


def test_without_the_late_step_the_sole_lands_on_its_way() -> None:
    errors = _landings(ON.with_dev(late_before_clear=False), 0.0, 0.4, 0.2, 0)
    assert max(errors) > 0.15, errors  # the 0.3 m stride set down 6 cm from where it lifted


@settings(max_examples=4, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(0.0, 0.1), st.floats(0.15, 0.7), st.floats(0.05, 0.35), st.integers(0, 4))
def test_whatever_the_pace_of_a_step_carried_at_once_it_lands_on_its_pointer(
    wide: float, carry: float, lower: float, seed: int
) -> None:
    errors = _landings(ON, wide, carry, lower, seed)
    assert max(errors) < LANDING_TOL, errors


def test_the_page_says_the_lifted_foot_waits_over_its_target() -> None:
    from app.live.runner import LiveLoop
    from app.live.ui import wait_text
    from app.live.zenoh_state import state_message

    b = carried_at_once(0.0, 0.4, 0.2)
    loop = LiveLoop(Session(SampleSource(b.samples), SessionConfig.seeded(ON, 0)))
    waits: list[tuple[str, str]] = []  # (mode, swing_wait) of every tick
    lines: set[str] = set()
    while loop.session.time < 9.0 or loop.snapshot.mode != "D":  # the side step, the 0.3 m stride landed
        assert loop.session.time < 12.0
        loop._tick(0.0)
        snap = loop.snapshot
        waits.append((snap.mode, state_message(snap, {}, {}, {})["swing_wait"]))  # biped/state says it too
        lines.add(wait_text(snap))
    late = [i for i, (_, w) in enumerate(waits) if w == "target"]
    assert late, "no late step"
    assert all(waits[i][0] in ("SL", "SR") for i in late)  # said only while a foot is in the air
    assert waits[-1] == ("D", ""), waits[-1]  # and no longer once it is down
    assert any("lowered before the foot was over it" in line for line in lines), lines


def test_a_careful_operators_steps_do_not_wait_over_their_targets() -> None:
    from app.live.runner import LiveLoop
    from app.tracks.generator import walk_forward

    b = walk_forward(3)
    loop = LiveLoop(Session(SampleSource(b.samples), SessionConfig.seeded(ON, 1)))
    while loop.session.time < b.t:
        loop._tick(0.0)
        assert loop.snapshot.swing_wait != "target", loop.snapshot.t
    assert loop.session.metrics.steps == 3
