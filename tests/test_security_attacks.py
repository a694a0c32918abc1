"""The page's server attacked as an attacker would, without a browser: a client without the
token, a watch-only client that tries to drive, crafted widget values and recordings
choices, a flood of messages. A real `LiveServer` (viser, MuJoCo, the controller) per module;
each attack is its own test. (A real Chromium page of another origin: test_security_browser.py.)"""

from __future__ import annotations

import asyncio
import json
import logging
import shutil
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from argparse import Namespace

import numpy as np
import pytest
import websockets
from browser import refused, wait_for

from app.live.page_gate import RATE
from app.live.server import LiveServer, LiveSettings, free_port
from app.live.viewer import PageClient, connect, drag_message
from app.paths import RECORDINGS

pytestmark = pytest.mark.serial  # a live server in realtime, a network: the realtime lane (scripts/test.sh)


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    server = LiveServer(LiveSettings(), port=free_port(), record_dir=tmp_path_factory.mktemp("recordings")).start()
    wait_for(lambda: server.app.loop.snapshot.t > 0.2, 60, "the robot to run")
    yield server
    server.stop()


def http(url: str, **headers: str) -> tuple[int, str]:
    try:
        with urllib.request.urlopen(urllib.request.Request(url, headers=headers), timeout=10) as r:
            return r.status, r.read(2000).decode(errors="replace")
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode(errors="replace")


async def page(url: str, origin: str | None = None) -> PageClient:
    """A page without a browser, connected (its first camera message sent)."""
    return await PageClient(await connect(url, origin=origin)).start()


def run(coro):
    return asyncio.run(coro)


async def until(cond, timeout: float, what: str) -> None:
    """``wait_for`` that lets the pages' own readers run meanwhile."""
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, f"timed out after {timeout:g} s waiting for {what}"
        await asyncio.sleep(0.02)


def test_a_client_without_the_token_is_refused(live, caplog):
    base = f"http://127.0.0.1:{live.port}"
    panels, before = len(live.lock.panels), dict(live.gate.refusals.by_reason())
    for path in ("/", "/watch", "/index.html", "/?token=" + "x" * 24):
        status, body = http(base + path)
        assert status == 403 and "Open the URL that <code>biped-teleop serve</code> printed" in body, (path, status)
    assert http(live.url)[0] == 200  # the printed URL

    async def attempts() -> list[int]:
        codes = []
        ws = f"ws://127.0.0.1:{live.port}/"
        for url, origin in ((ws, None), (ws + "?token=guess", None), (ws, f"http://127.0.0.1:{live.port}")):
            with pytest.raises(websockets.InvalidStatus) as exc:
                await page(url, origin)
            codes.append(exc.value.response.status_code)
        return codes

    with caplog.at_level(logging.WARNING, logger="biped.page"):
        assert run(attempts()) == [403, 403, 403]
    after = live.gate.refusals.by_reason()
    assert after.get("no token", 0) - before.get("no token", 0) == 5  # 3 pages, 2 websockets
    assert after.get("wrong token", 0) - before.get("wrong token", 0) == 2
    assert len(live.lock.panels) == panels and not live.server.get_clients()  # nothing reached the control lock
    lines = [r.getMessage() for r in caplog.records if "refused a websocket" in r.getMessage()]
    assert len(lines) == len(set(lines)) == 3, lines  # each origin and reason once


def test_a_websocket_from_another_origin_is_refused_and_logged_once_per_origin(live, caplog):
    before = refused(live, "origin")

    async def attempts() -> None:
        for origin in ("http://evil.example.com", "http://evil.example.com", f"http://127.0.0.2:{live.port}"):
            with pytest.raises(websockets.InvalidStatus):
                await page(live.ws_url, origin)  # with the token, as if it had leaked

    with caplog.at_level(logging.WARNING, logger="biped.page"):
        run(attempts())
    assert refused(live, "origin") - before == 3
    lines = [r.getMessage() for r in caplog.records if "(origin)" in r.getMessage()]
    assert lines == ["refused a websocket (origin): http://evil.example.com",
                     f"refused a websocket (origin): http://127.0.0.2:{live.port}"]  # fmt: skip
    assert not live.server.get_clients() and live.lock.operator is None


