"""Zenoh end to end: real sessions in separate processes on loopback (free ports), a live server
(tests/zenoh_harness.py) and the ``biped-teleop device`` clients."""

from __future__ import annotations

import time

import pytest
from zenoh_harness import ROOT, Server, StateWatcher, device, modes_of, wait_until

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

WALK = str(ROOT / "recordings" / "walk_forward_6.mcap")


def test_device_play_walks_two_steps_through_zenoh_alone():
    with Server() as srv, StateWatcher(srv.endpoint) as watch:
        first = wait_until(watch.latest, 10, "the first state")
        assert first["mode"] == "D" and not first["fallen"]
        feet0 = first["feet"]
        t0 = time.monotonic()
        play = device("play", WALK, "--until", "6.6", "--connect", srv.endpoint, "--name", "walker", "--json")
        # the device shows in the state while it plays, driving both feet
        wait_until(
            lambda: (s := watch.latest()) and s["devices"].get("walker", {}).get("alive"), 10, "the device's token"
        )
        _out, err = play.communicate(timeout=30)
        assert play.returncode == 0, err
        states = watch.since(t0)
        last = states[-1]
        modes = modes_of(states)
        # right step (D, TL, SL, D) then left step (TR, SR, D)
        assert modes[:7] == ["D", "TL", "SL", "D", "TR", "SR", "D"], modes
        assert not any(s["fallen"] for s in states)
        assert last["feet"]["right"][0] > feet0["right"][0] + 0.15  # the right foot stepped 0.2 m forward
        assert last["feet"]["left"][0] > feet0["left"][0] + 0.3  # the left foot 0.4 m
        assert last["pointers"]["right"]["source"] == "device:walker"
        # the state kept its rate: >= 50 Hz over the walk
        rate = len(states) / (states[-1]["stamp"] - states[0]["stamp"])
        assert rate > 45, rate
        # gone within a second of the device's exit
        wait_until(lambda: not watch.latest()["devices"]["walker"]["alive"], 1.0, "the device to show as gone")
