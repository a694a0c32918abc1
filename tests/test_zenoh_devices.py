"""Zenoh end to end: real sessions in separate processes on loopback (free ports), a live server
(tests/zenoh_harness.py) and the ``biped-teleop device`` clients."""

from __future__ import annotations

import math
import os
import pathlib
import shlex
import shutil
import subprocess
import time

import pytest
from zenoh_harness import ROOT, Server, StateWatcher, device, modes_of, wait_until

pytestmark = [
    pytest.mark.filterwarnings("ignore::DeprecationWarning"),
    pytest.mark.serial,
]  # serial: timing-sensitive (Makefile)

WALK = str(ROOT / "recordings" / "walk_forward_6.mcap")


def test_device_play_walks_two_steps_through_zenoh_alone():
    with Server() as srv, StateWatcher(srv.endpoint) as watch:
        first = wait_until(watch.latest, 10, "the first state")
        assert first["mode"] == "D" and not first["fallen"]
        feet0 = first["feet"]
        t0 = time.monotonic()
        # --follow: paced by the robot, so that a loaded machine (a loop slower than realtime) does not
        # squeeze the open-loop track into steps the robot has not finished
        play = device("play", WALK, "--until", "6.6", "--follow", "--connect", srv.endpoint, "--name", "walker",
                      "--json")  # fmt: skip
        # the device shows in the state while it plays, driving both feet
        wait_until(
            lambda: (s := watch.latest()) and s["devices"].get("walker", {}).get("alive"), 10, "the device's token"
        )
        _out, err = play.communicate(timeout=30)
        assert play.returncode == 0, err
        # the track ends with both feet down; a loop slowed by a busy machine may still be landing
        wait_until(lambda: watch.latest()["mode"] == "D" and watch.latest()["steps"] >= 2, 5, "the second landing")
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


def _peer(endpoint: str):
    from app.live.zenoh_config import open_session, zenoh_config

    return open_session(zenoh_config(connect=[endpoint], default_listen=[], mode="client"))


