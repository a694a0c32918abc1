"""Recording live sessions to MCAP and replaying them: bit-exact, cut, changed, plotted, refused."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from mcap.writer import Writer

from app.cli import main
from app.paths import RECORDINGS, ROOT
from app.recorder.recorder import Recorder, RecordingError
from app.recorder.state import STATE_TOPIC, state_schema
from app.replay.loading import load_recording
from app.replay.settings import SettingError, apply_settings, config_from_json, config_to_json, valid_keys
from app.replay.verify import replay_file
from app.session.loop import Session, SessionConfig
from app.session.pointers import InvalidPointer, parse_pointer
from app.session.sources import PointerMailbox
from app.tracks.builder import TrackBuilder
from app.tracks.mcap_reader import read_mcap
from controller import ControllerConfig

ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _drive_like_the_browser(path, seed: int = 1) -> tuple[Session, Recorder]:
    """A live session: a mailbox fed on the loop's thread before each tick, as the browser's
    gizmo drag would (one step of the right foot and a garbage message), recorded."""
    track = TrackBuilder().hold(0.3).step("r", 0.1, -0.16, wait=0.6, pause=0.5).samples
    t_sim = [0.0]
    mailbox = PointerMailbox(clock=lambda: t_sim[0])
    session = Session(mailbox, SessionConfig.seeded(ControllerConfig.default(), seed, "flat"))
    rec = Recorder(session, path)
    session.listeners.append(rec)
    i, garbage_sent = 0, False
    end = track[-1].t + 0.3
    while session.time < end:
        t_sim[0] = session.time
        while i < len(track) and track[i].t <= session.time + 1e-9:
            s = track[i]
            raw = json.dumps({"position": list(s.position)})
            accepted = mailbox.offer(s.side, parse_pointer(raw), "browser")
            rec.raw(s.side, "browser", raw, accepted)
            i += 1
        if not garbage_sent and session.time > 1.0:
            garbage_sent = True
            try:
                parse_pointer(b"{not json")
            except InvalidPointer as exc:
                rec.raw("l", "browser", b"{not json", False, str(exc))
        session.tick()
    rec.close()
    return session, rec


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "session-live.mcap"
    session, rec = _drive_like_the_browser(path)
    return path, session, rec


def _cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "app.cli", *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=ENV, cwd=ROOT, timeout=timeout)


def test_a_live_session_replays_bit_exactly_with_verify(live) -> None:
    path, session, rec = live
    assert rec.error is None and rec.bytes_written == path.stat().st_size
    assert session.metrics.steps == 1
    r = _cli("replay", str(path), "--headless", "--verify", "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout.strip().splitlines()[-1])
    assert s["kind"] == "recording" and s["verified"] is True and s["truncated"] is False
    assert s["compared_ticks"] == s["recorded_ticks"] == rec.ticks
    assert s["steps"] == session.metrics.steps and s["final_state_matches"] is True
    assert s["final_state_sha256"] == session.sim.state_sha256()
    plain = replay_file(path)  # no listener at all: the recorder only reads the simulation
    assert plain["final_state_sha256"] == session.sim.state_sha256()


def test_a_recording_holds_the_channels_schemas_and_the_configuration(live) -> None:
    path, session, rec = live
    c = read_mcap(path)
    assert c.complete and not c.truncated
    assert set(c.topics) == {"/pointer/left", "/pointer/right", "/pointer/raw", "/state", "/log", "/scene"}
    for ch in c.channels.values():  # every channel has a JSON Schema, as Foxglove wants
        schema = c.schemas[ch.schema_id]
        assert schema.encoding == "jsonschema" and ch.message_encoding == "json"
        assert json.loads(schema.data)["type"] == "object"
    states = [json.loads(d) for _, d in c.messages[STATE_TOPIC]]
    schema = state_schema(session.sim.names.joints)
    props = schema["properties"]
    assert len(states) == rec.ticks and set(states[0]) == set(props)  # tick 0 carries the state hash
    assert all(set(schema["required"]) <= set(m) <= set(props) for m in states)
    assert [m["tick"] for m in states] == list(range(rec.ticks))
    raw = [json.loads(d) for _, d in c.messages["/pointer/raw"]]
    refused = [m for m in raw if not m["accepted"]]
    assert len(refused) == 1 and "JSON" in refused[0]["reason"] and refused[0]["raw"] == "{not json"
    events = [json.loads(d)["message"] for _, d in c.messages["/log"]]
    assert any(e.startswith("e_TS") for e in events) and any("refused" in e for e in events)
    scenes = [json.loads(d) for _, d in c.messages["/scene"]]
    assert len(scenes) == (rec.ticks + 9) // 10 and len(scenes[-1]["entities"][0]["cubes"]) == 3  # torso, soles
    meta = c.metadata["recording"]
    assert config_from_json(meta["session_config"]) == session.cfg
    assert json.loads(meta["versions"])["mujoco"] and meta["robot_sha256"] and meta["terrain"] == "flat"
    cfg, source, info = load_recording(path)  # what the browser's replay gets
    assert cfg == session.cfg and info["kind"] == "recording" and info["state_ticks"] == rec.ticks
    assert source.poll(1e9)["r"].tolist() == session.controller.pointer["r"].tolist()


def test_set_body_rotator_off_changes_the_run_and_plot_overlays_both(live, tmp_path) -> None:
    path, session, _ = live
    other = tmp_path / "rotator_off.mcap"
    s = replay_file(path, settings=["body_rotator=false"], verify=True, out=other)
    assert s["verified"] is False and s["first_divergence"]["tick"] >= 0
    assert s["final_state_sha256"] != session.sim.state_sha256() and s["out_error"] is None
    recorded = config_from_json(read_mcap(other).metadata["recording"]["session_config"])
    assert recorded.controller.rotator.enabled is False
    out = tmp_path / "plots"
    r = _cli("plot", str(path), str(other), "--out", str(out), "--label", "on", "--label", "off", "--json")
    assert r.returncode == 0, r.stderr
    figures = json.loads(r.stdout)["figures"]
    assert [os.path.basename(f) for f in figures] == ["zmp.png", "com.png", "feet.png", "modes.png"]
    for f in figures:
        with open(f, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
        assert os.path.getsize(f) > 10_000


CHILD = """
import sys, json
from app.paths import RECORDINGS
from app.recorder.recorder import Recorder
from app.replay.replay import session_from_track
session = session_from_track(RECORDINGS / "walk_forward_6.mcap")
rec = Recorder(session, sys.argv[1], flush_s=0.05, chunk_size=4096)  # chunks of 4 kB reach the disk whatever the pace
session.listeners.append(rec)
seen = rec.bytes_written
while session.time < 30.0:
    session.tick()
    if rec.bytes_written != seen:
        seen = rec.bytes_written
        print(json.dumps({"t": session.time, "bytes": seen}), flush=True)
