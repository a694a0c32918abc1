"""Pointer tracks (MCAP) and the validation of pointer messages."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from app.errors import TrackError
from app.paths import RECORDINGS
from app.replay.replay import session_from_track
from app.session.pointers import InvalidPointer, RejectCounter, parse_position
from app.session.sources import PointerSample, SampleSource
from app.tracks.builder import TrackBuilder
from app.tracks.format import read_track, read_track_metadata, write_track


def test_a_track_round_trips_and_replays_on_simulation_time(tmp_path) -> None:
    b = TrackBuilder().hold(0.1).move("r", (0.1, -0.16, 0.05), 0.1)
    path = tmp_path / "t.mcap"
    write_track(path, b.samples)
    samples = read_track(path)
    assert len(samples) == len(b.samples)
    src = SampleSource(samples)
    assert set(src.poll(0.0)) == {"l", "r"}
    assert src.poll(10.0)["r"].tolist() == pytest.approx([0.1, -0.16, 0.05])
    assert src.poll(-1.0) == {}


@pytest.mark.parametrize(
    "payload",
    [
        b"not json",
        b"{}",
        b'{"position": [1, 2]}',
        b'{"position": [1, "a", 2]}',
        b'{"position": [NaN, 0, 0]}',
        b'{"position": [1e9, 0, 0]}',
        b"[1,2,3]",
    ],
)
def test_bad_pointer_messages_are_rejected_with_a_reason(payload: bytes) -> None:
    with pytest.raises(InvalidPointer) as exc:
        parse_position(payload)
    assert "position" in str(exc.value) or "JSON" in str(exc.value)


def test_bad_messages_in_a_track_are_counted_and_skipped(tmp_path) -> None:
    from mcap.writer import Writer

    path = tmp_path / "bad.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        w.start()
        ch = w.register_channel(topic="/pointer/left", message_encoding="json", schema_id=0)
        w.add_message(ch, log_time=0, publish_time=0, data=json.dumps({"position": [0, 0.16, 0]}).encode())
        w.add_message(ch, log_time=1, publish_time=1, data=b'{"position": [NaN, 0, 0]}')
        w.finish()
    rejects = RejectCounter()
    samples = read_track(path, rejects)
    assert len(samples) == 1 and rejects.total == 1


def test_a_corrupt_or_missing_track_gives_a_clear_error(tmp_path) -> None:
    bad = tmp_path / "corrupt.mcap"
    good = tmp_path / "good.mcap"
    write_track(good, [PointerSample(0.0, "l", (0.0, 0.16, 0.0))])
    bad.write_bytes(good.read_bytes()[:20])
    with pytest.raises(TrackError, match="not a readable MCAP"):
        read_track(bad)
    with pytest.raises(TrackError, match="not found"):
        read_track(tmp_path / "missing.mcap")
    r = subprocess.run([sys.executable, "-m", "app.cli", "replay", str(bad), "--json"], capture_output=True, text=True)
    assert r.returncode == 2 and "not a readable MCAP" in r.stderr and "Traceback" not in r.stderr
    with pytest.raises(TrackError, match="not a readable MCAP"):
        read_track_metadata(bad)


def test_a_shipped_track_names_its_terrain_and_an_unknown_terrain_is_refused(tmp_path) -> None:
    assert read_track_metadata(RECORDINGS / "scenario1_obstacle.mcap")["terrain"] == "scenario1"
    assert read_track_metadata(RECORDINGS / "walk_forward_6.mcap")["terrain"] == "flat"
    bare = tmp_path / "bare.mcap"
    write_track(bare, [PointerSample(0.0, "l", (0.0, 0.16, 0.0))])
    assert read_track_metadata(bare) == {}
    assert session_from_track(bare).sim.blocks == ()  # a track without one replays on flat ground
    course = session_from_track(RECORDINGS / "scenario1_obstacle.mcap")
    assert {b.name for b in course.sim.blocks} == {"block_low", "block_high"}
    cmd = [sys.executable, "-m", "app.cli", "replay", str(bare), "--terrain", "moon", "--json"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 2 and "unknown terrain 'moon'" in r.stderr and "Traceback" not in r.stderr


def test_support_polygon_margin_is_signed_distance_to_the_nearest_edge() -> None:
    import numpy as np

    from app.session.metrics import convex_hull, signed_margin

    square = convex_hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]], dtype=float))
    assert len(square) == 4  # the interior point is not a vertex
    assert signed_margin(np.array([0.5, 0.5]), square) == pytest.approx(0.5)
    assert signed_margin(np.array([0.9, 0.5]), square) == pytest.approx(0.1)
    assert signed_margin(np.array([1.2, 0.5]), square) == pytest.approx(-0.2)
