"""A session taken over from a replay, recorded from the replay's start: Record after Take over
does not restart the robot, and the file replays the whole session bit for bit."""

from __future__ import annotations

import json

import numpy as np

from app.live.server import LiveApp, LiveSettings
from app.recorder.state import STATE_TOPIC
from app.replay.verify import replay_file
from app.session.pointers import PointerMessage
from app.tracks.mcap_reader import read_mcap


def _run(app: LiveApp, seconds: float) -> None:
    """The live loop's own steps, on this thread and without the wall clock: the commands
    the page submitted, then one tick, ``seconds`` long."""
    for _ in range(round(seconds / app.loop.period)):
        app.loop._apply_commands()
        app.loop._tick(0.0)


def test_record_after_take_over_records_from_the_replays_start_and_replays_bit_for_bit(tmp_path) -> None:
    app = LiveApp(LiveSettings(), record_dir=tmp_path)
    app.start_replay("walk_forward_6")
    _run(app, 3.0)
    app.take_over()
    _run(app, 0.3)
    session = app.loop.session
    steps0 = session.metrics.steps
    # The browser drives the trailing foot a step forward, then Record, then another step.
    side = "r" if session.sim.sole_position("r")[0] <= session.sim.sole_position("l")[0] else "l"
    p = session.sim.sole_position(side).copy()
    for dp, hold in (((0, 0, 0.1), 1.0), ((0.25, 0, 0.1), 0.6), ((0.25, 0, 0), 1.2)):
        app.mailbox.offer(side, PointerMessage(p + np.array(dp)), "browser")
        _run(app, hold)
    t_record = session.time
    app.record()
    _run(app, 0.2)
    assert app.loop.session is session and session.time > t_record, "Record restarted the robot"
    other = "l" if side == "r" else "r"
    q = session.sim.sole_position(other).copy()
    for dp, hold in (((0, 0, 0.1), 1.0), ((0.25, 0, 0.1), 0.6), ((0.25, 0, 0), 1.2)):
        app.mailbox.offer(other, PointerMessage(q + np.array(dp)), "browser")
        _run(app, hold)
    path = app.recording.stop(wait=True)
    live_final = session.sim.state_sha256()
    assert session.metrics.steps >= steps0 + 2 and not session.metrics.fell  # the operator's two steps

    contents = read_mcap(path)
    meta = contents.metadata["recording"]
    assert contents.metadata["end"]["ticks"] == str(len(contents.messages[STATE_TOPIC]))  # the file's own
    assert "taken over from a replay of walk_forward_6 at t = 3.0" in meta["note"]
    first_state = json.loads(contents.messages[STATE_TOPIC][0][1])
    assert abs(first_state["t"] - t_record) < 0.006  # the state from Record on ...
    assert contents.messages["/pointer/right"][0][0] < 1e9  # ... the pointers from the replay's start

    s = replay_file(path, verify=True)
    assert s["verified"] is True and s["final_state_matches"] is True, s.get("first_divergence")
    assert s["compared_ticks"] == s["recorded_ticks"] > 500
    assert s["final_state_sha256"] == live_final
    assert s["steps"] == session.metrics.steps


def test_record_in_a_plain_live_session_still_restarts_it(tmp_path) -> None:
    app = LiveApp(LiveSettings(), record_dir=tmp_path)
    _run(app, 0.5)
    session = app.loop.session
    app.record()
    _run(app, 0.2)
    assert app.loop.session is not session and abs(app.loop.session.time - 0.2) < 1e-6
    path = app.recording.stop(wait=True)
    assert json.loads(read_mcap(path).messages[STATE_TOPIC][0][1])["tick"] == 0


def test_record_clicked_twice_or_record_then_stop_before_the_loop_runs(tmp_path) -> None:
    """The page's button toggles: a second click before the loop ran the first is a Stop, and
    a second Record of a session already recorded does nothing; each file ends whole."""
    app = LiveApp(LiveSettings(), record_dir=tmp_path)
    app.start_replay("walk_forward_6")
    _run(app, 1.0)
    app.take_over()
    _run(app, 0.1)
    app.record()
    app.record()
    _run(app, 0.5)
    assert len(app.recording.files) == 1 and app.recording.recorder.recording
    app.recording.stop(wait=True)
    app.record()
    app.stop_recording()
    _run(app, 0.1)
    assert len(app.recording.files) == 1 and app.recording.recorder is None
    s = replay_file(app.recording.files[0], verify=True)
    assert s["verified"] is True and s["final_state_matches"] is True


def test_a_history_grown_too_long_records_from_a_restart_and_says_why(tmp_path) -> None:
    said: list[str] = []
    app = LiveApp(LiveSettings(), log_fn=said.append, record_dir=tmp_path)
    app.start_replay("walk_forward_6")
    _run(app, 1.0)
    app.take_over()
    _run(app, 0.1)
    app.history.limit = len(app.history.samples) + 3  # (500 000 in use: some 20 min of dragging)
    sole = app.loop.session.sim.sole_position("r")
    for k in range(10):  # the right gizmo dragged up, a new target every tick
        app.mailbox.offer("r", PointerMessage(sole + np.array([0, 0, 0.002 * k])), "browser")
        _run(app, 0.005)
    assert app.history.too_long
    session = app.loop.session
    app.record()
    _run(app, 0.2)
    assert app.loop.session is not session and abs(app.loop.session.time - 0.2) < 1e-6  # restarted
    assert any("cannot record this session from its start" in m for m in said), said
    path = app.recording.stop(wait=True)
    assert json.loads(read_mcap(path).messages[STATE_TOPIC][0][1])["tick"] == 0
