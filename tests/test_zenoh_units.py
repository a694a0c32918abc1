"""Zenoh bridge and device pieces without a robot: options, errors, reason kinds, the pointer pad."""

from __future__ import annotations

import argparse
import json
import math
import socket
import subprocess
import time
from types import SimpleNamespace

import numpy as np
import pytest
from zenoh_harness import ENV, PYTHON, ROOT, Payload, free_port, server_command

from app.devices.pad import LIFT, PRESS, PointerPad
from app.live.zenoh_bridge import ZenohBridge
from app.live.zenoh_config import ZenohError, add_zenoh_arguments, check_endpoint, zenoh_config
from app.live.zenoh_state import STATE_SCHEMA
from app.session.pointers import InvalidPointer, RejectCounter, parse_pointer, reason_kind
from app.session.sources import PointerMailbox


def _args(*argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_zenoh_arguments(p)
    return p.parse_args(list(argv))


def _bridge(*argv: str) -> ZenohBridge:
    rejects = RejectCounter()
    return ZenohBridge.from_args(_args(*argv), SimpleNamespace(snapshot=None), PointerMailbox(lambda: 0.0), rejects)


def test_defaults_are_a_loopback_peer_without_scouting():
    cfg = zenoh_config()
    assert json.loads(cfg.get_json("listen/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(cfg.get_json("connect/endpoints")) == []
    assert cfg.get_json("mode") == '"peer"'
    assert cfg.get_json("scouting/multicast/enabled") == "false"
    assert cfg.get_json("scouting/gossip/enabled") == "false"
    a = _args()
    assert (a.zenoh_listen, a.zenoh_connect, a.zenoh_prefix, a.zenoh_config, a.no_zenoh) == (
        None,
        [],
        "biped",
        None,
        False,
    )


def test_a_config_file_rules_what_it_sets_and_options_override(tmp_path):
    f = tmp_path / "z.json5"
    f.write_text('{ mode: "router", listen: { endpoints: ["tcp/127.0.0.1:7999"] }, // a comment\n}')
    cfg = zenoh_config(config_file=str(f))
    assert cfg.get_json("mode") == '"router"'
    assert json.loads(cfg.get_json("listen/endpoints")) == ["tcp/127.0.0.1:7999"]
    assert cfg.get_json("scouting/multicast/enabled") == "false"  # not in the file: the safe default
    cfg = zenoh_config(listen=["tcp/127.0.0.1:7000"], config_file=str(f))
    assert json.loads(cfg.get_json("listen/endpoints")) == ["tcp/127.0.0.1:7000"]


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["--zenoh-listen", "garbage"], "bad Zenoh listen endpoint 'garbage'"),
        (["--zenoh-listen", "tcp/127.0.0.1:abc"], "a port 0-65535"),
        (["--zenoh-listen", "tcp/127.0.0.1:99999"], "a port 0-65535"),
        (["--zenoh-connect", "127.0.0.1:7447"], "bad Zenoh connect endpoint"),
        (["--zenoh-listen", "tcp/10.255.255.1:7447"], "no such address on this machine"),
        (["--zenoh-listen", "foo/bar"], "Zenoh cannot start"),
        (["--zenoh-config", "/nonexistent/z.json5"], "cannot read the Zenoh config /nonexistent/z.json5"),
        (["--zenoh-prefix", "bi ped"], "bad Zenoh prefix"),
    ],
)
def test_bad_options_are_one_clear_line(argv, says):
    with pytest.raises(ZenohError) as e:
        _bridge("--zenoh-listen", f"tcp/127.0.0.1:{free_port()}", *argv)
    msg = str(e.value)
    assert says in msg and "\n" not in msg and ".rs:" not in msg, msg


