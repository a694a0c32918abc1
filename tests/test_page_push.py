"""The page's Push control without a browser (issue 18): through a real `LiveServer` (viser,
the page gate, MuJoCo, the controller), the operator's page pushes the robot's base in its
heading frame, the session applies it between ticks, a recording keeps it in ``/push``; a
watcher's push, another browser's, and a push outside the offered ranges are refused and
counted. (A real Chromium clicking Push: tests/test_browser.py.)"""

from __future__ import annotations

import asyncio
import math

import mujoco
import pytest
from browser import refused, wait_for

from app.live.page_api import PUSH_IMPULSE_NS, PageRefused
from app.live.server import LiveServer, LiveSettings, free_port
from app.live.viewer import PageClient, connect
from app.session.pushes import PUSH_TOPIC, parse_push
from app.tracks.mcap_reader import read_mcap

pytestmark = pytest.mark.serial  # a live server in realtime, a network: the realtime lane (scripts/test.sh)


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    server = LiveServer(LiveSettings(), port=free_port(), record_dir=tmp_path_factory.mktemp("recordings")).start()
    wait_for(lambda: server.app.loop.snapshot.t > 0.2, 60, "the robot to run")
    yield server
    server.stop()


async def page(url: str) -> PageClient:
    return await PageClient(await connect(url.replace("http://", "ws://", 1))).start()


@pytest.mark.parametrize(("direction", "impulse", "duration"), [("left", 15.0, 0.1), ("back", 12.0, 0.15)])
def test_the_operators_push_moves_the_robot_and_is_recorded(live, direction, impulse, duration):
    ticks: list = []  # (session, t, true COM velocity, push force on the base) every tick

    def watch(s, out) -> None:  # (on the loop thread, between ticks)
        mujoco.mj_subtreeVel(s.sim.model, s.sim.data)
        ticks.append((s, s.time, tuple(s.sim.data.subtree_linvel[s.sim.base_body][:2]), s.push_force))

    live.app.loop.observers.append(watch)

    async def push() -> None:
        operator = await page(live.url)
        wait_for(lambda: live.lock.operator is not None, 10, "the page to drive")
        await operator.set_value("Record (restarts the robot)", True)
        wait_for(lambda: live.app.recording.status()["recording"], 30, "the recording to start")
        wait_for(lambda: live.app.loop.session.time > 0.3, 30, "the restarted robot to stand")
        await operator.set_value("Push direction", direction)
        await operator.set_value("Impulse [N s]", impulse)
        await operator.set_value("Duration [s]", duration)
        wait_for(lambda: live.ui.push_panel.h.duration.value == duration, 10, "the page's choices")
        await operator.set_value("Push the robot", True)
        wait_for(lambda: live.app.loop.session.pushes, 10, "the session to apply the push")
        t0 = live.app.loop.session.pushes[0].t
        wait_for(lambda: live.app.loop.session.time > t0 + duration + 0.3, 30, "the push to act")
        await operator.close()

    asyncio.run(push())
    session = live.app.loop.session
    path = live.app.recording.stop(wait=True)
    live.app.loop.observers.pop()
    com = [(t, c, f) for s, t, c, f in ticks if s is session]  # the recorded session's ticks: (t, COM velocity, force)
    (applied,) = session.pushes
    h = live.ui.page.heading()  # (the soles' mean heading: it barely moved since the push)
    along = {"left": (-math.sin(h), math.cos(h)), "back": (-math.cos(h), -math.sin(h))}[direction]
    size = impulse / duration
    assert applied.duration == duration and applied.force[2] == 0.0
    assert abs(math.hypot(*applied.force) - size) < 1e-9  # horizontal, of the impulse over the duration
    assert applied.force[0] * along[0] + applied.force[1] * along[1] > size * math.cos(0.01)  # the robot's way
    # the loop applied it from a tick, for its duration; the COM went its way
    acting = [t for t, _, f in com if f == applied.force]
    dt = session.controller.cfg.dt
    assert acting and abs(acting[0] - dt - applied.t) < 1e-9  # (the observer sees each tick's end)
    assert len(acting) == round(duration / dt)
    v0 = next(v for t, v, _ in com if t >= applied.t)  # the COM velocity as the push starts [m/s]
    v1 = next(v for t, v, _ in com if t >= applied.t + duration)  # ... and as it ends
    dv = (v1[0] - v0[0]) * along[0] + (v1[1] - v0[1]) * along[1]
    mass = float(session.sim.model.body_subtreemass[session.sim.base_body])
    # the impulse, less what the feet hold back, which depends on the sway when the click lands
    # (measured: 58 % of 15 N s left in 0.1 s; 14-23 % of 12 N s back in 0.15 s): clearly its way
    assert 0.05 * impulse / mass < dv < impulse / mass, dv
    assert not session.metrics.fell
    (recorded,) = read_mcap(path, {PUSH_TOPIC}).messages[PUSH_TOPIC]
    assert parse_push(recorded[1]).force == applied.force


def test_a_watchers_push_and_pushes_outside_the_ranges_are_refused_and_counted(live):
    live.app.reset()
    wait_for(lambda: live.app.loop.session.time > 0.2 and not live.app.loop.session.pushes, 30, "a fresh robot")
    before = {r: refused(live, r) for r in ("watch-only", "not the operator", "out of range", "not offered")}

    async def attempts() -> None:
        operator = await page(live.url)
        wait_for(lambda: live.lock.operator is not None, 10, "the first page to drive")
        other = await page(live.url)  # with the token, but another browser drives
        watcher = await page(live.watch_url)
        wait_for(lambda: len(live.lock.panels) == 3, 10, "the three pages")
        await watcher.set_value("Push the robot", True)
        await other.set_value("Push the robot", True)
        await operator.set_value("Impulse [N s]", PUSH_IMPULSE_NS[1] + 1.0)  # beyond the slider: the gate
        await operator.set_value("Push direction", "up")
        wait_for(lambda: refused(live, "watch-only") > before["watch-only"], 10, "the watcher's push refused")
        wait_for(lambda: refused(live, "not the operator") > before["not the operator"], 10, "the other's push")
        wait_for(lambda: refused(live, "not offered") > before["not offered"], 10, "the direction refused")
        for p in (operator, other, watcher):
            await p.close()

    asyncio.run(attempts())
    api = live.ui.page
    for args in (("sideways", 10.0, 0.1), ("forward", 500.0, 0.1), ("forward", 10.0, 0.0), ("left", math.nan, 0.1)):
        with pytest.raises(PageRefused):  # the app refuses too, whoever asks
            api.push(*args)
    assert refused(live, "watch-only") - before["watch-only"] == 1
    assert refused(live, "not the operator") - before["not the operator"] == 1
    assert refused(live, "out of range") - before["out of range"] == 1 + 3
    assert refused(live, "not offered") - before["not offered"] == 1 + 1
    wait_for(lambda: live.app.loop.session.time > 0.5, 10, "a few ticks more")
    assert live.app.loop.session.pushes == [] and live.app.loop.snapshot.push_force == (0.0, 0.0, 0.0)
    assert live.ui.push_panel.h.impulse.value <= PUSH_IMPULSE_NS[1]
