"""A Zenoh device and the page together: the device takes the foot, the gizmo follows it,
the page lists the device, the operator's lock refuses it, and the session replays exactly."""

from __future__ import annotations

import argparse
import subprocess
import sys

import numpy as np
import pytest
from browser import replay_verify, wait_for

from app.live.gizmos import yaw_of_wxyz
from app.live.server import LiveServer, LiveSettings, free_port
from app.live.zenoh_config import add_zenoh_arguments
from app.tracks.builder import TrackBuilder
from app.tracks.format import write_track

pytestmark = pytest.mark.serial  # a live server in realtime, a network: the realtime lane (scripts/test.sh)

TURN = -0.3  # [rad] the device turns the lifted right foot's toe out


def test_a_device_drives_a_foot_and_the_gizmo_follows_it(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    parser = argparse.ArgumentParser()
    add_zenoh_arguments(parser)
    zenoh_args = parser.parse_args(["--zenoh-listen", endpoint])
    live = LiveServer(LiveSettings(), port=free_port(), zenoh_args=zenoh_args, record_dir=tmp_path)
    live.app.recording.arm()  # as `serve --record DIR`: the session is recorded from its start
    live.start()
    track = tmp_path / "lift_turn_hold.mcap"  # raises the right pointer 7 cm, turns it, holds it
    b = TrackBuilder().hold(0.5)
    b.move("r", (0.0, -0.16, 0.07), 0.25).hold(0.65).move("r", (0.0, -0.16, 0.07), 0.5, yaw=TURN)
    write_track(track, b.hold(20.0).samples)
    play = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "device", "play", str(track), "--connect", endpoint, "--name", "mouse3d"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        wait_for(lambda: live.app.mailbox.owner("r") == "device:mouse3d", 60, "the device to take the right foot")
        assert "mouse3d" in live.bridge.devices()
        wait_for(lambda: live.app.loop.snapshot.mode == "SL", 60, "the device to lift the right foot")
        gizmo, target = live.ui.gizmos.feet["r"].move, live.app.mailbox.status()["right"]["position"]
        wait_for(lambda: np.abs(np.asarray(gizmo.position) - target).max() < 0.01, 10, "the gizmo to follow the device")
        # The device's heading reaches the controller, the lifted sole and the page's ring.
        ring, ctl = live.ui.gizmos.feet["r"].turn, live.app.loop.session.controller
        wait_for(lambda: ctl.pointer_yaw["r"] == TURN, 10, "the device's heading to reach the controller")
        wait_for(lambda: abs(yaw_of_wxyz(ring.wxyz) - TURN) < 0.01, 10, "the ring to show the device's heading")
        wait_for(lambda: abs(live.app.loop.snapshot.feet_yaw["r"] - TURN) < 0.05, 20, "the lifted sole to turn")
        wait_for(lambda: "mouse3d" in live.ui.gui.sources.content, 10, "the page to list the device")
        # The operator's lock ("Devices may drive" off): the foot is the browser's, the device refused.
        live.ui._allow_devices(False)
        assert live.app.mailbox.owner("r") == "browser"
        before = live.app.rejects.total
        wait_for(lambda: live.app.rejects.total > before + 10, 10, "the device's samples to be refused")
        assert live.app.mailbox.owner("r") == "browser"
    finally:
        play.kill()
        live.stop()
    # The session the device drove replays exactly, headless.
    summary = replay_verify(tmp_path)
    assert summary["verified"] and summary["rejected_messages"] == 0, summary
    assert [m for _, m in summary["modes"]][:3] == ["D", "TL", "SL"]
