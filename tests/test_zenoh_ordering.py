"""The order of a device's stream and its bursts (issue 18): late, duplicate, future and absurd
samples refused by reason, the newest of a burst applied, the latency and the page's device lines."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from zenoh_harness import Payload

from app.live.zenoh_bridge import ZenohBridge
from app.live.zenoh_devices import DelayWindow, DeviceRegistry, device_lines
from app.session.ordering import FUTURE_S, RESTART_N, RESTART_S, StreamOrder
from app.session.pointers import SIDE_NAME, InvalidPointer, PointerMessage, RejectCounter, parse_pointer, reason_kind
from app.session.sources import PointerMailbox


def _msg(seq=None, stamp=None) -> PointerMessage:
    return PointerMessage(np.array([0.0, -0.16, 0.05]), None, seq, stamp)


def test_the_order_of_a_stream_refuses_late_duplicate_and_future_samples():
    wall = [1000.0]
    order = StreamOrder(lambda: wall[0])

    def offer(msg, now=0.0, side="r", source="device:a"):
        refusal = order.check(side, source, msg, now)
        if refusal is None:
            order.applied(side, source, msg, now)
        return None if refusal is None else refusal.kind

    assert offer(_msg(5, 999.9)) is None
    assert offer(_msg(4, 999.95)) == "out of order"  # by seq, whatever its stamp
    assert offer(_msg(5, 999.95)) == "duplicate"
    assert offer(_msg(6, 999.0)) is None  # seq rules where both have one
    assert offer(_msg(None, 998.0)) == "out of order"  # no seq: by stamp
    assert offer(_msg(None, 999.0)) == "duplicate"
    assert offer(_msg()) is None  # neither: not ordered (the browser's gizmos)
    assert offer(_msg(1), side="l") is None and offer(_msg(1), source="device:b") is None  # streams apart
    assert offer(_msg(7, 1000.0 + FUTURE_S + 0.01)) == "stamp in the future"
    assert offer(_msg(7, 1000.0 + FUTURE_S - 0.01)) is None
    order.forget("device:a")  # a new liveliness token: its seq may start again
    assert offer(_msg(0, 1000.0)) is None


def test_a_restarted_counter_is_refused_for_a_while_then_its_order_starts_again():
    order = StreamOrder(lambda: 1000.0)
    order.applied("r", "device:a", _msg(5000), 0.0)
    kinds = []
    for k in range(RESTART_N + 5):  # the device restarted at 0, 50 Hz
        now = 0.1 + k * 0.05
        refusal = order.check("r", "device:a", _msg(k), now)
        kinds.append(None if refusal is None else refusal.kind)
        if refusal is None:
            order.applied("r", "device:a", _msg(k), now)
    first = kinds.index(None)
    assert set(kinds[:first]) == {"out of order"} and first >= RESTART_N - 1
    assert first * 0.05 >= RESTART_S and set(kinds[first:]) == {None}  # in order again from there
    order.applied("r", "device:a", _msg(100), 5.0)  # one straggler does not restart it
    assert order.check("r", "device:a", _msg(3), 9.0).kind == "out of order"


def test_absurd_seq_and_stamp_values_have_their_own_reasons():
    cases = {
        b'{"position": [0, 0, 0], "seq": -1}': "absurd seq",
        b'{"position": [0, 0, 0], "seq": 9007199254740992}': "absurd seq",  # 2**53
        b'{"position": [0, 0, 0], "stamp": -0.5}': "absurd stamp",
        b'{"position": [0, 0, 0], "stamp": 1.8e12}': "absurd stamp",  # milliseconds
        b'{"position": [0, 0, 0], "seq": "1"}': "bad seq",
    }
    for payload, kind in cases.items():
        with pytest.raises(InvalidPointer) as e:
            parse_pointer(payload)
        assert reason_kind(str(e.value)) == kind, (payload, str(e.value))
    ok = parse_pointer(b'{"position": [0, 0, 0], "seq": 9007199254740991, "stamp": 0}')
    assert ok.seq == 2**53 - 1 and ok.stamp == 0.0


def test_the_mailbox_counts_each_refusal_by_reason_and_by_source():
    wall = [1000.0]
    raw = []
    mb = PointerMailbox(lambda: 0.0, wall_clock=lambda: wall[0], on_raw=lambda *a: raw.append(a))
    assert mb.offer("r", _msg(3, 999.0), "device:a", auto_claim=True)
    assert not mb.offer("r", _msg(2, 999.1), "device:a")
    assert not mb.offer("r", _msg(3, 999.1), "device:a")
    assert not mb.offer("r", _msg(4, 1002.0), "device:a")
    assert mb.rejects.by_reason() == {"out of order": 1, "duplicate": 1, "stamp in the future": 1}
    assert mb.rejects.of_source("device:a") == mb.rejects.by_reason() and mb.rejects.of_source("browser") == {}
    assert [a[3] for a in raw] == [True, False, False, False] and "arrived after 3" in raw[1][4]
    mb.restart_order("device:a")
    assert mb.offer("r", _msg(0, 999.5), "device:a")


def _pointer_sample(side: str, payload: bytes, name: bytes = b"kb"):
    import zenoh

    key, put = f"biped/pointer/{SIDE_NAME[side]}", zenoh.SampleKind.PUT
    return SimpleNamespace(kind=put, payload=Payload(payload), attachment=Payload(name), key_expr=key)


def _batch_bridge():
    rejects = RejectCounter()
    mailbox = PointerMailbox(lambda: 0.0, rejects, wall_clock=lambda: 1000.0)
    bridge = ZenohBridge(None, SimpleNamespace(snapshot=None), mailbox, rejects, clock=lambda: 0.0)
    bridge._sides = {f"biped/pointer/{n}": s for s, n in SIDE_NAME.items()}
    offered = []
    offer = mailbox.offer
    mailbox.offer = lambda side, msg, *a, **k: offered.append((side, msg.seq)) or offer(side, msg, *a, **k)
    return bridge, offered


def _good(side: str, seq: int, name: bytes = b"kb"):
    y = 0.16 if side == "l" else -0.16
    return _pointer_sample(side, json.dumps({"position": [0.01 * seq, y, 0.05], "seq": seq}).encode(), name)


def test_a_burst_applies_only_its_newest_sample_per_device_and_foot():
    bridge, offered = _batch_bridge()
    burst = [_good("r", k) for k in range(100)] + [_good("l", k) for k in range(3)] + [_good("r", 7, b"other")]
    burst.append(_pointer_sample("l", b"garbage"))  # the newest of the left foot is broken: the one before applies
    bridge._handle_batch(burst, math.inf)
    assert offered == [("r", 99), ("l", 2), ("r", 7)]
    assert bridge.rejects.by_reason() == {"superseded": 99 + 2, "not JSON": 1, "not the owner": 1}
    assert bridge.devices()["kb"]["rejected"] == {"superseded": 101, "not JSON": 1}
    assert bridge.mailbox.target("r")[0] == pytest.approx(0.99)
    # out of time: the newest is read whatever it is, the older ones are superseded unread
    bridge, offered = _batch_bridge()
    bridge._handle_batch([_good("l", 1), _good("l", 2), _pointer_sample("l", b"garbage")], -math.inf)
    assert offered == [] and bridge.rejects.by_reason() == {"not JSON": 1, "superseded": 2}


def test_the_latency_shows_where_the_device_clock_is_sane():
    reg = DeviceRegistry(lambda: 0.0)
    rng = np.random.default_rng(0)
    for k in range(300):  # 6 s at 50 Hz: through 150 +- 50 ms; 3 s behind; 0.2 s ahead; a clock since boot
        sent = 1000.0 + 0.02 * k
        arrival = sent + 0.15 + rng.uniform(-0.05, 0.05)
        reg.stamp("synced", sent, arrival)
        reg.stamp("behind", sent - 3.0, arrival)
        reg.stamp("ahead", sent + 0.2, arrival)
        reg.stamp("boot", 5000.0 + 0.02 * k, 1.8e9 + 0.02 * k)
        for name in ("synced", "behind", "ahead", "boot", "silent"):
            reg.sample(name, "l", True)
    devices = reg.listing({}, 0.2)
    synced = devices["synced"]
    assert synced["clock_sane"] and 0.1 <= synced["latency_s"] <= 0.2 and 0.1 <= synced["clock_offset_s"] < 0.11
    for name in ("behind", "ahead", "boot"):
        assert devices[name]["clock_sane"] is False and devices[name]["latency_s"] is None, (name, devices[name])
    assert devices["behind"]["clock_offset_s"] == pytest.approx(3.1, abs=0.02)
    assert devices["silent"]["clock_sane"] is None and devices["silent"]["clock_offset_s"] is None
    # a burst after a 2 s stall: its samples are 2 s late, the clock judgement holds (the fastest of 5 s)
    for k in range(100):
        reg.stamp("synced", 1006.0 + 0.02 * k, 1008.1)
    synced = reg.listing({}, 0.2)["synced"]
    assert synced["clock_sane"] and synced["latency_s"] == pytest.approx(0.12, abs=0.01)
    assert synced["clock_offset_s"] < 0.11
    reg.stamp("synced", 1020.0, 1019.0)  # one stamp from the future (the mailbox refuses it): not counted
    assert reg.listing({}, 0.2)["synced"]["clock_sane"]


def test_the_window_forgets_delays_older_than_5_s():
    w = DelayWindow(5.0)
    w.add(0.0, 0.1)
    w.add(1.0, 0.3)
    w.add(4.0, 0.2)
    assert w.smallest == 0.1
    w.add(5.5, 0.25)  # the 0.1 of t = 0 is gone
    assert w.smallest == 0.2 and w.last == 0.25
    w.add(9.5, 0.4)
    assert w.smallest == 0.25
    w.add(11.0, 0.5)
    assert w.smallest == 0.4


def test_the_page_s_device_lines():
    base = {"alive": True, "sides": ["right"], "drives": ["right"], "accepted": 9, "refused": 0, "rejected": {}}
    lines = device_lines(
        {
            "kb": {**base, "last_sample_age_s": 0.012, "stale": False, "latency_s": 0.152, "clock_offset_s": 0.1,
                   "clock_sane": True},
            "far": {**base, "last_sample_age_s": 2.04, "stale": True, "latency_s": None, "clock_offset_s": 3.2,
                    "clock_sane": False, "rejected": {"superseded": 99, "out of order": 2, "duplicate": 1}},
            "gone": {**base, "alive": False, "last_sample_age_s": None, "stale": True, "latency_s": None,
                     "clock_offset_s": None, "clock_sane": None},
        }
    )  # fmt: skip
    assert lines == [
        "- device **far**: **stale**: last sample 2.0 s ago · clock not in sync (stamps +3.20 s off): no latency"
        " · refused: superseded 99, out of order 2",
        "- device **gone**: gone · no sample yet",
        "- device **kb**: last sample 12 ms ago · latency 152 ms",
    ]
    assert device_lines({}) == ["- devices: none connected"]


def test_superseded_samples_are_counted_but_not_logged():
    logged = []
    rc = RejectCounter(log=logged.append, clock=lambda: 0.0)
    rc.add("device:a", "superseded by ...", kind="superseded")
    rc.add("device:a", "not JSON (x)", kind="not JSON")
    assert rc.by_reason() == {"superseded": 1, "not JSON": 1} and len(logged) == 1