def test_a_watch_only_client_sends_gizmo_and_control_messages_refused_and_counted(live):
    gizmo = live.ui.gizmos.feet["r"].move
    start, before = np.array(gizmo.position), refused(live, "watch-only")

    async def attack() -> None:
        watcher = await page(live.watch_url.replace("http://", "ws://"))

        def alone() -> bool:  # viser lists a client before its connect callback has given it a panel
            clients = set(live.server.get_clients())
            return len(clients) == 1 and set(live.lock.panels) == clients

        wait_for(alone, 10, "the watcher to connect, alone, with its panel")
        (cid,) = live.server.get_clients()
        assert live.lock.operator is None and live.lock.panels[cid].button is None  # alone, and still never drives
        await watcher.wait_for_widget("Pause")
        for _ in range(5):
            await watcher.drag("/pointer/right", start + np.array([0.0, 0.0, 0.25]))
            await watcher.set_value("Pause", True)
            await watcher.set_value("Terrain", "stairs")
        await watcher.send({"type": "ShareUrlRequest"})
        wait_for(lambda: refused(live, "watch-only") - before >= 21, 10, "the watcher's messages to be refused")
        terrain = watcher.widgets["Terrain"]["uuid"]
        await until(lambda: watcher.updates[terrain] >= 1, 10, "the watcher's page told the real terrain")
        assert watcher.widgets["Terrain"]["value"] == "flat"  # its own click is put back
        await watcher.close()

    run(attack())
    assert refused(live, "watch-only") - before == 21  # 5 x (drag start, drag, Pause, Terrain), the share URL
    snap = live.app.loop.snapshot
    assert not snap.paused and snap.mode == "D" and live.app.settings.terrain == "flat"
    # dropped before viser: viser would have moved its handle before any callback of ours ran
    np.testing.assert_array_equal(np.array(gizmo.position), start)
    assert live.ui.gui.terrain.value == "flat" and live.server._share_tunnel is None


def test_a_pages_own_buttons_pass_and_another_pages_do_not(live):
    """The control lock's button is each page's own (client-scoped in viser): a page's click on
    its own passes the checks, a click on another page's is not offered to it."""
    before = refused(live, "not offered")

    async def hand_over() -> None:
        first = await page(live.ws_url)
        wait_for(lambda: live.lock.operator is not None, 10, "the first page to drive")
        (a,) = live.server.get_clients()
        second = await page(live.ws_url)
        wait_for(lambda: len(live.lock.panels) == 2, 10, "the second page")
        theirs = await first.wait_for_widget("Release control")
        await second.send({"type": "GuiUpdateMessage", "uuid": theirs, "updates": {"value": True}})
        wait_for(lambda: refused(live, "not offered") > before, 10, "a click on the other page's button refused")
        assert live.lock.operator == a
        await first.set_value("Release control", True)  # its own
        wait_for(lambda: live.lock.operator not in (None, a), 10, "control handed to the second page")
        await first.close()
        await second.close()

    run(hand_over())
    wait_for(lambda: not live.lock.panels, 10, "both pages to leave")


def test_a_crafted_recordings_choice_is_refused_and_no_file_is_opened(live):
    folder, panel = live.app.recording.folder, live.ui.record_panel
    choice = panel.h.files
    doomed = folder / "session-20260101-000000.mcap"
    shutil.copy(RECORDINGS / "stand_10s.mcap", doomed)
    wait_for(lambda: doomed.name in choice.options, 10, "the page to list the new recording")
    opened: list[str] = []
    watching = threading.Event()
    sys.addaudithook(lambda event, args: watching.is_set() and event == "open" and opened.append(str(args[0])))
    before = refused(live, "not offered")

    async def attack() -> None:
        operator = await page(live.ws_url)
        wait_for(lambda: live.lock.operator is not None, 10, "the page to drive")
        await operator.wait_for_widget("Recording")
        watching.set()
        for crafted in ("../../etc/passwd", "/etc/passwd", str(doomed.resolve()), "track: ../../../etc/passwd"):
            await operator.set_value("Recording", crafted)
        uuid = await operator.wait_for_widget("Recording")  # a choice with the options it would need
        await operator.send({"type": "GuiUpdateMessage", "uuid": uuid,
                             "updates": {"options": ["/etc/passwd"], "value": "/etc/passwd"}})  # fmt: skip
        wait_for(lambda: refused(live, "not offered") - before >= 5, 10, "the crafted choices to be refused")
        assert choice.value != doomed.name and "passwd" not in choice.value
        await operator.set_value("Recording", doomed.name)  # offered: it is listed
        wait_for(lambda: choice.value == doomed.name, 10, "the listed choice")
        panel.write = lambda: None  # the page's list refreshes 4 times a second: not before the click
        doomed.unlink()  # ... and the file vanishes before Replay
        await operator.set_value("Replay from the start", True)
        wait_for(lambda: refused(live, "not offered") - before >= 6, 10, "the vanished file to be refused")
        del panel.write
        watching.clear()
        await operator.close()

    run(attack())
    assert live.app.replay is None
    assert not [p for p in opened if "passwd" in p or doomed.name in p], opened


