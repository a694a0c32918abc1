"""The browser app end to end: a real `LiveServer` (viser, MuJoCo, the controller) on a free
port, driven by Debian's Chromium through Playwright, with the mouse as a person would."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from browser import CHROMIUM_ARGS, VIEWPORT, canvas_rgb, chromium_path, drag, robot_fraction, set_camera, wait_for

from app.live.server import LiveServer, LiveSettings, free_port

playwright = pytest.importorskip("playwright.sync_api")


@pytest.fixture(scope="module")
def chromium():
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def live():
    server = LiveServer(LiveSettings(), port=free_port()).start()
    yield server
    server.stop()


def shift(p, dx: float, dy: float, dz: float) -> np.ndarray:
    return np.asarray(p, dtype=float) + np.array([dx, dy, dz])


def open_page(chromium, live: LiveServer, known: set[int] | None = None):
    """A new page on the app, and the server's handle of that browser."""
    known = set(live.server.get_clients()) if known is None else known
    page = chromium.new_page(viewport=VIEWPORT)
    page.goto(live.url)
    client = wait_for(
        lambda: next((c for cid, c in live.server.get_clients().items() if cid not in known), None),
        60,
        "the page to connect",
    )
    return page, client


def modes_of(live: LiveServer) -> list[str]:
    seen: list[str] = []
    live.app.loop.observers.append(lambda s, out: seen[-1:] != [out.mode.value] and seen.append(out.mode.value))
    return seen


def mouse_step(page, client, live: LiveServer, side: str, forward: float) -> None:
    """Raise a gizmo by its vertical arrow, carry it forward by its x arrow, lower it: one step."""
    gizmo = live.ui.scene.gizmo[side]
    single = "SL" if side == "r" else "SR"
    foot = live.app.loop.snapshot.feet[side]
    set_camera(client, (foot[0], foot[1] - 1.3, 0.35), (foot[0], foot[1], 0.2), page=page)

    def drag_by(grab, move, until, what: str):
        """Drag the gizmo from ``grab`` (offset from it) by ``move``; wait for the server to see it end."""
        p = np.asarray(gizmo.position)
        drag(page, client, shift(p, *grab), shift(p, *np.add(grab, move)))
        wait_for(lambda: until(np.asarray(gizmo.position)) and not live.ui.dragging[side], 30, what)

    drag_by((0, 0, 0.15), (0, 0, 0.2), lambda q: q[2] > foot[2] + 0.1, "the handle to rise")
    wait_for(lambda: live.app.loop.snapshot.mode == single, 60, f"the {side} foot to lift ({single})")
    drag_by((0.15, 0, 0), (forward, 0, 0), lambda q: q[0] > foot[0] + 0.7 * forward, "the carry")
    drag_by((0, 0, 0.15), (0, 0, -0.35), lambda q: q[2] < -0.02, "the handle to go below the ground")
    wait_for(lambda: live.app.loop.snapshot.mode == "D", 60, "the foot to land (D)")


def test_the_page_shows_the_robot_and_the_controls(chromium, live):
    page, client = open_page(chromium, live)
    set_camera(client, (1.25, -1.45, 1.05), (0.0, 0.0, 0.45), page=page)
    for label in ("Pause", "Reset", "Release control"):
        page.get_by_role("button", name=label).wait_for(timeout=30_000)
    assert page.get_by_text("D: both feet on the ground.").count() == 1
    share = robot_fraction(canvas_rgb(page))
    assert share > 0.03, f"only {share:.1%} of the view's centre looks like the robot"
    page.close()


