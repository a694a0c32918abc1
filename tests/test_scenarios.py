"""The paper's scenarios as tests: each figure to reach, asserted on the scenario run."""

from __future__ import annotations

import json

import pytest

from app.paper.scenarios import run_scenario


@pytest.fixture(scope="module")
def s2(tmp_path_factory) -> dict:
    return run_scenario(2, tmp_path_factory.mktemp("s2"))


def test_scenario2_com_shifter_lifts_fast_with_no_steady_error(s2) -> None:
    assert s2["time_to_lift_s"]["com_shifter"] <= 0.55
    assert s2["steady_state_zmp_error_m"]["com_shifter"] < 0.01


def test_scenario2_preview_control_is_slower_and_n120_is_faster_than_n240(s2) -> None:
    t = s2["time_to_lift_s"]
    assert t["preview_240"] >= 2 * t["com_shifter"]
    assert t["com_shifter"] < t["preview_120"] < t["preview_240"]


def test_scenario3_reaches_sr_at_every_timing_without_falling(tmp_path) -> None:
    m = run_scenario(3, tmp_path)
    for timing in ("1.2s", "1.7s", "2.2s"):
        d = m[timing]["default"]
        assert d["reached_SR"] and not d["fell"], timing
    assert (tmp_path / "scenario3_switch.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "scenario3_metrics.json").read_text())["scenario"] == 3


def test_an_unknown_scenario_is_refused_with_the_choices(tmp_path) -> None:
    with pytest.raises(ValueError, match="choose 1, 2, 3 or 4"):
        run_scenario(5, tmp_path)


@pytest.fixture(scope="module")
def s4(tmp_path_factory) -> dict:
    from app.paper.scenarios import scenario4

    return scenario4(tmp_path_factory.mktemp("s4"), seeds=(0, 1, 2))


def test_scenario4_fast_swings_do_not_fall_and_the_feet_move_alike(s4) -> None:
    for axis in ("swing_x", "swing_y"):
        assert not any(s4[axis]["fell"].values())
        assert s4[axis]["foot_rms_difference_m"] < 0.02


def test_scenario4_body_rotator_halves_the_zmp_error(s4) -> None:
    for axis in ("swing_x", "swing_y"):
        rms = s4[axis]["zmp_error_rms_m"]
        assert rms["body_rotator_on"] <= 0.5 * rms["body_rotator_off"], axis


def test_scenario1_crosses_the_obstacle_without_touching_it(tmp_path) -> None:
    m = run_scenario(1, tmp_path)
    assert not m["default"]["fell"] and m["default"]["steps"] == 3
    assert m["default"]["crossed"] and m["default"]["swing_obstacle_contacts"] == 0
    assert m["default"]["min_zmp_margin_m"] > -0.02  # inside the feet, up to the cells' noise
    for figure in ("scenario1_zmp_com.png", "scenario1_snapshots.png"):
        assert (tmp_path / figure).stat().st_size > 10_000
