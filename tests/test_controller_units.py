"""Each equation of the controller against its own numerical test (no simulator)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from controller.com_shifter import simulate_cart_table
from controller.config import ComShifter
from controller.linalg import solve
from controller.modes import Mode, ModeInputs, TouchdownDetector, next_mode
from controller.pdik import chan_dubey_weights, pdik
from controller.preview import PreviewController
from controller.references import clamp_to_reach
from controller.rotations import log_rotation, sat, sat_tilt_first

finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(st.floats(1e-3, 1e3), arrays(np.float64, st.integers(1, 6), elements=finite))
def test_saturation_never_exceeds_its_bound_and_keeps_direction(limit: float, x: np.ndarray) -> None:
    y = sat(limit, x)
    assert np.linalg.norm(y) <= limit * (1 + 1e-12)
    if np.linalg.norm(x) <= limit:
        assert np.array_equal(y, x)
    else:
        assert np.allclose(y / np.linalg.norm(y), x / np.linalg.norm(x))


@given(st.floats(1e-3, 1e3), st.tuples(finite, finite, finite))
def test_tilt_first_saturation_keeps_the_tilt_and_gives_the_yaw_what_is_left(limit: float, w: tuple) -> None:
    """``Deviations.swing_tilt_first``: the swing sole's (17d) with a large yaw error still levels it."""
    x, y, z = w
    sx, sy, sz = sat_tilt_first(limit, x, y, z)
    assert math.sqrt(sx * sx + sy * sy + sz * sz) <= limit * (1 + 1e-12)
    tilt = math.hypot(x, y)
    if x * x + y * y + z * z <= limit * limit:
        assert (sx, sy, sz) == (x, y, z)  # within the limit: eq. (18)'s own result
    elif tilt <= limit:
        assert (sx, sy) == (x, y)  # the tilt correction whole, whatever the yaw error
        assert sz * z >= 0.0 and abs(sz) <= abs(z)
        assert math.sqrt(sx * sx + sy * sy + sz * sz) == pytest.approx(limit)  # the yaw takes the rest
    else:
        assert sz == 0.0 and np.allclose([sx, sy], np.array([x, y]) * limit / tilt)


@pytest.mark.parametrize(
    ("R", "expected"),
    [
        (np.eye(3), [0, 0, 0]),
        (np.diag([1.0, -1, -1]), [np.pi, 0, 0]),
        (np.diag([-1.0, 1, -1]), [0, np.pi, 0]),
        (np.diag([-1.0, -1, 1]), [0, 0, np.pi]),
    ],
)
def test_rotation_log_special_cases_of_eq_40(R: np.ndarray, expected: list[float]) -> None:
    assert np.allclose(log_rotation(R), expected)


@settings(max_examples=200)
@given(arrays(np.float64, 3, elements=st.floats(-3.1, 3.1)))
def test_rotation_log_inverts_the_exponential(w: np.ndarray) -> None:
    n = np.linalg.norm(w)
    if n > 3.1:  # (40) returns angles in [0, pi]
        w = w * (3.1 / n)
    assert np.allclose(log_rotation(pin.exp3(w)), w, atol=1e-8)


def _settle_time(t: np.ndarray, r: np.ndarray, target: float, tol: float) -> float:
    outside = np.nonzero(np.abs(r - target) > tol)[0]
    return float(t[outside[-1] + 1])


def test_fig6_kd_of_eq_38_gives_no_ct_zmp_overshoot_and_the_fastest_settling() -> None:
    cfg = ComShifter()
    assert cfg.k_d == pytest.approx(14.75, abs=0.01)
    target, dt = 0.21, 0.005
    runs = {kd: simulate_cart_table(cfg, kd, target, 3.0, dt) for kd in (10.0, cfg.k_d, 20.0)}
    overshoot = {kd: float(np.max(r) - target) for kd, (_, r, _) in runs.items()}
    settle = {kd: _settle_time(t, r, target, 0.02 * target) for kd, (t, r, _) in runs.items()}
    assert overshoot[10.0] == pytest.approx(0.074, abs=0.005)  # ERRATA.md table
    assert overshoot[cfg.k_d] <= 1e-4 and overshoot[20.0] <= 1e-4
    assert settle[cfg.k_d] == pytest.approx(0.77, abs=0.03)
    assert settle[cfg.k_d] < settle[10.0] and settle[cfg.k_d] < settle[20.0]
    t, r, p = runs[cfg.k_d]
    assert t[np.argmax(np.abs(r - target) <= 0.12)] == pytest.approx(0.46, abs=0.02)
    assert np.min(r) == pytest.approx(-0.06, abs=0.01)  # non-minimum phase: first away
    assert np.all(np.diff(p) >= -1e-12)  # the COM itself moves monotonically