def test_an_invalid_config_file_and_a_port_in_use(tmp_path):
    f = tmp_path / "bad.json5"
    f.write_text("{ mode: 'peer', ")
    with pytest.raises(ZenohError, match=r"the Zenoh config .*bad.json5 is not valid") as e:
        _bridge("--zenoh-config", str(f))
    assert "\n" not in str(e.value)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(ZenohError, match=f"cannot listen on tcp/127.0.0.1:{port}: the port is in use"):
            _bridge("--zenoh-listen", f"tcp/127.0.0.1:{port}")


def test_no_zenoh_is_a_bridge_that_does_nothing():
    b = _bridge("--no-zenoh")
    assert not b.enabled and b.start() is b and b.devices() == {}
    b.close()


def test_check_endpoint_accepts_what_zenoh_takes():
    for e in (
        "tcp/127.0.0.1:7447",
        "tcp/[::1]:7447",
        "tls/example.org:7447",
        "udp/0.0.0.0:0",
        "unixsock-stream//tmp/z",
    ):
        assert check_endpoint(e) == e


def test_every_parse_reason_has_a_fixed_kind():
    cases = {
        b"": "not JSON",
        b"x" * 5000: "too large",
        b"[]": "no position",
        b'{"position": [1]}': "position not a list of 3",
        b'{"position": {"a": 1}}': "position not a list of 3",
        b'{"position": ["a", 1, 2]}': "position not numbers",
        b'{"position": [NaN, 1, 2]}': "position not finite",
        b'{"position": [1e300, 1, 2]}': "position too far",
        b'{"position": [1, 1, 2], "yaw": "n"}': "bad yaw",
        b'{"position": [1, 1, 2], "seq": true}': "bad seq",
        b'{"position": [1, 1, 2], "stamp": NaN}': "bad stamp",
    }
    for payload, kind in cases.items():
        with pytest.raises(InvalidPointer) as e:
            parse_pointer(payload)
        assert reason_kind(str(e.value)) == kind, (payload[:40], str(e.value))


def test_state_schema_names_the_required_fields():
    assert {"t", "mode", "fallen", "zmp", "zmp_ref", "com", "feet", "pointers", "joints", "realtime_factor"} <= set(
        STATE_SCHEMA["required"]
    )
    assert "rejected" in STATE_SCHEMA["properties"]


def _pad() -> PointerPad:
    state = {"feet": {"left": [0.0, 0.16, 0.0], "right": [0.0, -0.16, 0.0]}}
    return PointerPad.from_state(state)


def test_pointer_pad_lifts_puts_down_moves_and_turns():
    pad = _pad()
    assert pad.selected == "r"
    pad.toggle_raise()
    assert pad.raised["r"] and math.isclose(pad.position["r"][2], LIFT)
    pad.move(dx=0.1)
    assert np.allclose(pad.position["r"], [0.1, -0.16, LIFT])
    pad.toggle_raise()
    assert not pad.raised["r"] and math.isclose(pad.position["r"][2], -PRESS)
    pad.switch()
    pad.move(dx=5.0, dz=5.0)  # bounded around where it started
    assert pad.position["l"][0] <= 0.8 + 1e-9 and pad.position["l"][2] <= 0.5 + 1e-9
    pad.turn(4.0)
    assert -math.pi <= pad.yaw["l"] <= math.pi
    assert set(pad.messages()) == {"l", "r"}


def test_keyboard_keys():
    import curses

    from app.devices.keyboard import apply_key

    pad = _pad()
    for k in ("\t", "l", " ", "w", "a", "+", "q"):
        assert apply_key(pad, k)
    assert pad.selected == "l" and pad.raised["l"]
    assert np.allclose(pad.position["l"], [0.02, 0.18, LIFT + 0.01])
    assert apply_key(pad, curses.KEY_DOWN) and math.isclose(pad.position["l"][0], 0.0, abs_tol=1e-12)
    assert pad.yaw["l"] > 0
    assert not apply_key(pad, 27) and not apply_key(pad, "x")


