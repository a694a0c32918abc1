"""The browser app end to end: a real `LiveServer` (viser, MuJoCo, the controller) on a free
port, driven by Debian's Chromium through Playwright, with the mouse as a person would."""

from __future__ import annotations

import math

import numpy as np
import pytest
from browser import (
    canvas_rgb,
    drag,
    new_page,
    replay_verify,
    robot_fraction,
    set_camera,
    wait_for,
)

from app.live.gizmos import TURN_SCALE, yaw_of_wxyz
from app.live.server import LiveServer, LiveSettings, free_port

pytestmark = [pytest.mark.serial, pytest.mark.browser]  # a real Chromium (scripts/test.sh: the realtime lane)

RING_RADIUS = 0.65 * TURN_SCALE  # drei draws a rotation ring at 0.65 of the control's scale [m]


def serve(settings: LiveSettings | None = None, **kwargs) -> LiveServer:
    """A live server whose page has plain light (software WebGL draws it in about 1.5 s, not 15)
    and gets the scene 10 times a second, not 30 (each update costs a software-WebGL page
    40 ms of CPU: at 30 Hz the page takes more than one of this machine's two cores). The
    mouse, the buttons and the scene's handles are the same; the page as it is by default is
    test_the_page_shows_the_robot_and_the_controls's."""
    return LiveServer(settings or LiveSettings(), port=free_port(), plain_light=True, frame_hz=10.0, **kwargs).start()


@pytest.fixture
def live():
    server = serve()
    yield server
    server.stop()


def shift(p, dx: float, dy: float, dz: float) -> np.ndarray:
    return np.asarray(p, dtype=float) + np.array([dx, dy, dz])


def open_page(chromium, live: LiveServer, known: set[int] | None = None):
    """A new page on the app, and the server's handle of that browser."""
    known = set(live.server.get_clients()) if known is None else known
    page = new_page(chromium)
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


class Mouse:
    """Moves one foot's gizmo with the mouse, by its arrows, seen from that foot's own side
    (the other gizmo is then behind it); the camera is aimed at the gizmo before each drag."""

    def __init__(self, page, client, live: LiveServer, side: str) -> None:
        self.page, self.client, self.live, self.side = page, client, live, side
        self.gizmo = live.ui.gizmos.feet[side].move
        self.eye = (0.0, 1.3 if side == "l" else -1.3, 0.35)  # from the foot's own side: the other gizmo is behind
        live.ui.gui.follow.value = False  # the camera stays where the test aims it

    def drag(self, grab, move, until, what: str) -> None:
        """Drag from ``grab`` (offset from the gizmo) by ``move``; wait for the server to see it end.
        A drag that fell short (on a loaded machine the page may miss the press, or see the handle
        late at its new place) is made again towards the same goal, at most twice, as a person
        would."""
        goal = np.asarray(self.gizmo.position) + np.asarray(move)
        for attempt in range(3):
            p = np.asarray(self.gizmo.position)
            set_camera(self.client, shift(p, *self.eye), shift(p, 0, 0, 0.2), page=self.page)
            drag(self.page, self.client, shift(p, *grab), shift(goal, *grab))
            try:
                wait_for(
                    lambda: until(np.asarray(self.gizmo.position)) and not self.live.ui.gizmos.dragging[self.side],
                    10 if attempt < 2 else 30,
                    lambda p=p: (
                        f"{what} (gizmo at {np.round(self.gizmo.position, 3)} from {np.round(p, 3)}, dragging "
                        f"{self.live.ui.gizmos.dragging[self.side]}, mode {self.live.app.loop.snapshot.mode})"
                    ),
                )
                return
            except AssertionError:
                if attempt == 2 or self.live.ui.gizmos.dragging[self.side]:
                    raise

    def lift(self) -> None:
        z = self.live.app.loop.snapshot.feet[self.side][2]
        self.drag((0, 0, 0.15), (0, 0, 0.2), lambda q: q[2] > z + 0.1, "the handle to rise")
        single = "SL" if self.side == "r" else "SR"
        self.until_mode(single, "the lift")

    def carry(self, forward: float) -> None:
        x = np.asarray(self.gizmo.position)[0]
        self.drag((0.15, 0, 0), (forward, 0, 0), lambda q: q[0] > x + 0.7 * forward, "the carry")

    def turn(self, degrees: float) -> None:
        """Turn the foot by its ring (seen from above, a quarter arc from the foot's heading
        to 90 degrees left of it) by ``degrees`` to the left (negative: to the right)."""
        p, ring = np.asarray(self.gizmo.position), self.live.ui.gizmos.feet[self.side].turn
        heading = yaw_of_wxyz(ring.wxyz)
        set_camera(self.client, shift(p, 0.35, -0.45 if self.side == "r" else 0.45, 1.1), p, page=self.page)
        a0, a1 = heading + math.radians(45.0), heading + math.radians(45.0 + degrees)
        on_ring = lambda a: shift(p, RING_RADIUS * math.cos(a), RING_RADIUS * math.sin(a), 0)  # noqa: E731
        drag(self.page, self.client, on_ring(a0), on_ring(a1))
        goal = heading + math.radians(degrees)
        wait_for(
            lambda: (
                abs(yaw_of_wxyz(ring.wxyz) - goal) < math.radians(3) and not self.live.ui.gizmos.dragging[self.side]
            ),
            30,
            lambda: f"the ring to turn to {math.degrees(goal):.0f} deg (at {math.degrees(yaw_of_wxyz(ring.wxyz)):.1f})",
        )

    def lower(self) -> None:
        landed = lambda q: q[2] < -0.02 or self.live.app.loop.snapshot.mode == "D"  # noqa: E731 (it snaps back on landing)
        self.drag((0, 0, 0.15), (0, 0, -0.35), landed, "the handle to go below the ground")
        self.until_mode("D", "the landing")

    def until_mode(self, mode: str, what: str) -> None:
        """Wait for ``mode``; a fall ends the wait at once, with its reason."""
        snap = wait_for(lambda: s if (s := self.live.app.loop.snapshot).mode == mode or s.fell else None, 60, what)
        assert not snap.fell, f"fell before {what} ({mode}): {snap.fall_reason}"