def test_a_whole_step_with_the_mouse_recorded_then_reset(chromium, tmp_path):
    live = LiveServer(LiveSettings(), port=free_port(), record_dir=tmp_path)
    live.app.recording.arm()  # as `serve --record DIR`
    live.start()
    try:
        _whole_step(chromium, live)
    finally:
        live.stop()
    # The recorded session replays exactly, headless.
    (recording,) = tmp_path.glob("session-*.mcap")
    r = subprocess.run([sys.executable, "-m", "app.cli", "replay", str(recording), "--verify", "--json"],
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    summary = json.loads(r.stdout.splitlines()[-1])
    assert summary["verified"] and summary["steps"] == 1, summary


def _whole_step(chromium, live):
    modes = modes_of(live)
    page, client = open_page(chromium, live)
    start = {s: live.app.loop.snapshot.feet[s].copy() for s in ("l", "r")}
    mouse_step(page, client, live, "r", forward=0.2)
    snap = live.app.loop.snapshot
    assert modes[:4] == ["D", "TL", "SL", "D"], modes
    assert snap.steps == 1 and not snap.fell
    assert 0.1 < snap.feet["r"][0] - start["r"][0] < 0.3, snap.feet["r"]
    assert np.linalg.norm(snap.feet["l"][:2] - start["l"][:2]) < 0.02  # the support foot stayed
    # The gizmo snaps back onto the landed sole.
    wait_for(lambda: np.abs(np.asarray(live.ui.scene.gizmo["r"].position) - snap.feet["r"]).max() < 0.01, 10, "snap")

    live.app.stop_recording()
    page.get_by_role("button", name="Reset").click(timeout=30_000)
    wait_for(lambda: live.app.loop.snapshot.steps == 0 and live.app.loop.snapshot.t < 1.0, 30, "the reset")
    wait_for(lambda: live.app.loop.snapshot.t > 0.5, 30, "the new session to run")
    for s in ("l", "r"):
        assert np.linalg.norm(live.app.loop.snapshot.feet[s] - start[s]) < 0.01
    page.close()


def test_a_fall_shows_the_banner_and_reset_brings_the_robot_back(chromium):
    live = LiveServer(LiveSettings(config="paper"), port=free_port()).start()  # the paper's rotator throws it
    try:
        page, client = open_page(chromium, live)
        set_camera(client, (0.0, -1.46, 0.35), (0.0, -0.16, 0.2), page=page)
        p = np.asarray(live.ui.scene.gizmo["r"].position)
        drag(page, client, shift(p, 0, 0, 0.15), shift(p, 0, 0, 0.35))
        wait_for(lambda: live.app.loop.snapshot.mode == "SL", 60, "the right foot to lift")
        wait_for(lambda: live.app.loop.snapshot.fell, 60, "the paper's configuration to fall")
        page.get_by_text("The robot fell").wait_for(timeout=30_000)
        target = live.app.loop.snapshot.targets["r"].copy()
        p = np.asarray(live.ui.scene.gizmo["r"].position)
        drag(page, client, shift(p, 0, 0, 0.1), shift(p, 0, 0, -0.1))  # ignored while fallen, and counted
        wait_for(lambda: live.app.rejects.by_reason().get("fallen", 0) > 0, 30, "the ignored drag to be counted")
        np.testing.assert_array_equal(live.app.loop.snapshot.targets["r"], target)
        page.get_by_role("button", name="Reset").click(timeout=30_000)
        wait_for(lambda: not live.app.loop.snapshot.fell and live.app.loop.snapshot.t > 0.5, 30, "the reset")
        page.get_by_text("The robot fell").wait_for(state="hidden", timeout=30_000)
        page.close()
    finally:
        live.stop()


def test_one_operator_at_a_time(chromium, live):
    first, _ = open_page(chromium, live)
    second, c2 = open_page(chromium, live)
    second.get_by_text("Watching:").wait_for(timeout=30_000)
    first.get_by_text("You are driving.").wait_for(timeout=30_000)
    # The watcher drags the right gizmo up: nothing happens, and it is counted.
    set_camera(c2, (0.0, -1.46, 0.35), (0.0, -0.16, 0.2), page=second)
    p = np.asarray(live.ui.scene.gizmo["r"].position)
    drag(second, c2, shift(p, 0, 0, 0.15), shift(p, 0, 0, 0.35))
    wait_for(lambda: live.app.rejects.by_reason().get("not the operator", 0) > 0, 30, "the refusal to be counted")
    assert live.app.loop.snapshot.mode == "D"
    target = live.app.loop.snapshot.targets["r"]
    assert target is None or target[2] < 0.02
    # The operator leaves: the watcher drives.
    first.close()
    second.get_by_text("You are driving.").wait_for(timeout=30_000)
    assert live.ui.operator == c2.client_id
    second.close()


def test_take_over_a_replay_and_step_on_from_there(chromium, live):
    """A replay of the shipped 6-step walk, taken over mid-way: the robot goes on from the
    replayed state (no jump), and the mouse then drives it."""
    live.app.start_replay("walk_forward_6")
    page, client = open_page(chromium, live)
    page.get_by_text("Replaying").wait_for(timeout=30_000)
    wait_for(
        lambda: live.app.loop.snapshot.steps >= 2 and live.app.loop.snapshot.mode == "D", 120, "two replayed steps"
    )
    before = live.app.loop.snapshot
    page.get_by_role("button", name="Take over: drive from here").click(timeout=30_000)
    wait_for(lambda: live.app.replay is None, 30, "the take-over")
    after = live.app.loop.snapshot
    assert after.t >= before.t and after.steps >= before.steps  # the same session goes on
    for s in ("l", "r"):
        assert np.linalg.norm(after.feet[s] - before.feet[s]) < 0.02, (s, before.feet[s], after.feet[s])
    x0 = after.feet["r"][0] if after.feet["r"][0] <= after.feet["l"][0] else after.feet["l"][0]
    side = "r" if after.feet["r"][0] <= after.feet["l"][0] else "l"  # the trailing foot steps
    mouse_step(page, client, live, side, forward=0.25)
    snap = live.app.loop.snapshot
    assert snap.steps == after.steps + 1 and not snap.fell
    assert snap.feet[side][0] > x0 + 0.1
    page.close()
