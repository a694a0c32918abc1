"""Zenoh devices on a real network: a TCP proxy (tests/netproxy.py: delay, jitter, a stall, a
dropped connection) between a device and one live server that the module's tests share.

Each test starts from wherever the robot stands (in D: a server is restarted if a test left
it fallen), with its own proxy and device name, and judges the robot from a watcher
connected to the server directly (no delay). The devices are operators as a person is one:
they stream both pointers at 50 Hz and wait to *see* the robot (their own view of
``biped/state``, delayed by the link) before the next move.
"""

from __future__ import annotations

import argparse
import itertools
import json
import re
import statistics
import threading
import time

import numpy as np
import pytest
from netproxy import NetProxy
from zenoh_harness import ROOT, Server, StateWatcher, device, free_port, wait_until

from app.devices.link import DeviceLink
from app.live.server import LiveServer, LiveSettings
from app.live.zenoh_config import add_zenoh_arguments, open_session, zenoh_config
from app.session.pointers import SIDE_NAME
from controller import ControllerConfig

pytestmark = [
    pytest.mark.filterwarnings("ignore::DeprecationWarning"),
    pytest.mark.serial,
]  # serial: timing-sensitive (Makefile)

WALK = str(ROOT / "recordings" / "walk_forward_6.mcap")
V_LIM = ControllerConfig.default().p.v_lim  # the swing foot's speed limit [m/s], eq. (17)-(18)
LIFT, PRESS = 0.07, -0.03  # a lifted pointer's height above its sole, a lowered one's [m]
RATE_HZ = 50.0


class Net:
    """One live server (a subprocess) and a watcher connected to it directly."""

    def __init__(self) -> None:
        self._start()

    def _start(self) -> None:
        self.srv = Server().wait_ready(60)
        self.watch = StateWatcher(self.srv.endpoint)
        wait_until(self.watch.latest, 20, "the first state")

    def standing(self) -> dict:
        """The state once the robot stands in D; a fresh server if it has fallen."""
        if self.watch.latest()["fallen"]:
            self.close()
            self._start()

        def ready():
            s = self.watch.latest()
            return s if s["mode"] == "D" and not s["fallen"] else None

        return wait_until(ready, 20, "the robot standing in D")

    def since(self, t0: float) -> list[dict]:
        return self.watch.since(t0)

    def between(self, t0: float, t1: float) -> list[dict]:
        """The states received from ``t0`` to ``t1`` (time.monotonic())."""
        return [m for t, m in list(self.watch.states) if t0 <= t <= t1]

    def close(self) -> None:
        self.watch.close()
        self.srv.close()


@pytest.fixture(scope="module")
def net():
    n = Net()
    yield n
    n.close()


