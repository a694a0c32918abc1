"""Reference generator (15a), (15d) and the keep-apart rule of the swing target."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from controller.modes import Mode
from controller.references import keep_feet_apart, swing_reference, zmp_reference

P_L, P_R = np.array([0.1, 0.16, 0.0]), np.array([-0.1, -0.16, 0.01])
LENGTH, WIDTH = 0.30, 0.24  # the sole's size (BodyRotator.foot_length/width)


def test_eq_15a_midpoint_in_double_support_the_support_sole_else() -> None:
    assert np.allclose(zmp_reference(Mode.D, P_L, P_R), [0.0, 0.0])
    for mode in (Mode.TL, Mode.SL):
        assert np.allclose(zmp_reference(mode, P_L, P_R), P_L[:2])
    for mode in (Mode.TR, Mode.SR):
        assert np.allclose(zmp_reference(mode, P_L, P_R), P_R[:2])


def test_eq_15d_the_swing_pointer_in_single_support_the_grounded_sole_else() -> None:
    dev_l, dev_r = np.array([0.3, 0.2, 0.1]), np.array([0.2, -0.3, 0.05])
    assert np.allclose(swing_reference(Mode.SL, P_L, P_R, dev_l, dev_r), dev_r)
    assert np.allclose(swing_reference(Mode.SR, P_L, P_R, dev_l, dev_r), dev_l)
    assert np.allclose(swing_reference(Mode.SL, P_L, P_R, dev_l, None), P_R)  # no pointer yet: hold
    for mode in (Mode.D, Mode.TL):
        assert np.allclose(swing_reference(mode, P_L, P_R, dev_l, dev_r), P_R)  # the grounded "S" foot
    assert np.allclose(swing_reference(Mode.TR, P_L, P_R, dev_l, dev_r), P_L)


def _apart(target: np.ndarray, support: np.ndarray, side: float, min_apart: float = 0.0) -> np.ndarray:
    return keep_feet_apart(target, support, side, LENGTH, WIDTH, min_apart=min_apart)


def test_a_target_on_the_support_sole_is_moved_beside_it_on_its_own_side() -> None:
    support = np.array([0.2, 0.16, 0.0])
    out = _apart(support + np.array([0.05, 0.0, -0.03]), support, -1.0)  # right foot onto the left
    assert np.allclose(out, [0.25, 0.16 - (WIDTH + 0.02), -0.03])  # only y moves: 2 cm gap
    out = _apart(np.array([0.0, 0.5, 0.05]), np.array([0.0, -0.16, 0.0]), 1.0)  # left, already apart
    assert np.allclose(out, [0.0, 0.5, 0.05])
    out = _apart(np.array([0.7, 0.3, 0.05]), support, -1.0)  # ahead of it but across its line
    assert np.allclose(out, [0.7, 0.16, 0.05])  # 0.18 m past the toe: kept on its own side of the line
    out = _apart(np.array([0.57, 0.3, 0.05]), support, -1.0)  # 5 cm past the toe + gap: half the taper
    assert np.allclose(out, [0.57, 0.16 - 0.5 * (WIDTH + 0.02), 0.05])
    out = _apart(np.array([0.7, 0.3, 0.05]), support, -1.0, min_apart=0.12)  # Deviations.feet_min_apart
    assert np.allclose(out, [0.7, 0.16 - 0.12, 0.05])


def test_the_keep_apart_target_moves_continuously_as_the_pointer_passes_the_toe() -> None:
    support = np.array([0.0, 0.16, 0.0])
    path = [_apart(np.array([x, 0.3, 0.05]), support, -1.0) for x in np.arange(0.0, 0.8, 0.001)]
    assert np.max(np.linalg.norm(np.diff(path, axis=0), axis=1)) < 0.004  # no jump (slope 2.6 at most)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, 3, elements=st.floats(-1.0, 1.0)), st.sampled_from([1.0, -1.0]))
def test_a_kept_apart_target_never_overlaps_the_support_sole_nor_crosses_its_line(
    target: np.ndarray, side: float
) -> None:
    support = np.array([0.1, -0.05, 0.0])
    out = _apart(target, support, side)
    dy = side * (out[1] - support[1])
    assert dy >= -1e-12  # on its own side
    assert abs(out[0] - support[0]) >= LENGTH + 0.02 or dy >= WIDTH + 0.02 - 1e-12  # footprints 2 cm apart
    assert out[0] == target[0] and out[2] == target[2]