def _random_problem(rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    j1, j2 = rng.normal(size=(6, 12)), rng.normal(size=(8, 12))
    return j1, rng.normal(size=6), j2, rng.normal(size=8)


def test_pdik_realises_the_high_priority_task_exactly_when_feasible() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        j1, v1, j2, v2 = _random_problem(rng)
        u = pdik(j1, v1, j2, v2, rng.uniform(0.001, 100, 8), rng.uniform(1, 50, 12))
        assert np.allclose(j1 @ u, v1, atol=1e-9)


def test_pdik_low_priority_improves_with_its_weight() -> None:
    rng = np.random.default_rng(1)
    j1, v1, j2, v2 = _random_problem(rng)
    errs = [np.linalg.norm(j2 @ pdik(j1, v1, j2, v2, np.full(8, w), np.ones(12)) - v2) for w in (0.01, 1, 100)]
    assert errs[0] > errs[1] > errs[2]


@given(st.integers(1, 12), st.integers(0, 12), st.integers(0, 2**32 - 1))
def test_solve_gives_the_values_of_numpy_solve_bit_for_bit(n: int, k: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n)) + n * np.eye(n)
    b = rng.normal(size=n) if k == 0 else rng.normal(size=(n, k))
    x = solve(a, b)
    assert x.shape == b.shape and np.array_equal(x, np.linalg.solve(a, b))
    assert np.allclose(a @ x, b)


def test_solve_of_a_singular_system_gives_nan_not_a_wrong_answer() -> None:
    with pytest.warns(RuntimeWarning, match="invalid value"):
        x = solve(np.zeros((3, 3)), np.ones(3))
    assert np.isnan(x).all()


@pytest.mark.parametrize(("outside", "cap"), [(1.0, np.inf), (1e4, 1e4), (1e4, 0.5)])
def test_chan_dubey_inverse_square_roots_are_numpys_of_the_weights(outside: float, cap: float) -> None:
    """``ChanDubey.inv_sqrt_weights``, what the controller uses, is ``1 / np.sqrt`` of the
    weights bit for bit: inside, beyond and at the thresholds, moving either way."""
    from controller.pdik import ChanDubey

    rng = np.random.default_rng(11)
    q_min, q_max = -rng.uniform(0.2, 1.5, 12), rng.uniform(0.2, 1.5, 12)
    cd = ChanDubey(q_min, q_max, outside, cap)
    for _ in range(300):
        q = rng.uniform(-1.8, 1.8, 12)
        q[:2] = q_min[:2]  # on a threshold
        qdot = rng.normal(0.0, 1.0, 12)
        assert np.array_equal(cd.inv_sqrt_weights(q, qdot), 1.0 / np.sqrt(cd.weights(q, qdot)))


def test_chan_dubey_weight_grows_toward_a_threshold_and_is_one_moving_back() -> None:
    q_min, q_max = np.array([0.0]), np.array([1.0])
    qs = np.array([0.5, 0.7, 0.9, 0.99])
    w_out = [chan_dubey_weights(np.array([q]), np.array([1.0]), q_min, q_max)[0] for q in qs]
    assert w_out[0] == pytest.approx(1.0)
    assert all(a < b for a, b in itertools.pairwise(w_out))
    assert chan_dubey_weights(np.array([0.99]), np.array([-1.0]), q_min, q_max)[0] == 1.0
    assert chan_dubey_weights(np.array([1.2]), np.array([1.0]), q_min, q_max, outside=1e4)[0] == 1e4


