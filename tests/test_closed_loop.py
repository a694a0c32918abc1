"""Closed loop in the real simulator with the real controller, model errors and noise on."""

from __future__ import annotations

import math

import pytest

from app.paths import RECORDINGS
from app.replay.replay import replay


@pytest.fixture(scope="module")
def runs() -> dict[str, dict]:
    names = (
        "stand_10s",
        "lift_hold_right",
        "steps_in_place_4",
        "walk_forward_6",
        "side_steps_2",
        "careless_fast_swing",
        "careless_out_of_reach",
        "careless_high_pointer",
    )
    return {n: replay(RECORDINGS / f"{n}.mcap") for n in names}


def _modes(summary: dict) -> list[str]:
    return [m for _, m in summary["modes"]]


def test_stands_ten_seconds_with_the_zmp_inside_the_feet(runs) -> None:
    s = runs["stand_10s"]
    assert not s["fell"] and s["duration_s"] >= 10.0
    assert _modes(s) == ["D"]
    assert s["min_zmp_margin_m"] > 0.03


def test_lifts_a_foot_within_0_55_s_and_holds_it(runs) -> None:
    s = runs["lift_hold_right"]
    assert not s["fell"]
    assert _modes(s) == ["D", "TL", "SL", "D"]
    assert len(s["time_to_lift_s"]) == 1 and 0.2 < s["time_to_lift_s"][0] <= 0.55
    sl = next(t for t, m in s["modes"] if m == "SL")
    d = [t for t, m in s["modes"] if m == "D"][1]
    assert d - sl > 3.0  # held on one leg for the whole hold


def test_steps_in_place_with_the_mode_sequence_of_fig_4(runs) -> None:
    s = runs["steps_in_place_4"]
    assert not s["fell"] and s["steps"] == 4
    assert _modes(s) == ["D", "TL", "SL", "D", "TR", "SR", "D", "TL", "SL", "D", "TR", "SR", "D"]
    assert all(t <= 0.55 for t in s["time_to_lift_s"])
    assert max(s["landing_error_m"]) < 0.02  # the foot lands where the pointer put it


def _near(actual: list[float], expected: tuple[float, float], tol: float) -> bool:
    return abs(actual[0] - expected[0]) <= tol and abs(actual[1] - expected[1]) <= tol


def test_walks_six_steps_forward(runs) -> None:
    s = runs["walk_forward_6"]
    assert not s["fell"] and s["steps"] == 6
    assert _modes(s)[:7] == ["D", "TL", "SL", "D", "TR", "SR", "D"]
    assert max(s["landing_error_m"]) < 0.02  # leg odometry over six steps included
    feet = s["feet_final"]  # the track's last pointers: left (1.2, 0.16), right (1.0, -0.16)
    assert _near(feet["left"], (1.2, 0.16), 0.02) and _near(feet["right"], (1.0, -0.16), 0.02)
    assert abs(s["heading_rad"]) < 0.02  # a track without yaw turns nothing


def test_side_steps(runs) -> None:
    s = runs["side_steps_2"]
    assert not s["fell"] and s["steps"] == 2
    assert max(s["landing_error_m"]) < 0.02  # a 0.42 m stance is within the hip's abduction


def test_survives_a_fast_swing_of_the_foot_in_single_support(runs) -> None:
    s = runs["careless_fast_swing"]
    assert not s["fell"] and s["steps"] == 1
    assert s["min_zmp_margin_m"] > -0.02  # the ZMP stays on the foot, up to sensor noise


def test_a_pointer_far_out_of_reach_still_lands_the_foot(runs) -> None:
    s = runs["careless_out_of_reach"]
    assert not s["fell"] and s["steps"] == 1  # landed at the edge of reach, knee bent
    left, right = s["feet_final"]["left"], s["feet_final"]["right"]
    assert _near(left, (0.0, 0.16), 0.015)  # the support foot stayed where it was
    assert 0.3 < right[0] < 0.6 and right[1] < left[1] - 0.15  # forward toward (1.0, -0.16), on its side
    assert abs(right[2]) < 0.005  # on the floor


