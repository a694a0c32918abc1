"""The swing workspace (``Deviations.swing_height_*``, ``swing_reach_*``): any pointer, held
any time, is safe. Unit tests of the clamp, and a closed-loop property test: a pointer sent
anywhere in a 4 x 4 x 3 m box around the robot (or anywhere the message limits allow), held
3 s, then brought back and lowered: no fall, and the foot lands."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.session.loop import Session
from app.session.sources import SampleSource
from app.tracks.generator import CARELESS_COORDINATES, pointer_held_and_brought_back
from controller.deviations import Deviations
from controller.references import clamp_to_workspace, swing_height_bound

D = Deviations()
SUPPORT = np.array([0.1, 0.16, 0.02])


def _clamp(target, yaw: float = 0.0) -> tuple[np.ndarray, bool]:
    return clamp_to_workspace(
        np.asarray(target, float),
        SUPPORT,
        yaw,
        D.swing_height_max,
        D.swing_height_back_slope,
        D.swing_height_min,
        D.swing_reach_ahead,
        D.swing_reach_behind,
    )


def test_the_height_bound_is_flat_ahead_and_falls_behind_the_support_sole() -> None:
    h, k, lo = D.swing_height_max, D.swing_height_back_slope, D.swing_height_min
    assert swing_height_bound(0.3, h, k, lo) == swing_height_bound(0.0, h, k, lo) == h
    assert swing_height_bound(-0.1, h, k, lo) == pytest.approx(h - 0.1 * k)
    assert swing_height_bound(-5.0, h, k, lo) == lo
    assert swing_height_bound(-0.2, h, k, lo) >= 0.07 + 0.02  # a trailing foot's lift, 0.2 m behind
    assert swing_height_bound(-0.14, h, k, lo) >= 0.15  # scenario 1's trailing foot over the blocks


def test_a_pointer_inside_the_workspace_is_untouched_and_one_outside_moves_onto_its_edge() -> None:
    inside = [0.3, -0.2, 0.1]
    out, acted = _clamp(inside)
    assert not acted and np.array_equal(out, inside)
    out, acted = _clamp([0.1, -0.2, 2.0])  # straight up
    assert acted and np.allclose(out, [0.1, -0.2, SUPPORT[2] + D.swing_height_max])
    out, acted = _clamp([3.0, -0.2, 0.05])  # far ahead, low
    assert acted and np.allclose(out, [0.1 + D.swing_reach_ahead, -0.2, 0.05])
    yaw = math.pi / 2  # the support sole faces +y: "ahead" is +y, the x offset is sideways
    out, _ = _clamp([0.1 - 0.3, 0.16 + 3.0, 0.05], yaw)
    assert np.allclose(out, [0.1 - 0.3, 0.16 + D.swing_reach_ahead, 0.05])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3), st.lists(st.floats(-1e-4, 1e-4), min_size=3, max_size=3))
def test_the_workspace_clamp_is_continuous_and_idempotent(target: list[float], nudge: list[float]) -> None:
    a, _ = _clamp(target)
    b, _ = _clamp(np.add(target, nudge))
    assert np.linalg.norm(b - a) <= 2.0 * np.linalg.norm(nudge) + 1e-12  # Lipschitz: no jump
    again, _ = _clamp(a)
    assert np.allclose(again, a, atol=1e-12)


def _hold_and_return(target: tuple[float, float, float], side: str) -> Session:
    session = Session(SampleSource(pointer_held_and_brought_back(side, target).samples))
    session.run_until(session.source.duration)
    return session


box = st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.floats(-1.0, 2.0))
garbage = st.tuples(*[st.sampled_from(CARELESS_COORDINATES)] * 3)


# Pointers that made the robot fall or never land on this branch, found by sweeping the
# property test's "garbage" values (125 pointers x 2 feet; Hypothesis draws partly from
# constants it finds in the project's modules, so new code changes what it tries), each
# with the rule that fixed it. Before issue 11 (d700ece) 19 of those 250 failed too.
ONCE_FELL = (
    # torso folded over the rotator's free pitch (0.6-0.7 rad): rotator_pitch_free_tilt
    ((0.0, 0.30, 0.15), "l"),
    ((100.0, 0.0, 12.0), "r"),
    ((1.4116176545465686, 1.7, -0.9660221530228039), "r"),
    # swept 0.5 m behind, torso at 0.45-0.47 rad by touchdown, fell in D or on the way
    # back: swing_reach_behind 0.30 (never ahead of where the sole lifted off)
    ((-37.5, -37.5, 0.0), "l"),
    ((-100.0, -100.0, 0.0), "l"),
    ((-37.5, 37.5, 0.0), "r"),
    ((-37.5, 0.0, 0.0), "l"),
    ((-100.0, 0.0, 0.0), "r"),
    # landed 0.4 m ahead and 0.12 m beside the other sole, fell on the way back:
    # feet_min_apart 0.20
    ((12.0, -37.5, -37.5), "l"),
    ((1.0, 0.5, 0.0), "r"),
    # brushed the floor ahead (landing latch set), lifted, carried back, came down at
    # 0.05 m/s and had not landed: landing_unlatch_height
    ((12.0, 0.0, 0.0), "r"),
    ((12.0, 0.0, 0.0), "l"),
    # landed 0.42 m ahead and 0.27 m out; the pointer brought back 0.44 s after touchdown,
    # while the COM still crossed from the other sole: e_TS the tick after e_DTR, the
    # capture point 0.23 m off the support sole, fell in D: lift_capture_point
    ((12.0, 100.0, 0.0), "l"),
    ((12.0, -37.5, 0.0), "r"),
    # the pointer lowered just after e_TS: the sole never left the floor, its touchdown
    # detector never armed and the robot stayed in single support: abort_before_liftoff
    ((1.3243742462731452, -1.2706285040752108, -0.15420783301978702), "l"),
    # swept far behind and across, clamped to 0.30 m behind and 0.20 m beside the support
    # sole: the left sole landed on the right one's heel and tipped it: keep_apart_after_workspace
    ((-1.1285365713660744, -1.2681684493699996, 0.005998351759313181), "l"),
    ((-1.725, -1.626, -0.19), "l"),
    ((-1.751, -1.731, -0.374), "l"),
    ((-1.193, -0.752, -0.085), "l"),
)


@pytest.mark.parametrize(("target", "side"), ONCE_FELL)
def test_pointers_that_once_toppled_the_robot_or_kept_the_foot_up_now_land(
    target: tuple[float, float, float], side: str
) -> None:
    _assert_it_lands(target, side)


@settings(max_examples=8, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(box, garbage), st.sampled_from(["l", "r"]))
def test_any_pointer_held_three_seconds_then_brought_back_lands_the_foot_without_a_fall(
    target: tuple[float, float, float], side: str
) -> None:
    _assert_it_lands(target, side)


def _assert_it_lands(target: tuple[float, float, float], side: str) -> None:
    """The pointer held 3 s at ``target``, brought back and lowered: no fall, the foot is down
    (a foot that landed out of reach and has not lifted when the pointer is lowered over its
    place steps back late: ``Deviations.late_step_tol``)."""
    session = _hold_and_return(target, side)
    m = session.metrics
    assert not m.fell, f"{target} {side}: {m.fall_reason} at {m.fall_time_s}"
    assert session.controller.mode.value == "D" and m.steps >= 1