def _inputs(**kw) -> ModeInputs:
    base = {
        "left_raised": False,
        "right_raised": False,
        "zmp_error": 1.0,
        "r_lift": 0.1,
        "touchdown_left": False,
        "touchdown_right": False,
    }
    base.update(kw)
    return ModeInputs(**base)


HIP = np.array([0.0, -0.08, 0.72])
ANKLE = 0.08  # the ankle axes above the sole [m] (the paper's robot)


def _clamp(target: np.ndarray, drop: float = 0.0) -> tuple[np.ndarray, bool, bool]:
    return clamp_to_reach(target, HIP, 0.74, 0.36, drop, floor_z=0.0, ankle_height=ANKLE)


def _floor_distance(sole: np.ndarray) -> float:
    """Hip to ankle where a sole target meets the floor (z = 0) [m]."""
    ankle = sole + np.array([0.0, 0.0, ANKLE]) - HIP
    ankle[2] = max(ankle[2], ANKLE - HIP[2])
    return float(np.linalg.norm(ankle))


targets = arrays(np.float64, 3, elements=st.floats(-2.0, 2.0))


@settings(max_examples=300, deadline=None)
@given(targets, st.floats(0.0, 0.1))
def test_a_clamped_target_is_within_reach_where_it_meets_the_floor(target: np.ndarray, drop: float) -> None:
    out, sideways, beyond = _clamp(target, drop)
    assert abs(out[1] - HIP[1]) <= 0.36 + 1e-9 and _floor_distance(out) <= 0.74 + 1e-9
    if not sideways and not beyond:
        assert np.allclose(out, target, atol=1e-12)  # in reach: returned as it is
    if beyond and _floor_distance(target) > 0.74 and drop == 0.0:
        assert _floor_distance(out) == pytest.approx(0.74)  # shortened onto the reach, no shorter


def _on_floor(sole: np.ndarray) -> np.ndarray:
    return np.array([sole[0], sole[1], max(sole[2], 0.0)])  # where the sole stops


@settings(max_examples=300, deadline=None)
@given(targets, arrays(np.float64, 3, elements=st.floats(-1e-4, 1e-4)), st.floats(0.0, 0.1))
def test_the_clamp_is_idempotent_and_continuous(target: np.ndarray, nudge: np.ndarray, drop: float) -> None:
    out = _clamp(target)[0]
    assert np.allclose(_clamp(out)[0], out, atol=1e-9)
    moved = _on_floor(_clamp(target + nudge, drop)[0]) - _on_floor(_clamp(target, drop)[0])
    assert np.linalg.norm(moved) <= 10.0 * np.linalg.norm(nudge) + 1e-9


def test_a_pointer_below_the_ground_is_in_reach_when_the_ground_under_it_is() -> None:
    below = np.array([0.2, -0.16, -0.03])  # pushed 3 cm into the floor to land the foot
    out, sideways, beyond = _clamp(below, 0.1)
    assert np.allclose(out, below, atol=1e-12) and not sideways and not beyond  # keeps pressing down
    far = np.array([0.8, -0.16, -0.03])
    out, _, beyond = _clamp(far, 0.1)
    low = ANKLE - HIP[2] + 0.1  # the floor seen from the hip lowered by 0.1 m
    assert beyond and np.hypot(*(out - HIP)[:2]) == pytest.approx(np.sqrt(0.74**2 - low**2))
    assert out[2] > -0.03  # the hip as it is cannot reach the floor there yet: the foot hovers
    for drop in (0.0, 0.1):  # a pointer dragged forward across the edge of reach
        path = [_on_floor(_clamp(np.array([x, -0.16, -0.03]), drop)[0]) for x in np.arange(0.30, 0.60, 0.001)]
        assert np.max(np.linalg.norm(np.diff(path, axis=0), axis=1)) < 0.002  # no jump
    wide = np.array([0.0, -0.6, 0.05])
    out, sideways, beyond = _clamp(wide, 0.1)
    assert sideways and not beyond and out[1] == pytest.approx(HIP[1] - 0.36)


