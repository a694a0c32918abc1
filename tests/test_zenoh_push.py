"""Pushes over Zenoh (``biped/push``): validated like pointer samples, a bad one refused with
a clear reason and counted under a fixed kind, a good one queued for the loop's next tick;
over a real Zenoh link between two sessions of this process."""

from __future__ import annotations

import json
import time
from types import SimpleNamespace

import zenoh
from test_zenoh_units import _args
from zenoh_harness import Payload, free_port, wait_until

from app.live.zenoh_bridge import ZenohBridge
from app.live.zenoh_push import PUSHES_PER_S
from app.session.pointers import RejectCounter
from app.session.sources import PointerMailbox


def _push_sample(payload: bytes, name: bytes = b"pusher", kind=zenoh.SampleKind.PUT):
    return SimpleNamespace(kind=kind, payload=Payload(payload), attachment=Payload(name))


def _bridge(t: list[float], loop=None):
    rejects = RejectCounter()
    mailbox = PointerMailbox(lambda: t[0], rejects)
    loop = loop or SimpleNamespace(snapshot=None)
    return ZenohBridge(None, loop, mailbox, rejects, clock=lambda: t[0]), mailbox, rejects


def test_a_good_push_is_queued_and_bad_ones_are_counted_by_a_fixed_kind():
    t = [0.0]
    bridge, mailbox, rejects = _bridge(t)
    on = bridge.pushes.on_sample
    on(_push_sample(json.dumps({"force": [120.0, 0, 0], "duration": 0.1}).encode()))
    (push,) = mailbox.poll_pushes(2.5)
    assert push.force == (120.0, 0.0, 0.0) and push.duration == 0.1 and push.t == 2.5  # from the next tick
    bad = [
        b"{not json",
        b'{"force": [1, 2, 3]}',
        b'{"force": [1, "x", 3], "duration": 0.1}',
        b'{"force": [5000, 0, 0], "duration": 0.1}',
        b'{"force": [100, 0, 0], "duration": -1}',
        b"x" * 5000,
    ]
    for payload in bad:
        on(_push_sample(payload))
    on(_push_sample(b"", kind=zenoh.SampleKind.DELETE))
    assert rejects.by_reason() == {
        "push not JSON": 1,
        "push incomplete": 1,
        "push force not 3 numbers": 1,
        "push force too large": 1,
        "push bad duration": 1,
        "push too large": 1,
        "push delete": 1,
    }
    assert mailbox.poll_pushes(2.6) == []
    assert any("over 2000 N" in line for line in rejects.last)  # the reason says what is wrong


def test_pushes_are_refused_while_locked_out_fallen_replaying_or_flooding():
    t = [0.0]
    loop = SimpleNamespace(snapshot=SimpleNamespace(fell=True), session=SimpleNamespace(source=None))
    bridge, mailbox, rejects = _bridge(t, loop)
    loop.session.source = mailbox
    good = json.dumps({"force": [0, 80.0, 0], "duration": 0.2}).encode()
    bridge.pushes.on_sample(_push_sample(good))  # fallen
    loop.snapshot.fell = False
    loop.session.source = object()  # a replay drives the robot
    bridge.pushes.on_sample(_push_sample(good))
    loop.session.source = mailbox
    bridge.devices_allowed = False
    bridge.pushes.on_sample(_push_sample(good))
    bridge.devices_allowed = True
    for _ in range(PUSHES_PER_S + 3):  # in one second
        t[0] += 0.01
        bridge.pushes.on_sample(_push_sample(good))
    assert len(mailbox.poll_pushes(1.0)) == PUSHES_PER_S
    assert rejects.by_reason() == {"fallen": 1, "replaying": 1, "devices locked out": 1, "push flood": 3}
    t[0] += 1.0  # a second later it may push again
    bridge.pushes.on_sample(_push_sample(good))
    assert len(mailbox.poll_pushes(2.0)) == 1


def test_a_push_over_a_real_zenoh_link_reaches_the_mailbox():
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    rejects = RejectCounter()
    mailbox = PointerMailbox(time.monotonic, rejects)
    loop = SimpleNamespace(snapshot=None, session=SimpleNamespace(source=mailbox))
    bridge = ZenohBridge.from_args(_args("--zenoh-listen", endpoint), loop, mailbox, rejects).start()
    cfg = zenoh.Config()
    cfg.insert_json5("connect/endpoints", json.dumps([endpoint]))
    cfg.insert_json5("scouting/multicast/enabled", "false")
    device = zenoh.open(cfg)
    try:
        got: list = []

        def sent() -> bool:
            device.put("biped/push", b'{"force": [0, -90.5, 0], "duration": 0.15}', attachment=b"tester")
            device.put("biped/push", b'{"force": "left"}', attachment=b"tester")
            got.extend(mailbox.poll_pushes(0.0))
            return bool(got)

        wait_until(sent, 10.0, "a push through Zenoh", poll=0.3)
        assert got[0].force == (0.0, -90.5, 0.0) and got[0].duration == 0.15
        # the malformed one, sent after it, is counted on Zenoh's thread when it arrives
        wait_until(lambda: rejects.of_source("device:tester").get("push incomplete", 0) >= 1, 10.0, "the refusal")
    finally:
        device.close()
        bridge.close()