MALFORMED = [  # (what, payload, the kind it is counted under)
    ("empty", b"", "not JSON"),
    ("not JSON", b"hello robot", "not JSON"),
    ("a JSON list", b"[0.0, 0.16, 0.0]", "no position"),
    ("wrong shape", b'{"position": [0.0, 0.16]}', "position not a list of 3"),
    ("strings", b'{"position": ["0", "0.16", "0"]}', "position not numbers"),
    ("NaN", b'{"position": [NaN, 0.16, 0.0]}', "position not finite"),
    ("Infinity", b'{"position": [0.0, Infinity, 0.0]}', "position not finite"),
    ("1e308", b'{"position": [1e308, 0.16, 0.0]}', "position too far"),
    ("binary garbage", bytes(range(256)) * 4, "not JSON"),
    ("an object for position", b'{"position": {"x": 0, "y": 0.16, "z": 0}}', "position not a list of 3"),
    ("a 2 MB payload", b'{"position": [0, 0.16, 0], "pad": "' + b"x" * 2_000_000 + b'"}', "too large"),
    ("a bool", b"true", "no position"),
    ("bools in position", b'{"position": [true, false, true]}', "position not numbers"),
    ("no position", b'{"pos": [0.0, 0.16, 0.0]}', "no position"),
    ("deep nesting", b"[" * 2000 + b"]" * 2000, "not JSON"),
    ("a string yaw", b'{"position": [0.0, 0.16, 0.0], "yaw": "north"}', "bad yaw"),
    ("a float seq", b'{"position": [0.0, 0.16, 0.0], "seq": 1.5}', "bad seq"),
    ("null position", b'{"position": null}', "position not a list of 3"),
]


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of process ``pid``."""
    fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def test_malformed_samples_are_rejected_and_counted_and_a_flood_keeps_realtime():
    with Server() as srv, StateWatcher(srv.endpoint) as watch:
        first = wait_until(watch.latest, 10, "the first state")
        left0 = first["feet"]["left"]
        peer = _peer(srv.endpoint)
        pub = peer.declare_publisher("biped/pointer/left")
        wait_until(lambda: pub.matching_status.matching, 10, "the server's subscriber")
        good = [round(v, 4) for v in left0]

        def taken() -> bool:  # a stream of good samples until the foot is ours (the page may hold it a moment)
            pub.put(f'{{"position": {good}}}'.encode(), attachment=b"tester")
            return watch.latest()["pointers"]["left"]["source"] == "device:tester"

        wait_until(taken, 5, "the good samples", poll=0.02)
        base = dict(watch.latest()["rejected"])  # "not the owner" while the page held the foot

        expected: dict[str, int] = dict(base)
        for what, payload, kind in MALFORMED:
            expected[kind] = expected.get(kind, 0) + 1
            pub.put(payload, attachment=b"tester")
            n = expected[kind]
            wait_until(lambda k=kind, n=n: watch.latest()["rejected"].get(k, 0) >= n, 5, f"{what} to be counted")
        pub.delete(attachment=b"tester")
        expected["delete"] = 1
        wait_until(lambda: watch.latest()["rejected"].get("delete", 0) >= 1, 5, "a delete to be counted")
        state = watch.latest()
        rejected = dict(state["rejected"])
        # A good sample of the stream above that a newer one replaced before a tick (a burst, on
        # a loaded machine) is counted as superseded, whenever its count arrives: not a malformed one.
        for counts in (rejected, expected):
            counts.pop("superseded", None)
        assert rejected == expected
        assert len(MALFORMED) >= 12 and len(expected) >= 9
        assert state["pointers"]["left"]["position"] == good  # the last accepted target holds
        superseded = state["rejected"].get("superseded", 0)  # (all the tester's: nobody else sent yet)
        assert state["devices"]["tester"]["refused"] == len(MALFORMED) + 1 + base.get("not the owner", 0) + superseded

        # a flood of garbage: 10 000 samples a second for 2 s, from a second sender, against a
        # baseline of the same length just before (the machine is shared: compare, don't trust one window)
        def window(flood: bool) -> dict:
            t_start, cpu0, sent = time.monotonic(), _cpu_s(srv.proc.pid), 0
            while (el := time.monotonic() - t_start) < 2.0:
                while flood and sent < el * 10_000:
                    pub.put(b'{"position": [NaN, 0, 0]}')
                    sent += 1
                time.sleep(0.002)
            t_end, cpu = time.monotonic(), _cpu_s(srv.proc.pid) - cpu0
            states = [m for t, m in list(watch.states) if t_start + 0.2 <= t <= t_end]
            return {
                "sent": sent,
                "state_hz": len(states) / (t_end - t_start - 0.2),
                "rtf": (states[-1]["t"] - states[0]["t"]) / (states[-1]["stamp"] - states[0]["stamp"]),
                "cpu": cpu / (t_end - t_start),  # the server's cores
            }

        # a loop that the flood starves fails every time; a shared machine's other jobs only now
        # and then: up to three tries, each a baseline and a flood window
        tries = []
        for _ in range(3):
            base, flood = window(flood=False), window(flood=True)
            tries.append((base, flood))
            if flood["rtf"] > 0.95 and flood["state_hz"] > 45:
                # 10 000 bad samples a second cost about 0.15-0.3 of a core here (mostly parse_pointer)
                assert flood["cpu"] - base["cpu"] < 0.6, tries
                break
        else:
            raise AssertionError(f"the loop lost realtime under every flood: {tries}")
        wait_until(lambda: watch.latest()["rejected"]["position not finite"] >= 2 + 1000, 5, "the flood counted")
        after = watch.latest()
        print(f"flood: {tries} counted {after['rejected']['position not finite'] - 2}")
        assert not after["fallen"] and after["mode"] == "D"
        assert after["pointers"]["left"]["position"] == good
        peer.close()
        err = srv.close()
    logged = [line for line in err.splitlines() if "rejected pointer" in line]
    flood_logs = [line for line in logged if "device:anonymous" in line]
    assert 1 <= len(flood_logs) <= 2 * len(tries) + 2, flood_logs  # once per reason per second of flood


def test_stream_stops_in_single_support_the_swing_foot_holds_then_another_device_takes_over():
    from app.devices.link import DeviceLink

    lift = str(ROOT / "recordings" / "lift_hold_right.mcap")
    with Server() as srv, StateWatcher(srv.endpoint) as watch:
        wait_until(watch.latest, 10, "the first state")
        play = device("play", lift, "--until", "4.5", "--connect", srv.endpoint, "--name", "lifter")
        try:

            def lifted():
                s = watch.latest()
                return s["mode"] == "SL" and s["feet"]["right"][2] > 0.06 and s["devices"].get("lifter")

            wait_until(lifted, 15, "single support with the right foot lifted")
        finally:
            play.kill()  # the stream stops: a device whose process dies
        t_kill = time.monotonic()
        play.wait(5)
        wait_until(lambda: not watch.latest()["devices"]["lifter"]["alive"], 1.0, "the killed device to show as gone")
        gone_after = time.monotonic() - t_kill
        wait_until(lambda: (watch.latest()["pointers"]["right"]["age_s"] or 0) > 0.8, 5, "0.8 s without samples")
        held = watch.since(t_kill + 0.25)
        target = held[-1]["pointers"]["right"]["position"]
        assert all(s["pointers"]["right"]["stale"] for s in held)
        assert {s["mode"] for s in held} == {"SL"} and not any(s["fallen"] for s in held)
        for s in held:  # the swing foot holds at the last accepted target: no drop, no chase
            foot = s["feet"]["right"]
            assert abs(foot[2] - target[2]) < 0.015 and abs(foot[0] - target[0]) < 0.015, (foot, target)
        assert held[-1]["pointers"]["right"]["source"] == "device:lifter"

        # the stream resumes from another device: it takes the idle foot, and the foot follows
        with DeviceLink("taker", [srv.endpoint]) as link:
            assert link.wait_for_server(10)
            goal = [target[0] + 0.12, target[1], target[2]]
            deadline = time.monotonic() + 8
            while watch.latest()["feet"]["right"][0] < goal[0] - 0.03:
                assert time.monotonic() < deadline, watch.latest()["feet"]["right"]
                link.send("r", goal)
                time.sleep(0.02)  # the device's 50 Hz stream
            state = watch.latest()
        assert state["pointers"]["right"]["source"] == "device:taker"
        assert state["mode"] == "SL" and not state["fallen"]
    assert gone_after < 1.0


def test_through_a_router_device_and_server_on_two_machines():
    from zenoh_harness import ENV, PYTHON, free_port

    lift = str(ROOT / "recordings" / "lift_hold_right.mcap")
    rport = free_port()
    router_ep = f"tcp/127.0.0.1:{rport}"
    router = subprocess.Popen(
        [PYTHON, "-m", "app.devices.router", "--listen", router_ep, "--until-stdin-closes"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=ROOT,
    )  # fmt: skip
    try:
        assert "listening on" in router.stdout.readline()
        # the server and the device only know the router; the watcher too
        with Server("--zenoh-connect", router_ep), StateWatcher(router_ep) as watch:
            wait_until(watch.latest, 15, "the state through the router")
            t0 = time.monotonic()
            play = device("play", lift, "--until", "3.0", "--follow", "--connect", router_ep, "--name", "remote")
            _out, err = play.communicate(timeout=30)
            assert play.returncode == 0, err
            states = watch.since(t0)
            assert modes_of(states)[:3] == ["D", "TL", "SL"], modes_of(states)
            assert max(s["feet"]["right"][2] for s in states) > 0.05
            assert "remote" in states[-1]["devices"]
            assert not states[-1]["fallen"]
    finally:
        router.stdin.close()
        router.wait(10)


def _tmux(sock: str, *args: str) -> str:
    return subprocess.run(["tmux", "-L", sock, *args], capture_output=True, text=True, timeout=10, check=True).stdout


@pytest.mark.skipif(shutil.which("tmux") is None, reason="needs tmux")
def test_keyboard_client_in_a_real_terminal_lifts_turns_and_sets_down_a_foot():
    from zenoh_harness import PYTHON

    sock = f"biped-test-{os.getpid()}"
    with Server() as srv, StateWatcher(srv.endpoint) as watch:
        feet0 = wait_until(watch.latest, 10, "the first state")["feet"]
        cmd = (
            f"cd {shlex.quote(str(ROOT))} && PYTHONPATH={shlex.quote(str(ROOT))} {shlex.quote(PYTHON)} -m app.cli "
            f"device keyboard --connect {srv.endpoint} --name kb; sleep 30"
        )
        _tmux(sock, "new-session", "-d", "-s", "kb", "-x", "120", "-y", "20", cmd)
        try:

            def screen() -> str:
                return _tmux(sock, "capture-pane", "-p", "-t", "kb")

            try:
                wait_until(lambda: "by device:kb" in screen(), 20, "the keyboard client")
            except AssertionError:
                raise AssertionError(f"the keyboard client's screen: {screen()}") from None
            t0 = time.monotonic()
            _tmux(sock, "send-keys", "-t", "kb", "r", "Space")  # the right foot, lifted
            wait_until(lambda: watch.latest()["mode"] == "SL", 10, "single support on the left foot")
            wait_until(lambda: watch.latest()["feet"]["right"][2] > feet0["right"][2] + 0.04, 5, "the right foot up")
            wait_until(lambda: "mode SL" in screen(), 5, "the client to show SL")
            _tmux(sock, "send-keys", "-t", "kb", "Up", "Up", "Up", "Up", "Up")  # 10 cm forward
            wait_until(lambda: watch.latest()["feet"]["right"][0] > feet0["right"][0] + 0.07, 5, "the foot forward")
            _tmux(sock, "send-keys", "-t", "kb", "e", "e", "e", "e")  # the toe 20 degrees out
            wait_until(lambda: "-20 deg" in screen(), 5, "the client to show the heading")
            wait_until(lambda: watch.latest()["headings"]["right"] < math.radians(-15), 10, "the sole to turn")
            _tmux(sock, "send-keys", "-t", "kb", "Space")  # put it down
            wait_until(lambda: watch.latest()["mode"] == "D", 10, "double support again")
            states = watch.since(t0)
            assert modes_of(states)[-3:] == ["TL", "SL", "D"], modes_of(states)  # from D (the first state)
            assert not any(s["fallen"] for s in states)
            assert abs(watch.latest()["headings"]["right"] - math.radians(-20)) < math.radians(5)  # landed turned
            _tmux(sock, "send-keys", "-t", "kb", "x")
            wait_until(lambda: not watch.latest()["devices"]["kb"]["alive"], 5, "the client to quit")
        finally:
            subprocess.run(["tmux", "-L", sock, "kill-server"], capture_output=True, timeout=10)


def test_spacemouse_client_with_a_fake_hid_lifts_and_moves_a_foot():
    """``run_spacemouse`` against a server, a stand-in for ``pyspacemouse`` (no hardware here):
    the second button lifts the selected (right) pointer, pushing forward moves it."""
    from types import SimpleNamespace

    from app.devices.link import DeviceLink
    from app.devices.spacemouse import run_spacemouse

    with Server() as srv, StateWatcher(srv.endpoint) as watch:
        x0 = wait_until(watch.latest, 10, "the first state")["feet"]["right"][0]

        class FakeMouse:
            def __init__(self) -> None:
                self.t0 = None

            def read(self):
                s = watch.latest()
                self.t0 = self.t0 or time.monotonic()
                if s["mode"] == "SL" and s["feet"]["right"][0] > x0 + 0.06:
                    raise KeyboardInterrupt  # the operator lets go: done
                assert time.monotonic() - self.t0 < 15, s["mode"]
                lifting = time.monotonic() - self.t0 < 0.1
                forward = 1.0 if s["mode"] == "SL" and s["feet"]["right"][2] > 0.04 else 0.0
                time.sleep(0.002)  # a HID report every 2 ms
                return SimpleNamespace(x=0.0, y=forward, z=0.0, yaw=0.0, buttons=[0, 1 if lifting else 0])

        with DeviceLink("mouse", [srv.endpoint]) as link:
            assert run_spacemouse(link, FakeMouse(), print_fn=lambda _m: None) == 0
        state = watch.latest()
        assert state["pointers"]["right"]["source"] == "device:mouse" and not state["fallen"]