"""


def test_a_recording_killed_with_sigkill_replays_up_to_the_cut(tmp_path) -> None:
    path = tmp_path / "killed.mcap"
    p = subprocess.Popen([sys.executable, "-c", CHILD, str(path)], stdout=subprocess.PIPE, text=True, env=ENV)
    try:
        lines = []
        deadline = time.monotonic() + 60
        while len(lines) < 3 and time.monotonic() < deadline:  # three chunks on disk, then kill
            line = p.stdout.readline()
            if not line:
                break
            lines.append(json.loads(line))
        assert len(lines) == 3, "the recorder never flushed"
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait(10)
    assert p.returncode == -signal.SIGKILL
    c = read_mcap(path)
    assert c.truncated and not c.complete and "end" not in c.metadata
    held = len(c.messages[STATE_TOPIC])
    assert held > 0
    s = replay_file(path, verify=True)
    assert s["truncated"] is True and s["verified"] is True and s["compared_ticks"] == held
    assert s["cut_at_s"] == pytest.approx((held - 1) * 0.005, abs=1e-6)
    assert abs(s["duration_s"] - held * 0.005) < 0.006


DISK_FULL_CHILD = """
import resource, signal, sys, json
from app.paths import RECORDINGS
from app.recorder.recorder import Recorder
from app.replay.replay import session_from_track
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
session = session_from_track(RECORDINGS / "steps_in_place_4.mcap")
rec = Recorder(session, sys.argv[1], flush_s=0.05, chunk_size=4096)  # chunks of 4 kB reach the disk whatever the pace
errors = []
rec.on_error = errors.append
session.listeners.append(rec)
resource.setrlimit(resource.RLIMIT_FSIZE, (40_000, resource.RLIM_INFINITY))  # the disk fills at 40 kB
session.run_until(4.0)
rec.close()
print(json.dumps({"t": session.time, "error": str(rec.error), "callbacks": len(errors), "recording": rec.recording}))
"""


def test_a_full_disk_stops_the_recorder_not_the_session(tmp_path) -> None:
    path = tmp_path / "full.mcap"
    r = subprocess.run([sys.executable, "-c", DISK_FULL_CHILD, str(path)], capture_output=True, text=True, env=ENV)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout.strip().splitlines()[-1])
    assert s["t"] > 3.99 and s["callbacks"] == 1 and s["recording"] is False
    assert "File too large" in s["error"] and "the session goes on" in s["error"]
    summary = replay_file(path, verify=True)  # what reached the disk still replays
    assert summary["truncated"] and summary["verified"] and summary["compared_ticks"] > 0


def test_an_unwritable_folder_or_a_running_session_is_a_clear_error(tmp_path) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    session = Session(PointerMailbox(clock=lambda: 0.0))
    with pytest.raises(RecordingError, match="cannot record to"):
        Recorder.start(session, blocker / "recordings")
    session.tick()
    with pytest.raises(RecordingError, match="starts at a session start"):
        Recorder(session, tmp_path / "late.mcap")
    from app.recorder.switch import Recording

    errors = []
    switch = Recording(blocker / "recordings", on_error=errors.append)
    switch.arm()
    fresh = Session(PointerMailbox(clock=lambda: 0.0))
    switch(fresh, fresh.tick())  # the observer of the first tick: reports, never raises
    assert len(errors) == 1 and switch.status()["error"].startswith("cannot record to")
    assert switch.recorder is None and not switch.armed


def test_set_keys_are_generic_over_the_dataclass_fields() -> None:
    cfg = SessionConfig.seeded(ControllerConfig.default(), 0, "flat")
    assert config_from_json(config_to_json(cfg)) == cfg
    c = apply_settings(cfg, ["body_rotator=false", "com_generator=preview_240", "seed=3", "reach_clamp=off"])
    assert not c.controller.rotator.enabled and c.controller.com_generator == "preview"
    assert c.controller.preview_n == 240 and c.sim.seed == c.model_errors.seed == 3
    assert c.controller.dev.reach_clamp is False
    assert apply_settings(cfg, ["dev.swing_acc_max=none"]).controller.dev.swing_acc_max is None
    assert apply_settings(cfg, ["rotator_w_l_floor=1,2"]).controller.dev.rotator_w_l_floor == (1.0, 2.0)
    assert apply_settings(cfg, ["model_errors=off"]).model_errors.seed is None
    keys = valid_keys()
    assert {"body_rotator", "seed", "reach_clamp", "landing_speed", "preview_n"} <= set(keys)
    with pytest.raises(SettingError, match=r"unknown key.*valid keys: body_rotator"):
        apply_settings(cfg, ["no_such_thing=1"])
    with pytest.raises(SettingError, match=r"ambiguous.*controller\.dev\.w_s1"):
        apply_settings(cfg, ["w_s1=3"])
    with pytest.raises(SettingError, match="expected true or false"):
        apply_settings(cfg, ["reach_clamp=maybe"])


def _mcap(path, channels: dict[str, list[bytes]], metadata: dict | None = None, encoding: str = "json") -> None:
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        for name, data in (metadata or {}).items():
            w.add_metadata(name, data)
        for topic, msgs in channels.items():
            ch = w.register_channel(topic=topic, message_encoding=encoding, schema_id=0)
            for k, m in enumerate(msgs):
                w.add_message(ch, log_time=k * 10_000_000, publish_time=0, data=m)
        w.finish()


def _bad_files(tmp, recorded) -> dict[str, tuple[list[str], str]]:
    (tmp / "text.mcap").write_text("hello, not a recording\n")
    _mcap(tmp / "no_pointers.mcap", {"/camera": [b"{}"]})
    _mcap(tmp / "shapes.mcap", {"/pointer/left": [b'{"pos": 1}', b'{"position": [1, 2]}']})
    _mcap(tmp / "cbor.mcap", {"/pointer/left": [b"\xa1"]}, encoding="cbor")
    meta = read_mcap(recorded).metadata["recording"]
    _mcap(
        tmp / "other_robot.mcap",
        {"/pointer/left": [b'{"position": [0, 0.16, 0]}']},
        {"recording": {**meta, "robot_sha256": "0" * 64}},
    )
    (tmp / "head.mcap").write_bytes(recorded.read_bytes()[:3000])
    g1_track = {"/pointer/left": [b'{"position": [0, 0.12, 0]}']}
    _mcap(tmp / "g1_track.mcap", g1_track, {"track": {"robot": "g1", "terrain": "flat"}})
    return {
        "missing": ([str(tmp / "nope.mcap")], "no such file"),
        "not MCAP": ([str(tmp / "text.mcap")], "not an MCAP file"),
        "no pointer channel": ([str(tmp / "no_pointers.mcap")], "no pointer channel"),
        "wrong shapes": ([str(tmp / "shapes.mcap")], "none of its 2 pointer messages is valid"),
        "wrong encoding": ([str(tmp / "cbor.mcap")], "'cbor'-encoded"),
        "another robot": ([str(tmp / "other_robot.mcap")], "recorded with another version of the biped robot"),
        "a recording for another robot": ([str(recorded), "--robot", "talos"], "recording for the biped robot, not"),
        "a track for another robot": ([str(tmp / "g1_track.mcap"), "--robot", "biped"], "--robot g1"),
        "cut before a chunk": ([str(tmp / "head.mcap")], "not a readable MCAP file"),
        "unknown --set key": ([str(recorded), "--set", "rotator=2"], "unknown key"),
        "bad --set value": ([str(recorded), "--set", "seed=three"], "expected an integer"),
        "verify a plain track": ([str(RECORDINGS / "stand_10s.mcap"), "--verify"], "nothing to verify against"),
    }


def test_each_kind_of_bad_file_is_one_clear_line(live, tmp_path, capsys) -> None:
    path, _, _ = live
    for name, (args, expected) in _bad_files(tmp_path, path).items():
        rc = main(["replay", *args, "--json"])
        err = capsys.readouterr().err.strip()
        assert rc == 2, name
        assert len(err.splitlines()) == 1 and expected in err and err.startswith("biped-teleop: "), (name, err)
    r = _cli("replay", str(tmp_path / "other_robot.mcap"))  # and the real command line says the same
    assert r.returncode == 2 and "another version of the biped robot" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def _wait_for(condition, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.01)


def test_the_live_loop_records_one_file_per_session_across_a_reset(tmp_path) -> None:
    """The realtime loop with a producer thread (as the browser's): Record, reset, Stop."""
    import threading

    from app.live.runner import LiveLoop
    from app.recorder.switch import Recording

    def new_session() -> Session:
        mailbox = PointerMailbox(clock=time.monotonic)
        return Session(mailbox, SessionConfig.seeded(ControllerConfig.default(), 2, "flat"))

    recording = Recording(tmp_path)
    recording.arm()  # serve --record DIR: the first tick opens the file
    loop = LiveLoop(new_session())
    loop.speed = 2.0
    loop.observers.append(recording)
    stop = threading.Event()

    def producer() -> None:  # a gizmo dragged up and down, on its own thread
        k = 0
        while not stop.is_set():
            z = 0.04 * (1 + (k % 20) / 20) if (k // 20) % 2 else 0.0
            raw = json.dumps({"position": [0.0, -0.16, z]})
            mailbox = loop.session.source
            ok = mailbox.offer("r", parse_pointer(raw), "browser")
            recording.raw("r", "browser", raw, ok)
            k += 1
            time.sleep(0.01)

    threading.Thread(target=producer, daemon=True).start()
    loop.start()
    try:
        _wait_for(lambda: loop.session.time > 0.8)
        loop.submit(lambda lp: lp.replace_session(new_session()))  # reset: the next file begins
        _wait_for(lambda: len(recording.files) == 2 and loop.session.time > 0.6)
        recording.stop()  # Stop, from another thread while the loop ticks
    finally:
        stop.set()
        loop.stop()
    assert recording.error is None and len(recording.files) == 2
    for f in recording.files:
        s = replay_file(f, verify=True)
        assert s["verified"] is True and not s["truncated"] and s["compared_ticks"] > 100, f
        assert s["final_state_matches"] is True
        assert read_mcap(f).messages["/pointer/right"], "the gizmo's targets were recorded"


def test_the_raw_limit_says_what_it_left_out_when_too_many_sources_make_it_start_over() -> None:
    from app.recorder.raw import RawLimit

    limit = RawLimit(per_s=1, sources_max=2)
    assert [limit.admit("a", 0.0)[0] for _ in range(3)] == [True, False, False]  # a's second: 1 recorded
    assert limit.admit("b", 0.1) == (True, [])
    assert limit.admit("c", 0.2) == (True, [("a", 2)])  # a third name: the windows start over
    assert limit.dropped == 2 and limit.close() == []


def test_a_flood_of_raw_messages_is_recorded_up_to_a_rate_and_counted(tmp_path) -> None:
    """A device sending 10 000 bad samples a second must not fill the disk or the writer's
    queue: each source's first RAW_PER_SOURCE_PER_S a second are recorded, the rest counted in /log."""
    from app.recorder.raw import RAW_PER_SOURCE_PER_S

    wall = [0.0]
    session = Session(PointerMailbox(clock=lambda: 0.0))
    rec = Recorder(session, tmp_path / "flood.mcap", clock=lambda: wall[0])
    session.listeners.append(rec)
    session.tick()
    for second in range(2):
        for i in range(3000):
            wall[0] = second + i / 3000
            rec.raw("r", "device:flood", b"\xff not json", False, "not JSON")
            if i % 100 == 0:
                rec.raw("l", "browser", '{"position": [0, 0.16, -0.01]}', True)
        session.tick()
    rec.close()
    c = read_mcap(tmp_path / "flood.mcap")
    raw = [json.loads(d) for _, d in c.messages["/pointer/raw"]]
    assert sum(m["source"] == "device:flood" for m in raw) == 2 * RAW_PER_SOURCE_PER_S
    assert sum(m["source"] == "browser" for m in raw) == 60  # a steady source loses nothing
    logs = [json.loads(d)["message"] for _, d in c.messages["/log"]]
    dropped = [
        m for m in logs if m.startswith(f"{3000 - RAW_PER_SOURCE_PER_S} more raw pointer messages from device:flood")
    ]
    assert len(dropped) == 2 and rec.raw_dropped == 2 * (3000 - RAW_PER_SOURCE_PER_S), logs[-3:]