def mouse_step(page, client, live: LiveServer, side: str, forward: float) -> None:
    """Raise a gizmo by its vertical arrow, carry it forward by its x arrow, lower it: one step."""
    mouse = Mouse(page, client, live, side)
    mouse.lift()
    mouse.carry(forward)
    mouse.lower()


def test_the_page_shows_the_robot_and_the_controls(chromium):
    live = LiveServer(LiveSettings(), port=free_port()).start()  # as `serve` draws it: an environment map, shadows
    try:
        _shows_the_robot_and_the_controls(chromium, live)
    finally:
        live.stop()


def _shows_the_robot_and_the_controls(chromium, live):
    page, client = open_page(chromium, live)
    set_camera(client, (1.25, -1.45, 1.05), (0.0, 0.0, 0.45), page=page)
    for label in ("Pause", "Reset", "Release control"):
        page.get_by_role("button", name=label).wait_for(timeout=30_000)
    assert page.get_by_text("D: both feet on the ground.").count() == 1
    share = robot_fraction(canvas_rgb(page))
    assert share > 0.03, f"only {share:.1%} of the view's centre looks like the robot"
    page.close()


def test_a_whole_turning_step_with_the_mouse_recorded_then_reset(chromium, tmp_path):
    """Record, one step with the mouse, Stop, the list shows the file, Replay, Reset: the page's
    buttons all the way, and the file replays exactly."""
    live = serve(record_dir=tmp_path)
    try:
        _whole_step(chromium, live)
    finally:
        live.stop()
    # The recorded session replays exactly, headless.
    summary = replay_verify(tmp_path)
    assert summary["verified"] and summary["steps"] == 1, summary
    assert abs(summary["landing_yaw_error_rad"][0]) < math.radians(5), summary  # the heading was recorded