def test_a_step_requested_right_after_touchdown_does_not_fall() -> None:
    from app.session.loop import SessionConfig
    from controller import ControllerConfig

    for seed in range(5):
        cfg = SessionConfig.seeded(ControllerConfig.default(), seed)
        s = replay(RECORDINGS / "careless_quick_steps.mcap", cfg)
        assert not s["fell"] and s["steps"] == 4, f"seed {seed}"
        assert max(s["landing_error_m"]) < 0.02, f"seed {seed}"
        feet = s["feet_final"]  # four 0.1 m steps: left at 0.4, right at 0.3
        assert _near(feet["left"], (0.4, 0.16), 0.03) and _near(feet["right"], (0.3, -0.16), 0.03), f"seed {seed}"


def test_a_pointer_held_high_ahead_then_behind_does_not_topple_the_robot(runs) -> None:
    """The swing workspace: without it this track falls in 3.4 s (seed 0)."""
    s = runs["careless_high_pointer"]
    assert not s["fell"] and s["steps"] == 1
    assert _near(s["feet_final"]["right"], (0.0, -0.16), 0.015) and abs(s["feet_final"]["right"][2]) < 0.005


def test_a_foot_sent_onto_the_other_lands_beside_it() -> None:
    """keep_feet_apart closed loop: without it the right sole lands on top of the left one."""
    from app.session.loop import Session
    from app.session.sources import SampleSource
    from app.tracks.builder import TrackBuilder

    b = TrackBuilder().hold(1.0).step("r", 0.05, 0.16)  # the right pointer onto the left sole
    session = Session(SampleSource(b.samples))
    session.run_until(session.source.duration + 0.5)
    s = session.metrics.summary()
    assert not s["fell"] and s["steps"] == 1
    right = s["feet_final"]["right"]
    assert _near(right, (0.05, 0.16 - 0.26), 0.015) and abs(right[2]) < 0.005  # 2 cm beside, on the floor


def test_a_foot_lands_softly() -> None:
    """The landing sole's load until e_SD (its first 20 ms on the ground) stays far below
    the ~1200 N impact of a sole driven at the pointer 3 cm under the floor."""
    from app.replay.replay import session_from_track
    from app.session.loop import Session

    peak = {"load": 0.0}

    def watch(session: Session, out) -> None:
        if out.mode.single:
            peak["load"] = max(peak["load"], float(session.sim.mean_wrench(out.mode.other)[0]))

    session = session_from_track(RECORDINGS / "steps_in_place_4.mcap")
    session.listeners.append(watch)
    session.run_until(session.source.duration)
    assert session.metrics.steps == 4 and peak["load"] < 600.0  # the robot weighs 638 N


def test_replay_is_deterministic_bit_for_bit() -> None:
    a = replay(RECORDINGS / "lift_hold_right.mcap")
    b = replay(RECORDINGS / "lift_hold_right.mcap")
    assert a["final_state_sha256"] == b["final_state_sha256"]


def _turning_run(track: str, seed: int = 0) -> tuple[dict, list[tuple[str, float, float]], list[int]]:
    """Replay ``track``; per landing: the landed side, its true sole heading and the torso's
    [rad]; and how many control steps the two soles touched each other."""
    from app.session.loop import Session, SessionConfig
    from controller import ControllerConfig

    landings: list[tuple[str, float, float]] = []
    touching = [0]

    def watch(session: Session, out) -> None:
        sim = session.sim
        if out.event in ("e_SDL", "e_SDR"):
            side = "r" if out.event == "e_SDL" else "l"  # e_SDL: the right sole came down in SL
            landings.append((side, sim.heading(sim.sole_site[side]), sim.heading(sim.imu_site)))
        sole_geoms = {sim.sole_geom["l"], sim.sole_geom["r"]}
        n = sim.data.ncon
        pairs = zip(sim.data.contact.geom1[:n].tolist(), sim.data.contact.geom2[:n].tolist(), strict=True)
        touching[0] += any({g1, g2} == sole_geoms for g1, g2 in pairs)

    s = replay(
        RECORDINGS / f"{track}.mcap",
        SessionConfig.seeded(ControllerConfig.default(), seed),
        on_session=lambda session: session.listeners.append(watch),
    )
    return s, landings, touching