def test_spacemouse_mapping_and_its_absence():
    from app.devices.spacemouse import SpaceMouseError, SpaceMouseMapper, open_spacemouse

    m = SpaceMouseMapper(_pad())
    reading = SimpleNamespace(x=0.0, y=1.0, z=0.0, yaw=0.0, buttons=[0, 0])
    m.apply(reading, 0.1)  # full forward for 0.1 s
    assert math.isclose(m.pad.position["r"][0], 0.025, rel_tol=1e-6)
    m.apply(SimpleNamespace(x=0.01, y=0.0, z=0.0, yaw=0.0, buttons=[1, 0]), 0.1)  # button 0: switch
    m.apply(SimpleNamespace(x=0.0, y=0.0, z=0.0, yaw=0.0, buttons=[1, 1]), 0.1)  # held 0, pressed 1: lift
    assert m.pad.selected == "l" and m.pad.raised["l"] and not m.pad.raised["r"]
    try:
        import pyspacemouse  # noqa: F401
    except ImportError:
        with pytest.raises(SpaceMouseError, match="needs the optional package pyspacemouse"):
            open_spacemouse()


def _cli(*argv: str, timeout: float = 30) -> subprocess.CompletedProcess:
    return subprocess.run(
        [PYTHON, "-m", "app.cli", *argv], env=ENV, cwd=ROOT, capture_output=True, text=True, timeout=timeout
    )


def test_device_commands_fail_in_one_line():
    track = str(ROOT / "recordings" / "lift_hold_right.mcap")
    cases = [
        (["device", "play", track, "--connect", "nonsense"], "bad Zenoh connect endpoint 'nonsense'"),
        (["device", "play", track, "--connect", f"tcp/127.0.0.1:{free_port()}", "--wait", "0.3"], "nothing answers"),
        (["device", "play", "/nonexistent.mcap", "--wait", "0.3"], "not found"),
        (["device", "spacemouse"], "pyspacemouse"),
    ]
    for argv, says in cases:
        r = _cli(*argv)
        lines = r.stderr.strip().splitlines()
        assert r.returncode != 0 and len(lines) == 1 and says in lines[0], (argv, r.returncode, r.stderr)


def test_server_port_in_use_exits_non_zero_in_one_line():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = subprocess.run(
            server_command("--zenoh-listen", f"tcp/127.0.0.1:{port}"),
            env=ENV, cwd=ROOT, capture_output=True, text=True, timeout=60,
        )  # fmt: skip
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "the port is in use" in lines[0], r.stderr


def _sample(position, name: bytes = b"kb"):
    import zenoh

    payload = Payload(json.dumps({"position": position}).encode())
    return SimpleNamespace(kind=zenoh.SampleKind.PUT, payload=payload, attachment=Payload(name))


def test_the_operator_takes_a_foot_back_from_a_streaming_device():
    t = [0.0]
    rejects = RejectCounter()
    mailbox = PointerMailbox(lambda: t[0], rejects)
    bridge = ZenohBridge(None, SimpleNamespace(snapshot=None), mailbox, rejects, clock=lambda: t[0])
    p = [0.0, -0.16, 0.05]
    for _ in range(3):
        t[0] += 0.02
        bridge._on_pointer("r", _sample(p))
    assert mailbox.owner("r") == "device:kb"
    mailbox.claim("r", "browser")  # the page's "take back"
    for _ in range(20):  # the device streams on, unmoved: refused, the browser keeps the foot
        t[0] += 0.02
        bridge._on_pointer("r", _sample(p))
    assert mailbox.owner("r") == "browser"
    assert bridge.rejects.by_reason() == {"not the owner": 20}
    t[0] += 0.02
    bridge._on_pointer("r", _sample([0.05, -0.16, 0.05]))  # its operator moves it: it takes the foot again
    assert mailbox.owner("r") == "device:kb"
    mailbox.claim("r", "browser")
    t[0] += 0.5  # it pauses (a new stream after): it takes the idle foot
    bridge._on_pointer("r", _sample([0.05, -0.16, 0.05]))
    assert mailbox.owner("r") == "device:kb"
    bridge._on_pointer("r", _sample(p, b"other"))  # another device while this one streams: refused
    assert mailbox.owner("r") == "device:kb"
    assert bridge.devices()["other"]["refused"] == 1 and bridge.devices()["kb"]["drives"] == ["right"]