def _whole_step(chromium, live):
    page, client = open_page(chromium, live)
    page.get_by_role("button", name="Record (restarts the robot)").click(timeout=30_000)
    wait_for(lambda: live.app.recording.recorder is not None, 30, "the recording to start")
    modes = modes_of(live)
    start = {s: live.app.loop.snapshot.feet[s].copy() for s in ("l", "r")}
    mouse = Mouse(page, client, live, "r")
    mouse.lift()
    mouse.carry(0.2)
    mouse.turn(-20.0)  # the toe 20 degrees out, to the right
    footprint = live.ui.gizmos.feet["r"].footprint  # where the sole will land, as the page draws it
    wait_for(
        lambda: footprint.visible and abs(math.degrees(yaw_of_wxyz(footprint.wxyz)) + 20.0) < 3.0,
        10,
        "the landing footprint turned with the ring",
    )
    mouse.lower()
    snap = live.app.loop.snapshot
    assert modes[:4] == ["D", "TL", "SL", "D"], modes
    assert snap.steps == 1 and not snap.fell
    assert 0.1 < snap.feet["r"][0] - start["r"][0] < 0.3, snap.feet["r"]
    assert abs(math.degrees(snap.feet_yaw["r"]) + 20.0) < 5.0, snap.feet_yaw
    assert np.linalg.norm(snap.feet["l"][:2] - start["l"][:2]) < 0.02  # the support foot stayed
    # The gizmo snaps back onto the landed sole.
    gizmo = live.ui.gizmos.feet["r"].move
    wait_for(lambda: np.abs(np.asarray(gizmo.position) - snap.feet["r"]).max() < 0.01, 10, "the gizmo on the sole")

    page.get_by_role("button", name="Stop recording").click(timeout=30_000)
    (saved,) = live.app.recording.files
    page.get_by_text(f"Saved {saved.name}.").wait_for(timeout=30_000)
    wait_for(lambda: live.ui.record_panel.h.files.value == saved.name, 10, "the list to show the saved file")
    page.get_by_role("button", name="Replay from the start").click(timeout=30_000)
    page.get_by_text(f"Replaying {saved.stem}").wait_for(timeout=30_000)
    assert live.app.replay is not None and live.app.replay["path"] == str(saved)
    page.get_by_role("button", name="Reset").click(timeout=30_000)
    wait_for(lambda: live.app.loop.snapshot.steps == 0 and live.app.loop.snapshot.t < 1.0, 30, "the reset")
    wait_for(lambda: live.app.loop.snapshot.t > 0.5, 30, "the new session to run")
    for s in ("l", "r"):
        assert np.linalg.norm(live.app.loop.snapshot.feet[s] - start[s]) < 0.01
    page.close()


def test_a_fall_shows_the_banner_and_reset_brings_the_robot_back(chromium):
    live = serve(LiveSettings(config="paper"))  # the paper's rotator throws it
    try:
        page, client = open_page(chromium, live)
        set_camera(client, (0.0, -1.46, 0.35), (0.0, -0.16, 0.2), page=page)
        p = np.asarray(live.ui.gizmos.feet["r"].move.position)
        drag(page, client, shift(p, 0, 0, 0.15), shift(p, 0, 0, 0.35))
        wait_for(lambda: live.app.loop.snapshot.mode == "SL", 60, "the right foot to lift")
        wait_for(lambda: live.app.loop.snapshot.fell, 60, "the paper's configuration to fall")
        page.get_by_text("The robot fell").wait_for(timeout=30_000)
        target = live.app.loop.snapshot.targets["r"].copy()
        p = np.asarray(live.ui.gizmos.feet["r"].move.position)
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
    p = np.asarray(live.ui.gizmos.feet["r"].move.position)
    drag(second, c2, shift(p, 0, 0, 0.15), shift(p, 0, 0, 0.35))
    wait_for(lambda: live.app.rejects.by_reason().get("not the operator", 0) > 0, 30, "the refusal to be counted")
    assert live.app.loop.snapshot.mode == "D"
    target = live.app.loop.snapshot.targets["r"]
    assert target is None or target[2] < 0.02
    # The watcher clicks a setting while a replay runs on its own terrain: the click is put
    # back, and neither the watcher's choice nor the live settings end the replay.
    live.app.start_replay("stairs")
    wait_for(lambda: live.app.replay is not None and live.ui.gui.terrain.value == "stairs", 30, "the replay")
    second.get_by_label("Body rotator").click(timeout=30_000)
    second.get_by_text("Another browser drives: take control first.").wait_for(timeout=30_000)
    assert live.app.replay is not None and live.app.loop.session.cfg.controller.rotator.enabled
    assert live.ui.gui.rotator.value and live.ui.gui.terrain.value == "stairs"
    # The operator leaves: the watcher drives.
    first.close()
    second.get_by_text("You are driving.").wait_for(timeout=30_000)
    assert live.ui.lock.operator == c2.client_id
    second.close()