def test_turns_in_place_by_90_degrees_in_four_steps() -> None:
    """turn_in_place_90 asks the left sole for 30, the right for 60, the left for 90 and the
    right for 90 degrees; each lands within 1 degree of it and the torso follows the mean of
    the soles (Deviations.turning). The paper's R_S_ref = R_B_ref = I turns nothing."""
    s, landings, touching = _turning_run("turn_in_place_90")
    assert not s["fell"] and s["steps"] == 4 and touching == [0]
    assert [side for side, _, _ in landings] == ["l", "r", "l", "r"]
    assert [round(math.degrees(h)) for _, h, _ in landings] == pytest.approx([30, 60, 90, 90], abs=1.5)
    assert max(abs(e) for e in s["landing_yaw_error_rad"]) < 0.02
    assert max(s["landing_error_m"]) < 0.02
    assert math.degrees(s["heading_rad"]) == pytest.approx(90.0, abs=2.0)  # the torso faces the new way
    left, right = s["feet_final"]["left"], s["feet_final"]["right"]  # turned about the start's midpoint
    assert _near(left, (-0.20, 0.0), 0.03) and _near(right, (0.20, 0.0), 0.03)


def test_a_track_without_yaw_is_not_turned_by_the_turning_rule() -> None:
    s, landings, _ = _turning_run("steps_in_place_4")
    assert max(abs(math.degrees(h)) for _, h, _ in landings) < 1.0 and abs(math.degrees(s["heading_rad"])) < 1.0


def test_walks_a_closed_square_and_comes_back_within_10_cm() -> None:
    """Four sides of 0.6 m, each followed by a 90-degree turn in place: 32 steps. The soles'
    headings at the four corners (after each turn) are 90, 180, -90 and 0 degrees."""
    s, landings, touching = _turning_run("walk_square")
    assert not s["fell"] and s["steps"] == 32 and touching == [0]
    corners = [landings[k][1] for k in (7, 15, 23, 31)]  # the last landing of each turn
    for h, want in zip(corners, (90.0, 180.0, -90.0, 0.0), strict=True):
        assert abs((math.degrees(h) - want + 180.0) % 360.0 - 180.0) < 2.0
    assert max(abs(e) for e in s["landing_yaw_error_rad"]) < 0.03
    assert max(s["landing_error_m"]) < 0.025
    left, right = s["feet_final"]["left"], s["feet_final"]["right"]
    mid = ((left[0] + right[0]) / 2, (left[1] + right[1]) / 2)
    assert math.hypot(*mid) < 0.10  # back where it started (the track's end: (0, 0), 0.40 m stance)
    assert abs(math.degrees(s["heading_rad"])) < 3.0


def test_climbs_the_stairs_up_and_down() -> None:
    """Terrain ``stairs`` (three 8 cm steps up to a landing and three down): every sole lands
    on the tread it was sent to, without striking a riser, and the COM height follows the
    level of the support sole (Deviations.ground_map, com_height_follows_ground)."""
    from app.replay.replay import session_from_track
    from app.session.loop import Session

    levels, com_z = [], []

    def watch(session: Session, out) -> None:
        if out.event in ("e_SDL", "e_SDR"):
            levels.append(round(float(session.sim.sole_position("r" if out.event == "e_SDL" else "l")[2]), 3))
        com_z.append(float(session.sim.com()[2]))

    session = session_from_track(RECORDINGS / "stairs.mcap")
    session.listeners.append(watch)
    session.run_until(session.source.duration + 0.5)
    s = session.metrics.summary()
    assert not s["fell"] and s["steps"] == 12
    assert s["sole_riser_contacts"] == 0
    treads = [0.08, 0.08, 0.16, 0.16, 0.24, 0.24, 0.16, 0.16, 0.08, 0.08, 0.0, 0.0]
    assert levels == pytest.approx(treads, abs=0.01)
    h_g = 0.765
    assert max(com_z) == pytest.approx(0.24 + h_g, abs=0.03)  # on the landing
    assert com_z[-1] == pytest.approx(h_g, abs=0.02)  # back on the floor
    assert max(s["landing_error_m"]) < 0.04  # leg odometry drifts on the stairs (model errors)