class Operator:
    """A device driven as a person drives it: ``goal`` (per side "l"/"r", sole centres [m])
    streamed at 50 Hz on a thread of its own, and :meth:`sees` waits for what the device
    sees of the robot through its link."""

    def __init__(self, name: str, endpoint: str) -> None:
        self.name = name
        self.link = DeviceLink(name, [endpoint], wait_s=20)
        assert self.link.wait_for_server(20), "the server never subscribed through the proxy"
        state = self.link.wait_for_state(20)
        assert state is not None, "no state through the proxy"
        self.feet = {s: np.array(state["feet"][n]) for s, n in SIDE_NAME.items()}
        self.goal = {s: p.copy() for s, p in self.feet.items()}
        self.sent: list[float] = []  # when each round of both pointers went out (monotonic)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._stream, name=f"operator-{name}", daemon=True)
        self._thread.start()

    def _stream(self) -> None:
        next_t = time.monotonic()
        while not self._stop.is_set():
            goal = dict(self.goal)  # the test thread replaces whole arrays
            for side in ("l", "r"):
                self.link.send(side, goal[side])
            self.sent.append(time.monotonic())
            next_t = max(next_t + 1.0 / RATE_HZ, time.monotonic() - 1.0 / RATE_HZ)
            self._stop.wait(max(0.0, next_t - time.monotonic()))

    def sees(self, cond, timeout: float, what: str) -> dict:
        return wait_until(lambda: (s := self.link.state()) is not None and cond(s) and s, timeout, what)

    def carry(self, side: str, to, duration: float) -> None:
        """Move ``side``'s pointer in a straight line to ``to`` over ``duration`` [s], as a hand does."""
        start, to = self.goal[side].copy(), np.asarray(to, dtype=float)
        t0 = time.monotonic()
        while (a := (time.monotonic() - t0) / duration) < 1.0:
            self.goal[side] = start + a * (to - start)
            time.sleep(0.01)
        self.goal[side] = to

    def lift(self, side: str, timeout: float = 20) -> dict:
        """Raise ``side``'s pointer and wait to see that foot up in single support."""
        name, support = SIDE_NAME[side], "SL" if side == "r" else "SR"
        self.goal[side] = self.goal[side] + np.array([0.0, 0.0, LIFT])
        ground = self.feet[side][2]
        return self.sees(lambda s: s["mode"] == support and s["feet"][name][2] > ground + 0.8 * LIFT, timeout,
                         f"single support with the {name} foot up")  # fmt: skip

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        self.link.close()

    def __enter__(self) -> Operator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _foot_speeds(states: list[dict], name: str) -> list[float]:
    """The sole's mean speed between consecutive states (simulation time) [m/s]."""
    return [
        float(np.linalg.norm(np.subtract(b["feet"][name], a["feet"][name]))) / (b["t"] - a["t"])
        for a, b in itertools.pairwise(states)
        if b["t"] - a["t"] > 0.004
    ]


def _landings(states: list[dict], after: int) -> dict[int, float]:
    """Per landing after the ``after``-th: its distance from its pointer [m], as the server measured it."""
    out: dict[int, float] = {}
    for s in states:
        if s["steps"] > after and s["steps"] not in out:
            out[s["steps"]] = s["landing_error_m"]
    return out


def _land(op: Operator, net: Net, side: str, steps: int) -> dict:
    """Lower ``side``'s pointer into the ground where it is; the state once the foot has landed."""
    goal = op.goal[side].copy()
    goal[2] = op.feet[side][2] + PRESS
    op.goal[side] = goal
    return wait_until(
        lambda: (s := net.watch.latest())["steps"] > steps and s["mode"] == "D" and s, 15, f"the {side} foot to land"
    )


# ---------------------------------------------------------------------------------------- a whole walk
def test_six_steps_through_a_150_ms_jittery_link_land_within_2_cm_of_their_pointers(net):
    """The shipped walk, played by ``biped-teleop device play --follow`` through 150 ms +- 50 ms
    each way: as an operator on another machine, it paces the track by the robot it sees
    (late, through the same link), so that a server slower than realtime is waited for."""
    start = net.standing()
    with NetProxy(net.srv.port, delay_s=0.15, jitter_s=0.05, seed=1, lifetime_s=120) as link:
        t0 = time.monotonic()
        play = device("play", WALK, "--relative", "--follow", "--connect", link.endpoint, "--name", "walker",
                      "--json", "--wait", "20")  # fmt: skip
        out, err = play.communicate(timeout=90)
        assert play.returncode == 0, err
        summary = json.loads(out)
        wait_until(
            lambda: (s := net.watch.latest())["steps"] >= start["steps"] + 6 and s["mode"] == "D", 15, "the 6th landing"
        )
        assert link.stats.connections == 1 and link.stats.chunks > 1000
    states = net.since(t0)
    assert not any(s["fallen"] for s in states)
    landings = _landings(states, start["steps"])
    assert len(landings) == 6 and max(landings.values()) < 0.02, landings
    speeds = {name: max(_foot_speeds(states, name)) for name in ("left", "right")}
    assert max(speeds.values()) < 1.1 * V_LIM, speeds
    end = states[-1]
    assert end["feet"]["left"][0] - start["feet"]["left"][0] > 1.1  # the walk went 1.2 m forward
    # what the server showed of the device while it played (it drove both feet)
    shown = [s["devices"]["walker"] for s in states if "walker" in s["devices"] and s["devices"]["walker"]["drives"]]
    playing = [d for d in shown if d["alive"]]
    assert len(playing) > 0.8 * summary["duration_s"] * 50, len(playing)  # the state comes at 50 Hz
    assert all(d["clock_sane"] for d in playing)  # one machine, one clock
    latencies = [d["latency_s"] for d in playing]
    assert min(latencies) > 0.095 and 0.12 < statistics.median(latencies) < 0.25, (min(latencies), latencies[::50])
    assert sum(d["stale"] for d in playing) < 0.05 * len(playing)  # 50 Hz through the jitter: not stale
    lat = statistics.median(latencies), min(latencies), max(latencies)
    print(f"walk through 150+-50 ms: landings {landings}, latency median/min/max {lat}, "
          f"refused {end['devices']['walker']['rejected']}, top foot speeds {speeds}, play {summary}")  # fmt: skip