def test_mode_machine_follows_fig_4_and_ignores_what_a_mode_does_not_allow() -> None:
    assert next_mode(Mode.D, _inputs(right_raised=True), True).mode is Mode.TL
    assert next_mode(Mode.D, _inputs(left_raised=True), True).mode is Mode.TR
    both = next_mode(Mode.D, _inputs(left_raised=True, right_raised=True), True)
    assert both.mode is Mode.D and "both" in both.status
    assert next_mode(Mode.TL, _inputs(right_raised=True, zmp_error=0.05), True).mode is Mode.SL
    assert next_mode(Mode.TL, _inputs(right_raised=False), True).mode is Mode.D  # abort
    assert next_mode(Mode.TL, _inputs(right_raised=False), False).mode is Mode.TL  # the paper
    # support foot's pointer raised, or the support foot "touching down": ignored
    assert next_mode(Mode.SL, _inputs(left_raised=True, touchdown_left=True), True).mode is Mode.SL
    assert next_mode(Mode.SL, _inputs(touchdown_right=True), True).mode is Mode.D
    assert next_mode(Mode.SR, _inputs(touchdown_left=True), True).event == "e_SDR"


def test_e_ts_waits_for_the_capture_point_and_a_grounded_swing_sole_can_still_abort() -> None:
    # Deviations.lift_capture_point: the ZMP within r_lift, the COM still moving away
    moving = _inputs(right_raised=True, zmp_error=0.05, capture_error=0.2)
    assert next_mode(Mode.TL, moving, True).mode is Mode.TL
    # Deviations.abort_before_liftoff: lowered before the sole left the floor
    lowered = _inputs(right_raised=False, swing_grounded=True)
    assert next_mode(Mode.SL, lowered, True, True).event == "abort"
    assert next_mode(Mode.SL, lowered, True, False).mode is Mode.SL  # the paper: the lift completes
    assert next_mode(Mode.SL, _inputs(right_raised=False), True, True).mode is Mode.SL  # in the air: no abort
    assert next_mode(Mode.SR, _inputs(left_raised=True, swing_grounded=True), True, True).mode is Mode.SR
    # Deviations.late_step_tol: lowered away from the foot, a step the robot was late for
    late = _inputs(right_raised=False, swing_grounded=True, moved=True)
    assert next_mode(Mode.SL, late, True, True).mode is Mode.SL
    assert next_mode(Mode.TL, _inputs(right_raised=False, moved=True), True).mode is Mode.TL


def test_touchdown_needs_an_unloaded_sole_first_and_a_sustained_load() -> None:
    td = TouchdownDetector(True, arm_n=30, arm_s=0.1, fire_n=100, fire_samples=4)
    assert not any(td.update(150.0, 0.005) for _ in range(50))  # still loaded after lift
    for _ in range(20):
        td.update(0.0, 0.005)
    assert td.armed
    assert [td.update(f, 0.005) for f in (300, 300, 0, 300, 300, 300, 300)] == [False] * 6 + [True]


def test_preview_control_reaches_the_step_after_the_fifo_delay_with_no_steady_error() -> None:
    dt, step_at = 0.005, 0.57
    for n, lift_at in ((240, 1.20), (120, 0.60)):
        pc = PreviewController(0.765, dt, n)
        zmp = []
        for k in range(int(4.0 / dt)):
            ref = np.array([0.0, 0.0]) if k * dt < step_at else np.array([-0.21, 0.0])
            pc.step(ref, np.zeros(2), np.zeros(2))
            zmp.append(float(pc.c @ pc.x[0]))
        t = np.arange(len(zmp)) * dt
        zmp = np.array(zmp)
        reached = t[np.argmax(np.abs(zmp + 0.21) <= 0.12)] - step_at
        assert reached == pytest.approx(lift_at, abs=0.03)  # ERRATA.md: N T
        assert abs(zmp[-1] + 0.21) < 1e-3


def test_a_bad_configuration_is_refused_with_what_to_change() -> None:
    from controller.config import ComShifter, ControllerConfig
    from controller.errors import ConfigError

    with pytest.raises(ConfigError, match="choose one of"):
        ControllerConfig(com_generator="mpc")
    with pytest.raises(ConfigError, match=r"eq\. 38"):
        ControllerConfig(com=ComShifter(k_p=5.0))
    with pytest.raises(ConfigError, match="choose one of"):
        ControllerConfig.default().with_dev(rotator_zmp="raw")