def test_numbers_outside_a_controls_range_are_refused_not_clamped(live):
    slider = live.ui.record_panel.h.speed
    before = {r: refused(live, r) for r in ("out of range", "malformed", "not offered")}

    async def attack() -> None:
        operator = await page(live.ws_url)
        wait_for(lambda: live.lock.operator is not None, 10, "the page to drive")
        for value in (1000.0, -1.0, 0.2, float("nan"), "4", True):
            await operator.set_value("Replay speed", value)
        await operator.set_value("Body rotator", "yes")
        await operator.set_value("Terrain", "moon")
        await operator.set_value("Take over: drive from here", True)  # disabled: no replay runs
        await operator.set_value("Replay speed", 2.0)  # offered: passes
        wait_for(lambda: slider.value == 2.0, 10, "the offered speed")
        await operator.close()

    run(attack())
    assert refused(live, "out of range") - before["out of range"] == 3
    assert refused(live, "malformed") - before["malformed"] == 4
    assert refused(live, "not offered") - before["not offered"] == 2
    assert live.app.settings.terrain == "flat" and live.app.settings.body_rotator is True
    with pytest.raises(ValueError, match=r"0\.25x to 4x"):  # the app refuses too, whoever asks
        live.app.set_speed(1000.0)


def test_a_flood_from_an_operator_page_keeps_realtime_and_the_state_rate():
    """10 000 messages a second for 5 s from one page that drives (in another process): the server
    reads no more of it than a page's budget (the rest waits in TCP, on the sender's side), and the
    loop keeps realtime, the Zenoh state its 50 Hz and the page its scene updates."""
    zenoh = Namespace(zenoh_listen=[f"tcp/127.0.0.1:{free_port()}"], zenoh_connect=[], zenoh_config=None,
                      zenoh_prefix="biped", no_zenoh=False, zenoh_insecure=False)  # fmt: skip
    live = LiveServer(LiveSettings(), port=free_port(), zenoh_args=zenoh).start()
    try:
        wait_for(lambda: live.app.loop.snapshot.t > 1.0, 60, "the robot to run")
        b0, v0, _ = live.app.loop.snapshot.t, time.monotonic(), time.sleep(2.0)
        before = (live.app.loop.snapshot.t - b0) / (time.monotonic() - v0)  # without a flood (for the message)
        right = live.app.loop.snapshot.feet["r"]
        message = drag_message("/pointer/right", right - np.array([0.0, 0.0, 0.01]))  # valid: resting on the sole
        code = ("import asyncio, json; from app.live.viewer import flood; "
                f"print(json.dumps(asyncio.run(flood({live.ws_url!r}, 10000, 5.0, {message!r}))))")  # fmt: skip
        proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
        (cid,) = wait_for(lambda: live.server.get_clients(), 30, "the flooding page to connect")
        conn = live.guard.connection(cid)
        time.sleep(1.0)  # the flood under way (it starts 0.5 s after connecting)

        def sample() -> tuple:
            snap = live.app.loop.snapshot
            return snap.t, time.monotonic(), live.bridge.states_published, live.ui.frames, conn.received

        (t0, w0, s0, f0, m0), _, (t1, w1, s1, f1, m1) = sample(), time.sleep(3.0), sample()
        out, _ = proc.communicate(timeout=60)
        assert proc.returncode == 0, out
        sent = json.loads(out.strip().splitlines()[-1])
    finally:
        live.stop()
    wall = w1 - w0
    assert sent["tried"] == 50_000 and sent["seconds"] >= 5.0, sent
    assert refused(live, "too many messages") > 0, "the page never went over its budget: no flood"
    assert (m1 - m0) / wall < 3 * RATE, f"the server read {(m1 - m0) / wall:.0f} messages a second of the flood"
    assert (t1 - t0) / wall >= 0.95, f"realtime factor {(t1 - t0) / wall:.3f} under the flood ({before:.3f} before it)"
    assert (s1 - s0) / wall >= 45, f"the state at {(s1 - s0) / wall:.1f} Hz under the flood"
    assert (f1 - f0) / wall >= 24, f"the scene at {(f1 - f0) / wall:.1f} Hz under the flood"