# ---------------------------------------------------------------------------------------- a stall
STALL_S = 2.0


def test_a_2_s_stall_in_single_support_holds_the_swing_foot_then_only_the_newest_sample_applies(net):
    """Through a constant 300 ms each way: the right foot lifted, the link stalls for 2 s while
    the operator carries the pointer 0.2 m forward; TCP then delivers the 2 s at once."""
    start = net.standing()
    with NetProxy(net.srv.port, delay_s=0.3, seed=2, lifetime_s=90) as link, Operator("staller", link.endpoint) as op:
        op.lift("r")
        lifted = op.goal["r"]

        def settled():
            s = net.watch.latest()
            return s if np.abs(np.subtract(s["feet"]["right"], lifted)).max() < 0.01 else None

        before = wait_until(settled, 5, "the lifted foot at its pointer")
        latency = before["devices"]["staller"]["latency_s"]
        assert before["devices"]["staller"]["clock_sane"] and 0.29 < latency < 0.5, latency
        superseded0 = before["devices"]["staller"]["rejected"].get("superseded", 0)
        t_stall = link.stall(STALL_S)
        goal = lifted + np.array([0.2, 0.0, 0.0])
        op.carry("r", goal, 1.0)  # the operator goes on: the link holds it all
        t_end = t_stall + STALL_S
        wait_until(lambda: time.monotonic() > t_end, STALL_S + 1, "the stall's end")

        def reached():
            s = net.watch.latest()
            return s if abs(s["feet"]["right"][0] - goal[0]) < 0.02 and not s["pointers"]["right"]["stale"] else None

        after = wait_until(reached, 5, "the foot at the newest pointer once the link is back")
        done = _land(op, net, "r", start["steps"])
    states = net.since(t_stall)
    held = net.between(t_stall + 0.4, t_end - 0.02)  # stale from 0.2 s on; the rest is a loaded machine's margin
    assert len(held) > 0.5 * (STALL_S - 0.42) * 50, len(held)
    target = before["targets"]["right"]
    for s in held:  # the stall: stale, the swing foot holds at its target, in single support
        assert s["mode"] == "SL" and s["pointers"]["right"]["stale"] and s["devices"]["staller"]["stale"], s
        assert s["targets"]["right"] == target
        assert np.abs(np.subtract(s["feet"]["right"], target)).max() < 0.012, (s["feet"]["right"], target)
    # the burst: the samples held by the stall (2 s of both pointers) arrive at once; only the
    # newest applies: the target goes straight from the held one to the newest, never along the way
    sent = sum(t_stall - 0.3 <= t <= t_end - 0.3 for t in op.sent)  # in flight at the start, or sent during it
    superseded = after["devices"]["staller"]["rejected"].get("superseded", 0) - superseded0
    assert superseded > 0.8 * 2 * sent, (superseded, sent)
    along = [s["targets"]["right"][0] for s in states if lifted[0] + 0.02 < s["targets"]["right"][0] < goal[0] - 0.02]
    # TCP may hand the burst over in two reads: the first read's newest sample is then the newest
    # for one tick (seen once in a fresh-clone run); the 2 s of samples are never followed.
    assert len(set(along)) <= 1, along
    speeds = _foot_speeds(states, "right")
    assert max(speeds) < 1.1 * V_LIM, max(speeds)  # the foot does not jump: the swing limit holds
    assert not any(s["fallen"] for s in states)
    assert done["landing_error_m"] < 0.02 and done["steps"] == start["steps"] + 1
    print(f"stall: latency {latency:.3f} s, held {len(held)} states, superseded {superseded} of {2 * sent} sent "
          f"in the stall, top foot speed {max(speeds):.2f} m/s, landing {done['landing_error_m']} m")  # fmt: skip


