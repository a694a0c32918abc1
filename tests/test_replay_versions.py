"""``replay --verify`` knows the versions a recording was made with: bit for bit with the same
ones; with others it says so on its first line and judges the behaviour instead (exit codes:
0 bit-exact, 3 behaviour matches, 1 diverged).

Another version's trajectory is made here as such a version makes one: the recording's
``versions`` metadata edited, and its ``/state`` moved by a little (a drift of round-off) or
by a lot (a landing 3 cm away, a lost step, a fall)."""

from __future__ import annotations

import json
import pathlib

import mujoco
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from app.cli import main
from app.recorder.recorder import Recorder
from app.recorder.state import STATE_TOPIC
from app.replay.behaviour import Behaviour, compare, version_differences
from app.session.loop import Session, SessionConfig
from app.session.sources import SampleSource
from app.tracks.builder import TrackBuilder
from controller import ControllerConfig


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> pathlib.Path:
    """Two steps, recorded as the live app records."""
    path = tmp_path_factory.mktemp("versions") / "session.mcap"
    b = TrackBuilder().hold(0.3).step("r", 0.10, -0.16, wait=0.6, pause=0.4).step("l", 0.20, 0.16, wait=0.6, pause=0.4)
    session = Session(SampleSource(b.samples), SessionConfig.seeded(ControllerConfig.default(), 2, "flat"))
    rec = Recorder(session, path)
    session.listeners.append(rec)
    session.run_until(b.samples[-1].t + 0.3)
    rec.close()
    assert session.metrics.steps == 2 and not session.metrics.fell
    return path


def _rewrite(src: pathlib.Path, dst: pathlib.Path, versions: dict | None = None, edit=None) -> pathlib.Path:
    """A copy of ``src`` with its recorded versions updated by ``versions`` and each ``/state``
    message passed through ``edit(state) -> state``."""
    with src.open("rb") as f, dst.open("wb") as out:
        reader = make_reader(f)
        w = Writer(out)
        w.start(profile="", library="test")
        schema_ids, channel_ids = {}, {}
        for m in reader.iter_metadata():
            data = dict(m.metadata)
            if m.name == "recording" and versions:
                data["versions"] = json.dumps({**json.loads(data["versions"]), **versions})
            w.add_metadata(m.name, data)
        for schema, channel, message in reader.iter_messages():
            if schema.id not in schema_ids:
                schema_ids[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channel_ids:
                channel_ids[channel.id] = w.register_channel(
                    channel.topic, channel.message_encoding, schema_ids[schema.id], channel.metadata
                )
            data = message.data
            if channel.topic == STATE_TOPIC and edit is not None:
                data = json.dumps(edit(json.loads(data))).encode()
            w.add_message(channel_ids[channel.id], message.log_time, data, message.publish_time)
        w.finish()
    return dst


def _verify(path: pathlib.Path, capsys) -> tuple[int, list[str]]:
    code = main(["replay", str(path), "--verify"])
    return code, capsys.readouterr().out.splitlines()


OLD = {"mujoco": "4.0.0"}


def _drift(state: dict) -> dict:
    """What another solver does to a run that behaves the same: the soles 2 mm further on."""
    for side in ("foot_l", "foot_r"):
        state[side]["x"] = round(state[side]["x"] + 0.002, 6)
    return state


def test_the_same_versions_verify_bit_for_bit(recording, capsys) -> None:
    code, lines = _verify(recording, capsys)
    assert code == 0 and not lines[0].startswith("versions differ")
    assert any(line.startswith("verified         yes:") for line in lines), lines


def test_other_versions_are_named_on_the_first_line_even_when_the_bits_match(recording, tmp_path, capsys) -> None:
    edited = _rewrite(recording, tmp_path / "old.mcap", {"mujoco": "4.0.0", "numpy": "1.26.4"})
    code, lines = _verify(edited, capsys)
    here = mujoco.__version__
    assert (
        lines[0]
        == f"versions differ   numpy 1.26.4 recorded, {np.__version__} here; mujoco 4.0.0 recorded, {here} here"
    )
    assert code == 0  # the bits match all the same: nothing to excuse


def test_other_versions_and_the_same_behaviour_exit_3(recording, tmp_path, capsys) -> None:
    edited = _rewrite(recording, tmp_path / "drift.mcap", OLD, _drift)
    code, lines = _verify(edited, capsys)
    assert code == 3, lines
    assert lines[0].startswith("versions differ   mujoco 4.0.0 recorded")
    (verdict,) = [line for line in lines if line.startswith("verified")]
    assert "not bit-exact (mujoco 4.0.0 recorded" in verdict and "behaviour matches: 2 steps" in verdict
    assert "landings within 0.2 cm" in verdict, verdict
    main(["replay", str(edited), "--verify", "--json"])
    s = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert s["verdict"] == "behaviour-matches" and s["verified"] is False
    assert s["behaviour"]["max_landing_difference_m"] == pytest.approx(0.002, abs=1e-5)


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("a landing 3 cm away", "a landing 3.0 cm from the recorded one"),
        ("a landed heading 0.05 rad off", "a landed heading 0.050 rad"),
        ("a step the recording lacks", "2 steps replayed, 1 recorded"),
        ("a fall", "no fall replayed, a fall at"),
    ],
)
def test_other_versions_and_another_behaviour_diverge(recording, tmp_path, capsys, name, expected) -> None:
    landed = {"n": 0}

    def edit(state: dict) -> dict:
        if state["event"] in ("e_SDL", "e_SDR"):
            landed["n"] += 1
            side = state["event"][-1].lower()
            if name == "a landing 3 cm away":
                state[f"foot_{side}"]["x"] += 0.03
            elif name == "a landed heading 0.05 rad off":
                state["sole_yaw"][side] += 0.05
            elif name == "a step the recording lacks" and landed["n"] == 1:
                state["event"] = None  # the recording's first touchdown gone: the replay has one more
        if name == "a fall" and state["t"] > 2.0:
            state["fell"] = True
        return state

    edited = _rewrite(recording, tmp_path / "other.mcap", OLD, edit)
    code, lines = _verify(edited, capsys)
    (verdict,) = [line for line in lines if line.startswith("verified")]
    assert code == 1 and verdict.startswith("verified         NO: not bit-exact (mujoco 4.0.0"), lines
    assert "behaviour differs" in verdict
    assert expected in verdict, verdict


def test_the_same_versions_and_other_bits_diverge_whatever_the_behaviour(recording, tmp_path, capsys) -> None:
    """On the same versions a replay must be bit-exact: a drift is a divergence, named."""
    edited = _rewrite(recording, tmp_path / "same.mcap", None, _drift)
    code, lines = _verify(edited, capsys)
    (verdict,) = [line for line in lines if line.startswith("verified")]
    assert code == 1 and "first divergence at tick 0" in verdict and "foot_l.x" in verdict, verdict
    assert "behaviour matches: 2 steps" in verdict


def test_version_differences_ignore_what_a_side_does_not_know() -> None:
    here = {"python": "3.11.7", "mujoco": "4.1.0", "git_commit": ""}
    assert version_differences({"python": "3.11.7", "mujoco": "4.1.0", "git_commit": "abc"}, here) == []
    assert version_differences({"mujoco": "4.0.0"}, here) == ["mujoco 4.0.0 recorded, 4.1.0 here"]
    assert compare(Behaviour(), Behaviour())["matches"]
