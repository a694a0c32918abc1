"""What ``/state`` says of a tick: the load cells as the controller read them, the clamps."""

from __future__ import annotations

import json

import numpy as np

from app.paths import RECORDINGS
from app.recorder.recorder import Recorder
from app.recorder.state import STATE_TOPIC
from app.session.loop import Session, SessionConfig
from app.session.sources import SampleSource
from app.tracks.builder import TrackBuilder
from app.tracks.format import read_track
from app.tracks.mcap_reader import read_mcap
from controller import ControllerConfig
from controller.model import CELL_NAMES


def test_the_recorded_load_cells_are_the_readings_the_controller_got_noise_included(tmp_path) -> None:
    track = TrackBuilder().hold(0.3).step("r", 0.1, -0.16, wait=0.6, pause=0.3).samples
    session = Session(SampleSource(track), SessionConfig.seeded(ControllerConfig.default(), 3, "flat"))
    read: list[np.ndarray] = []
    session.listeners.append(lambda s, _out: read.append(np.r_[s.reading.cells_left, s.reading.cells_right]))
    rec = Recorder(session, tmp_path / "s.mcap")
    session.listeners.append(rec)
    session.run_until(track[-1].t + 0.3)
    rec.close()
    states = [json.loads(m) for _, m in read_mcap(tmp_path / "s.mcap").messages[STATE_TOPIC]]
    recorded = np.array([[st[f"cells_{s}"][c] for s in "lr" for c in CELL_NAMES] for st in states])
    assert recorded.shape == (len(read), 8) and session.metrics.steps == 1
    np.testing.assert_allclose(recorded, np.array(read), atol=1e-6)  # "%.6f"; the noise is some newtons


def test_a_recording_goes_on_while_the_reach_rule_clamps_a_pointer_out_of_reach(tmp_path) -> None:
    """careless_out_of_reach drags the right pointer 1.5 m ahead and 1.2 m sideways: ``/state``
    says ``"clamped": true`` and the recorder keeps writing (a NumPy bool once stopped it)."""
    session = Session(SampleSource(read_track(RECORDINGS / "careless_out_of_reach.mcap")), SessionConfig())
    rec = Recorder(session, tmp_path / "s.mcap")
    session.listeners.append(rec)
    session.run_until(session.source.duration)
    rec.close()
    assert rec.error is None, rec.error
    states = [json.loads(m) for _, m in read_mcap(tmp_path / "s.mcap").messages[STATE_TOPIC]]
    assert len(states) == rec.ticks and any(st["clamped"] for st in states)