# ---------------------------------------------------------------------------------------- a dropped link
def test_a_dropped_connection_is_remade_and_the_device_resumes(net):
    """Through 100 ms +- 30 ms: the connection drops in single support and stays down 1 s;
    the device's session reconnects by itself and the foot follows it again."""
    start = net.standing()
    with NetProxy(net.srv.port, delay_s=0.1, jitter_s=0.03, seed=3, lifetime_s=90) as link:
        with Operator("dropper", link.endpoint) as op:
            op.lift("r")
            t_drop = link.drop(down_s=1.0)
            gone = wait_until(lambda: (s := net.watch.latest()) and not s["devices"]["dropper"]["alive"] and s, 3,
                              "the device gone")  # fmt: skip
            goal = op.goal["r"] + np.array([0.1, 0.0, 0.0])
            op.carry("r", goal, 0.5)
            wait_until(lambda: net.watch.latest()["devices"]["dropper"]["alive"], 20, "the device back")
            t_back = time.monotonic()
            wait_until(lambda: abs(net.watch.latest()["feet"]["right"][0] - goal[0]) < 0.02, 10, "the foot to follow")
            done = _land(op, net, "r", start["steps"])
        assert link.stats.dropped == 1 and link.stats.connections == 2
    down = net.between(t_drop + 0.4, t_back - 0.1)
    assert down and all(s["pointers"]["right"]["stale"] and s["mode"] == "SL" for s in down)
    assert not gone["devices"]["dropper"]["alive"]
    states = net.since(t_drop)
    assert not any(s["fallen"] for s in states)
    assert max(_foot_speeds(states, "right")) < 1.1 * V_LIM
    assert done["landing_error_m"] < 0.02 and done["pointers"]["right"]["source"] == "device:dropper"
    assert t_back - t_drop < 1.0 + 3.0  # the device retries every second at most (app/devices/link.py)
    print(f"drop: back after {t_back - t_drop:.2f} s, landing {done['landing_error_m']} m")


