"""Falls found by driving the browser app with the mouse, reproduced headless as pointer
tracks: the real simulator and controller, on simulation time. Each once threw the robot."""

from __future__ import annotations

import numpy as np

from app.paths import resolve_track
from app.replay.loading import load_recording
from app.session.loop import Session, SessionConfig
from app.session.sources import SampleSource
from app.tracks.builder import TrackBuilder
from app.tracks.format import read_track


def _run(samples, cfg: SessionConfig, until: float) -> Session:
    session = Session(SampleSource(samples), cfg)
    session.run_until(until, stop_after_fall=0.5)
    return session


def test_a_trailing_foot_lifted_high_after_taking_over_a_walk_lands():
    """The browser's take-over of the 6-step walk after two steps: the mouse lifted the
    trailing right foot slowly to 0.2 m (0.2 m behind the support foot), held it while the
    camera moved, carried it 6 cm forward and lowered it; the robot fell during the carry."""
    track = resolve_track("walk_forward_6")
    cfg, _, _ = load_recording(track)
    taken = [s for s in read_track(track) if s.t < 6.3]  # two steps, replayed
    b = TrackBuilder(t=6.3, pos={s.side: np.array(s.position) for s in taken})
    x, y, _ = b.hold(1.0).pos["r"]
    b.move("r", (x, y, 0.197), 6.0).hold(2.0).move("r", (x + 0.06, y, 0.197), 2.5).hold(0.5)
    b.move("r", (x + 0.06, y, -0.15), 2.0).hold(2.0)
    s = _run(taken + b.samples, cfg, b.t + 0.5)
    assert not s.metrics.fell, s.metrics.fall_reason
    assert s.metrics.steps == 3
    assert np.linalg.norm(s.sim.sole_position("r")[:2] - (x + 0.06, y)) < 0.03  # it landed where asked


def test_a_lifted_foot_turned_toe_in_and_held_high_ahead_lands():
    """The browser's turning step: the right foot lifted 0.2 m, carried 0.2 m ahead, turned
    20 degrees toe-in by its ring and held there 4 s; the robot fell before it was lowered."""
    b = TrackBuilder().hold(1.0)
    b.move("r", (0.0, -0.16, 0.2), 0.6).hold(1.0).move("r", (0.2, -0.16, 0.2), 0.8).hold(0.3)
    b.move("r", (0.2, -0.16, 0.2), 0.5, yaw=0.35).hold(4.0)
    b.move("r", (0.2, -0.16, -0.1), 0.8).hold(2.0)
    s = _run(b.samples, SessionConfig(), b.t + 0.5)
    assert not s.metrics.fell, s.metrics.fall_reason
    assert s.metrics.steps == 1
    r = s.sim.data.site_xmat[s.sim.sole_site["r"]]
    assert abs(np.arctan2(r[3], r[0]) - 0.35) < 0.05  # it landed turned as asked