def test_take_over_a_replay_and_step_on_from_there(chromium, live):
    """A replay of the shipped 6-step walk, paused and taken over mid-way: the same session goes
    on from the replayed state without a jump, and the mouse then drives it: the trailing foot
    lifted high and carried forward (that once threw the robot: tests/test_operator_cases.py)."""
    live.app.start_replay("walk_forward_6")
    ticks: list[tuple[float, bool, np.ndarray]] = []  # (t, replaying, both soles) every tick

    def watch(s, out) -> None:
        ticks.append((s.time, live.app.replay is not None, np.r_[s.sim.sole_position("l"), s.sim.sole_position("r")]))
        if live.app.replay is not None and out.event in ("e_SDL", "e_SDR") and s.metrics.steps >= 2:
            live.app.loop.paused = True  # the test pauses on the loop thread right at a landing

    live.app.loop.observers.append(watch)
    page, client = open_page(chromium, live)
    page.get_by_text("Replaying").wait_for(timeout=30_000)
    page.get_by_text("right foot: replay of walk_forward_6").wait_for(timeout=30_000)  # "Pointer sources"
    wait_for(lambda: live.app.loop.snapshot.paused, 120, "2 replayed steps and the pause")
    before = live.app.loop.snapshot
    page.get_by_role("button", name="Take over: drive from here").click(timeout=30_000)
    wait_for(lambda: live.app.replay is None, 30, "the take-over")
    page.get_by_text("right foot: browser").wait_for(timeout=30_000)
    page.get_by_role("button", name="Record from the replay's start").wait_for(timeout=30_000)  # no restart
    page.get_by_role("button", name="Resume").click(timeout=30_000)
    wait_for(lambda: live.app.loop.snapshot.t > before.t + 0.1, 30, "the live session to run on")
    after = live.app.loop.snapshot
    assert after.steps >= before.steps  # the same session goes on (a landing under way completes)
    i = 1 + max(k for k, (_, replaying, _) in enumerate(ticks) if replaying)  # the first live tick
    (t0, _, p0), (t1, _, p1) = ticks[i - 1], ticks[i]
    assert t1 - t0 == pytest.approx(0.005)  # no reset: simulation time runs on
    assert np.abs(p1 - p0).max() < 0.006  # no jump: the soles move at most a tick's travel
    assert after.mode == "D"
    side = "r" if after.feet["r"][0] <= after.feet["l"][0] else "l"  # the trailing foot
    start = after.feet[side].copy()
    mouse = Mouse(page, client, live, side)  # the browser drives: the trailing foot a step forward
    mouse.lift()
    mouse.carry(0.2)
    mouse.lower()
    snap = live.app.loop.snapshot
    assert snap.steps == after.steps + 1 and not snap.fell
    assert 0.1 < snap.feet[side][0] - start[0] < 0.3, (snap.feet[side], start)
    page.close()