# ---------------------------------------------------------------------------------------- bad order
def test_late_duplicate_future_and_absurd_samples_are_refused_and_counted_by_reason(net):
    """Crafted samples on a raw Zenoh session (TCP never reorders; two routes or a buggy
    device do): each is refused with its reason and counted; the good stream goes on."""
    start = net.standing()
    left = [round(v, 4) for v in start["feet"]["left"]]
    peer = open_session(zenoh_config(connect=[net.srv.endpoint], default_listen=[], mode="client"))
    try:
        token = peer.liveliness().declare_token("biped/device/orderer")
        pub = peer.declare_publisher("biped/pointer/left")
        wait_until(lambda: pub.matching_status.matching, 10, "the server's subscriber")

        def put(**fields) -> None:
            pub.put(json.dumps({"position": left, **fields}), attachment=b"orderer")

        def shown() -> dict:
            return net.watch.latest()["devices"].get("orderer", {})

        def taken():
            put(seq=1000, stamp=time.time())
            return net.watch.latest()["pointers"]["left"]["source"] == "device:orderer"

        wait_until(taken, 5, "the foot taken", poll=0.05)
        accepted = wait_until(lambda: shown().get("accepted"), 5, "the first accepted")
        seq = 1001
        put(seq=seq, stamp=time.time())
        wait_until(lambda: shown()["accepted"] > accepted, 5, "seq 1001 accepted")
        cases = [
            ({"seq": 990, "stamp": time.time()}, "out of order"),
            ({"seq": seq, "stamp": time.time()}, "duplicate"),
            ({"stamp": time.time() - 5.0}, "out of order"),  # no seq: by stamp
            ({"seq": seq + 1, "stamp": time.time() + 30.0}, "stamp in the future"),
            ({"seq": -1}, "absurd seq"),
            ({"seq": 2**60}, "absurd seq"),
            ({"seq": seq + 2, "stamp": time.time() * 1e3}, "absurd stamp"),  # milliseconds
            ({"seq": seq + 3, "stamp": -5.0}, "absurd stamp"),
        ]
        expected = dict(shown()["rejected"])
        for fields, kind in cases:
            put(**fields)
            expected[kind] = expected.get(kind, 0) + 1
            wait_until(lambda k=kind: shown()["rejected"].get(k, 0) >= expected[k], 5, f"{fields} counted as {kind}")
        state = net.watch.latest()
        assert shown()["rejected"] == expected
        assert state["pointers"]["left"]["position"] == left and not state["fallen"]
        total = state["rejected"]
        assert all(total[k] >= n for k, n in expected.items())
        accepted = shown()["accepted"]
        put(seq=seq + 4, stamp=time.time())  # the stream goes on
        wait_until(lambda: shown()["accepted"] == accepted + 1, 5, "the next good sample accepted")
        # the device restarts (a new session: a new token): its seq starts again from 0
        token.undeclare()
        wait_until(lambda: not shown()["alive"], 5, "the old token gone")
        token = peer.liveliness().declare_token("biped/device/orderer")
        wait_until(lambda: shown()["alive"], 5, "the new token")
        put(seq=0, stamp=time.time())
        wait_until(lambda: shown()["accepted"] == accepted + 2, 5, "seq 0 of the restarted device accepted")
        t = net.watch.latest()["t"]
        wait_until(lambda: net.watch.latest()["t"] > t + 0.2, 5, "the simulation running on")
    finally:
        peer.close()


# ---------------------------------------------------------------------------------------- the page
def test_the_page_lists_each_device_with_its_latency_and_whether_it_is_stale():
    """The page's "Pointer sources" panel (the live server in this process, to read it)."""
    parser = argparse.ArgumentParser()
    add_zenoh_arguments(parser)
    port = free_port()
    live = LiveServer(LiveSettings(), port=0, zenoh_args=parser.parse_args(["--zenoh-listen", f"tcp/127.0.0.1:{port}"]))
    live.start()
    try:
        with NetProxy(port, delay_s=0.2, seed=4, lifetime_s=60) as link, Operator("pager", link.endpoint):

            def line() -> str:
                return next((x for x in live.ui.gui.sources.content.splitlines() if "**pager**" in x), "")

            found = wait_until(lambda: re.search(r"last sample \d+ ms ago · latency (\d+) ms", line()), 10, "latency")
            assert 195 <= int(found[1]) <= 700, line()  # 200 ms, and this process's load (server, proxy, device)
            t_stall = link.stall(2.5)
            wait_until(lambda: "**stale**" in line(), 2.3, "the device stale on the page")
            assert time.monotonic() < t_stall + 2.5 and "latency" in line()  # the last sample's latency stays
            wait_until(lambda: "**stale**" not in line(), 3, "the device fresh again")
            assert "refused: superseded" in line()  # the burst
    finally:
        live.stop()