def test_devices_can_be_locked_out():
    rejects = RejectCounter()
    mailbox = PointerMailbox(lambda: 0.0, rejects)
    bridge = ZenohBridge(None, SimpleNamespace(snapshot=None), mailbox, rejects, clock=lambda: 0.0)
    bridge.devices_allowed = False
    bridge._on_pointer("r", _sample([0.0, -0.16, 0.05]))
    assert mailbox.owner("r") == "browser" and rejects.by_reason() == {"devices locked out": 1}
    bridge.devices_allowed = True
    bridge._on_pointer("r", _sample([0.0, -0.16, 0.05]))
    assert mailbox.owner("r") == "device:kb"


def test_no_device_input_while_fallen_or_replaying():
    rejects = RejectCounter()
    mailbox = PointerMailbox(lambda: 0.0, rejects)
    loop = SimpleNamespace(snapshot=SimpleNamespace(fell=True), session=SimpleNamespace(source=mailbox))
    bridge = ZenohBridge(None, loop, mailbox, rejects, clock=lambda: 0.0)
    bridge._on_pointer("r", _sample([0.0, -0.16, 0.05]))
    loop.snapshot.fell = False
    loop.session.source = object()  # a replay's own source
    bridge._on_pointer("r", _sample([0.0, -0.16, 0.05]))
    assert mailbox.owner("r") == "browser" and rejects.by_reason() == {"fallen": 1, "replaying": 1}
    loop.session.source = mailbox
    bridge._on_pointer("r", _sample([0.0, -0.16, 0.05]))
    assert mailbox.owner("r") == "device:kb"


# ---------------------------------------------------------------------------------------- order, bursts, clocks
class _FakeLink:
    """A device link whose state's simulation time runs as ``clock`` says (one value per poll)."""

    prefix, name = "biped", "fake"

    def __init__(self, clock) -> None:
        self.clock, self.sent = clock, []

    def state(self) -> dict:
        return {"t": next(self.clock), "feet": {"left": [0, 0.16, 0], "right": [0, -0.16, 0]}}

    def wait_for_state(self, timeout):
        return self.state()

    def wait_for_server(self, timeout):
        return True

    def send(self, side, position, yaw=None) -> None:
        self.sent.append((side, round(float(position[0]), 3)))


def test_follow_paces_a_track_by_the_robot_s_clock_and_skips_what_a_jump_leaves_behind():
    import itertools

    from app.devices.play import play_track
    from app.errors import AppError
    from app.session.sources import PointerSample

    track = [PointerSample(0.02 * k, s, (0.02 * k, 0.16 if s == "l" else -0.16, 0.0)) for k in range(51) for s in "lr"]
    # the robot at half speed (5 ms polls, 2.5 ms of simulation each), then a jump of 0.4 s (a stalled link)
    times = itertools.chain((10.0 + 0.0025 * k for k in range(200)), (10.9 + 0.0025 * k for k in range(10**6)))
    link = _FakeLink(times)
    t0 = time.monotonic()
    summary = play_track(track, link, follow=True)
    assert summary["sent"] + summary["skipped"] == len(track) and 30 <= summary["skipped"] <= 50
    assert time.monotonic() - t0 > 0.9  # half of 1 s of track, waited for at half speed (and more)
    for side in "lr":
        xs = [x for s, x in link.sent if s == side]
        assert xs == sorted(xs) and xs[-1] == 1.0  # in order, to the end
    with pytest.raises(AppError, match="went back"):  # a reset on the page
        play_track(track, _FakeLink(itertools.chain([5.0, 5.0], itertools.repeat(0.1))), follow=True)