@pytest.mark.xfail(
    reason="issue 17, open: the G1 holding its foot 0.2 m up (the page's lift, 29 % of its leg) falls in single "
    "support at times (torso tilt): 1 of 3 browser runs before the carry, seed 2 of 0-4 headless after a 0.1 m "
    "carry; it stands after the landing since Deviations.com_velocity_follow_slower_double",
    strict=False,
)
def test_the_mouse_makes_a_whole_step_on_a_g1(chromium):
    """`serve --robot g1`: the gizmos on the G1's soles, a foot raised with the mouse and
    carried forward, the footprint of the G1's own sole where it would land, the foot lowered:
    it lands there and the G1 stands on (3 s)."""
    live = serve(LiveSettings(robot="g1"))
    try:
        page, client = open_page(chromium, live)
        modes = modes_of(live)
        start = {s: live.app.loop.snapshot.feet[s].copy() for s in ("l", "r")}
        for s in ("l", "r"):  # the handles sit on the G1's soles, 0.17 m apart
            assert np.abs(np.asarray(live.ui.gizmos.feet[s].move.position) - start[s]).max() < 0.01
        mouse = Mouse(page, client, live, "r")
        mouse.eye = (-0.6, -1.2, 0.5)  # from behind and above: the G1's feet are too close for the side view
        mouse.lift()
        mouse.carry(0.1)
        footprint = live.ui.gizmos.feet["r"].footprint
        fell = lambda: live.app.loop.snapshot.fell  # noqa: E731 (a fall ends the waits: no timeout to sit out)
        wait_for(
            lambda: (footprint.visible and footprint.position[0] > start["r"][0] + 0.05) or fell(),
            30,
            lambda: (
                f"the footprint ahead (visible {footprint.visible} at {np.round(footprint.position, 3)}, gizmo at "
                f"{np.round(live.ui.gizmos.feet['r'].move.position, 3)}, {live.app.loop.snapshot.mode}, "
                f"target {live.app.loop.snapshot.targets['r']}, fell {live.app.loop.snapshot.fall_reason})"
            ),
        )
        assert not fell(), live.app.loop.snapshot.fall_reason
        sole = live.app.loop.session.description.robot.leg("r").sole
        assert footprint.dimensions[:2] == pytest.approx((sole.length, sole.width))  # the G1's 0.17 x 0.058 m
        snap = live.app.loop.snapshot
        assert modes[:3] == ["D", "TL", "SL"] and snap.mode == "SL" and not snap.fell, (modes, snap.fall_reason)
        assert snap.feet["r"][2] > start["r"][2] + 0.03 and snap.feet["r"][0] > start["r"][0] + 0.03, snap.feet["r"]
        landing = np.array(footprint.position[:2])
        mouse.lower()
        landed = live.app.loop.snapshot
        wait_for(lambda: live.app.loop.snapshot.t > landed.t + 3.0 or live.app.loop.snapshot.fell, 60, "3 s standing")
        snap = live.app.loop.snapshot
        assert snap.steps == 1 and not snap.fell, (snap.steps, snap.fall_reason)
        assert np.linalg.norm(snap.feet["r"][:2] - landing) < 0.03, (snap.feet["r"], landing)  # where it showed
        page.close()
    finally:
        live.stop()


def test_push_from_the_page_and_the_catching_footprint_shows(chromium, live):
    """A click on Push (40 N s forward, over the robot's double-support limit): the session
    applies it at its next tick, the capture point leaves the feet and the page shows the
    catching footprint and says so in the mode line (paused as the push ends, so that the
    page shows it before the robot, which nobody steps with, falls)."""
    page, _client = open_page(chromium, live)
    page.get_by_text("You are driving.").wait_for(timeout=30_000)
    panel, loop = live.ui.push_panel, live.app.loop

    def pause_when_over(s, out) -> None:  # (the loop thread, between ticks)
        if s.pushes and s.time >= s.pushes[0].t + s.pushes[0].duration:
            loop.paused = True

    loop.observers.append(pause_when_over)
    panel.h.impulse.value = 40.0  # (the page's slider shows it; a mouse on a slider is not what is tested)
    page.get_by_role("button", name="Push the robot").click(timeout=30_000)
    wait_for(lambda: loop.snapshot.paused, 30, "the session to apply the push")
    (push,) = loop.session.pushes
    assert push.force[0] > 399.0 and push.duration == 0.1  # forward: 40 N s over the panel's 0.1 s
    step = loop.snapshot.capture.step
    assert step is not None and step.position[0] > max(f[0] for f in loop.snapshot.feet.values())  # ahead
    wait_for(lambda: panel.scene.catch.visible, 30, "the catching footprint")
    np.testing.assert_allclose(np.asarray(panel.scene.catch.position)[:2], step.position)
    page.get_by_text("Pushed: the capture point is").wait_for(timeout=30_000)
    page.close()
