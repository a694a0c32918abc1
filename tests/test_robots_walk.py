"""The same controller walks another robot: each robot's shipped tracks (recordings/NAME/,
written for its stance by scripts/make_tracks.py), closed loop with sensor noise and model
errors: no fall, every step the track asks for, every landing within 2 cm of its pointer,
every lift within twice the ideal cart-table time, and standing 3 s after the track ends.

One seed per track here (a different one per track, so the suite covers seeds 0-4 across
them); the sweep over seeds 0-4 of every track and the any-pointer property test on each
robot is ``python scripts/robots_walk.py`` (its results: assets/robots/README.md). A track a
robot cannot walk is not here: the README says what it does instead, measured.
"""

from __future__ import annotations

import numpy as np
import pytest

from app.paths import shipped_tracks
from app.replay.replay import session_from_track
from app.robots.sizes import robot_dimensions
from app.session.loop import SessionConfig
from controller import ControllerConfig
from controller.com_shifter import simulate_cart_table

LANDING_TOLERANCE_M = 0.02
# (robot, shipped track, steps it asks for, seed); seeds differ per track
WALKED = (
    ("talos", "stand_10s", 0, 0),
    ("talos", "lift_hold_right", 1, 1),
    ("talos", "walk_forward_6", 6, 2),
    ("talos", "side_steps_2", 2, 3),
    ("g1", "stand_10s", 0, 4),
    ("g1", "lift_hold_right", 1, 0),  # lands, then stands 4 s (it fell 2.3-2.6 s after landing before)
    ("g1", "side_steps_2", 2, 3),  # the second transfer waits for the COM to settle (Deviations.transfer_settle_speed)
    ("g1", "turn_in_place_90", 4, 1),
)  # the G1's walk_forward_6 and stairs fall: assets/robots/README.md
STAND_AFTER_S = 3.0  # the robot still stands this long after the track's last sample


def ideal_lift_time(robot: str) -> float:
    """[s]: the CT-ZMP of the robot's sized COM shifter (37)-(38), from rest, comes within
    r_lift of a reference stepped by half the stance (the cart-table model, as Fig. 6)."""
    cfg = ControllerConfig.default().sized_for(robot_dimensions(robot), robot)
    half = robot_dimensions(robot).stance_width / 2
    r_lift = min(cfg.rotator.foot_width / 2, cfg.dev.r_lift_fraction * half)
    t, ct, _ = simulate_cart_table(cfg.com, cfg.com.k_d, half, 5.0, cfg.dt)
    return float(t[np.argmax(np.abs(ct - half) <= r_lift)])


@pytest.mark.parametrize(("robot", "track", "steps", "seed"), WALKED)
def test_the_robot_walks_its_shipped_track(robot: str, track: str, steps: int, seed: int) -> None:
    cfg = SessionConfig.seeded(ControllerConfig.default(), seed, None, robot)
    assert cfg.model_errors.seed == seed and cfg.sim.noise, "sensor noise and model errors on"
    session = session_from_track(shipped_tracks(robot) / f"{track}.mcap", cfg)
    session.run_until(session.source.duration + STAND_AFTER_S)
    m = session.metrics
    assert not m.fell, f"{robot} {track} seed {seed}: {m.fall_reason} at {m.fall_time_s} s"
    assert m.steps == steps, f"{m.steps} of {steps} steps"
    assert len(m.landing_error_m) == steps
    assert max(m.landing_error_m, default=0.0) <= LANDING_TOLERANCE_M, f"landings {m.landing_error_m} m"
    limit = 2.0 * ideal_lift_time(robot)
    assert max(m.time_to_lift_s, default=0.0) <= limit, f"lifts {m.time_to_lift_s} s, limit {limit:.2f} s"


def test_the_g1s_second_transfer_falls_without_waiting_for_the_com_to_settle() -> None:
    """Without ``Deviations.transfer_settle_speed`` the transfer onto the sole that has just
    landed starts while (37) still carries the COM toward it, and the G1 falls over that sole."""
    sized = ControllerConfig.default().sized_for(robot_dimensions("g1"), "g1")
    assert sized.dev.transfer_settle_speed < 0.1
    for settle, falls in ((None, True), (sized.dev.transfer_settle_speed, False)):
        cfg = SessionConfig.seeded(sized.with_dev(transfer_settle_speed=settle), 0, None, "g1")
        session = session_from_track(shipped_tracks("g1") / "side_steps_2.mcap", cfg)
        session.run_until(session.source.duration + 1.0)
        m = session.metrics
        assert m.fell == falls, f"transfer_settle_speed={settle}: fell {m.fell} at {m.fall_time_s} s"
        assert m.steps == (1 if falls else 2)
