"""`biped-teleop serve` as a process and as a server: ports, signals, share tunnels, many viewers."""

from __future__ import annotations

import asyncio
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import msgspec
import numpy as np
import pytest
import viser
from browser import wait_for
from viser import _messages

from app.live.server import LiveServer, LiveSettings, free_port
from app.live.viewer import PageClient, _camera_message, connect

pytestmark = pytest.mark.serial  # a live server in realtime, a network: the realtime lane (scripts/test.sh)

SERVE = [sys.executable, "-m", "app.cli", "serve", "--no-zenoh"]  # (Zenoh: tests/test_zenoh*.py)


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS")) / 1024


def test_a_port_in_use_is_one_line_and_a_non_zero_exit():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        r = subprocess.run([*SERVE, "--port", str(port)], capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    assert r.stderr.strip().count("\n") == 0 and "in use" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr + r.stdout


def test_sigint_stops_it_cleanly_and_frees_the_port():
    port = free_port()
    proc = subprocess.Popen([*SERVE, "--port", str(port)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        while line and "open http" not in line:
            line = proc.stdout.readline()
        url = line.split("open ", 1)[1].split()[0]
        assert url.startswith(f"http://127.0.0.1:{port}/?token="), line
        assert urllib.request.urlopen(url, timeout=10).status == 200  # the printed URL just works
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0, proc.stderr.read()
    finally:
        proc.kill()
    with socket.socket() as s:  # the port is free again
        s.bind(("127.0.0.1", port))


def test_sigterm_stops_it_too():
    port = free_port()
    proc = subprocess.Popen([*SERVE, "--port", str(port)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        while "open http" not in (line := proc.stdout.readline()) and line:
            pass
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=30) == 0
    finally:
        proc.kill()


def test_another_host_is_a_printed_warning():
    port = free_port()
    proc = subprocess.Popen(
        [*SERVE, "--host", "0.0.0.0", "--port", str(port)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        while "open http" not in (line := proc.stdout.readline()) and line:
            pass
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=30)
        assert "warning: serving on 0.0.0.0" in err
    finally:
        proc.kill()


def test_token_options_that_cannot_work_are_one_line_before_any_port_opens(capsys):
    from app.cli import main

    for args, says in (
        (["--no-token", "--host", "0.0.0.0"], "--no-token is for a server on this machine only"),
        (["--token", "short"], "a token is 16 to 128 characters"),
        (["--token", "x" * 20, "--no-token"], "contradict"),
        (["--allow-origin", "robot.lab.example"], "write an origin as SCHEME://HOST[:PORT]"),
    ):
        assert main(["serve", "--no-zenoh", "--port", str(free_port()), *args]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and says in err, (args, err)


def test_zenoh_beyond_loopback_needs_authentication_or_the_risk_accepted():
    port = free_port()
    listen = ["--zenoh-listen", f"tcp/0.0.0.0:{port}"]
    serve = [sys.executable, "-m", "app.cli", "serve", "--port", str(free_port())]
    r = subprocess.run([*serve, *listen], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "with no authentication" in r.stderr and "--zenoh-insecure" in r.stderr and "open http" not in r.stdout
    proc = subprocess.Popen([*serve, *listen, "--zenoh-insecure"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)  # fmt: skip
    try:
        while "open http" not in (line := proc.stdout.readline()) and line:
            pass
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
        assert f"warning: Zenoh listens on tcp/0.0.0.0:{port} without authentication (--zenoh-insecure)" in err
    finally:
        proc.kill()


@pytest.fixture
def live():
    server = LiveServer(LiveSettings(), port=free_port()).start()
    yield server
    server.stop()


def test_a_page_cannot_open_a_public_share_tunnel(live):
    async def ask() -> None:
        async with connect(live.ws_url) as ws:
            await ws.send(_camera_message())
            await ws.send(msgspec.msgpack.encode(_messages.ShareUrlRequest().as_serializable_dict()))
            await asyncio.sleep(0)

    asyncio.run(ask())
    wait_for(lambda: live.gate.refusals.by_reason().get("not offered") == 1, 10, "the share request to be refused")
    assert live.server._share_tunnel is None


def test_100_viewers_come_and_go_without_costing_realtime_or_memory(live):
    """Non-rendering viewers in another process connect, receive the scene and leave."""
    url = live.ws_url
    code = (
        "import asyncio; from app.live.viewer import cycles; "
        f"print(min(s.bytes for s in asyncio.run(cycles({url!r}, {{n}}))))"
    )
    subprocess.run([sys.executable, "-c", code.format(n=10)], check=True, timeout=120)  # warm-up
    wait_for(lambda: not live.server.get_clients(), 10, "the warm-up viewers to leave")
    rss0, t0, w0 = _rss_mb(), live.app.loop.snapshot.t, time.monotonic()
    out = subprocess.run([sys.executable, "-c", code.format(n=100)], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout) > 100_000  # each viewer received the scene (the robot's meshes)
    t1, w1 = live.app.loop.snapshot.t, time.monotonic()
    wait_for(lambda: not live.server.get_clients() and not live.ui.lock.panels, 10, "every viewer to be released")
    assert live.ui.lock.operator is None
    assert (t1 - t0) / (w1 - w0) > 0.95, f"realtime factor {(t1 - t0) / (w1 - w0):.3f} while viewers came and went"
    assert _rss_mb() - rss0 < 30, f"memory grew {_rss_mb() - rss0:.0f} MB over 100 viewers"


async def _receive_all(ws) -> None:
    async for _ in ws:  # a viewer reads what the server sends, or the server's queue fills
        pass


def test_each_browsers_camera_follows_the_robot_as_it_walks(live):
    """ "Camera follows": each camera keeps its offset to the midpoint of the soles, in moves of
    5 cm, in double support."""

    def midpoint() -> np.ndarray:
        feet = live.app.loop.snapshot.feet
        return np.array([*(0.5 * (feet["l"][:2] + feet["r"][:2])), 0.0])

    async def visit() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        async with connect(live.ws_url) as ws:
            await ws.send(_camera_message())
            drain = asyncio.create_task(_receive_all(ws))
            while not (clients := live.server.get_clients()):
                await asyncio.sleep(0.02)
            client, mid0 = next(iter(clients.values())), midpoint()
            start = np.array(client.camera.position)
            live.app.start_replay("walk_forward_6")
            deadline = time.monotonic() + 60
            while not (live.app.loop.snapshot.mode == "D" and midpoint()[0] > 0.25) and time.monotonic() < deadline:
                await asyncio.sleep(0.05)
            deadline = time.monotonic() + 5  # the next scene updates move the camera after the robot
            while np.linalg.norm(np.array(client.camera.position) - start - (midpoint() - mid0)) > 0.05:
                if time.monotonic() > deadline:
                    break
                await asyncio.sleep(0.05)
            moved, walked = np.array(client.camera.position) - start, midpoint() - mid0
            drain.cancel()
            return moved, walked, mid0

    moved, walked, mid0 = asyncio.run(visit())
    assert walked[0] > 0.25, f"the robot did not walk: {walked}"
    assert np.abs(mid0).max() < 0.02  # the replay starts where the live robot stood
    assert np.linalg.norm(moved - walked) < 0.06, f"the camera moved {moved}, the robot {walked}"


def test_a_browser_seen_off_before_its_connect_callback_gets_no_panel_nor_control(live):
    """viser runs the connect and disconnect callbacks of one browser on its thread pool, so
    under load the disconnect may be handled first (the 100 viewers above found it). Played
    here in that order: a browser comes and goes, then its connect callback runs."""

    async def visit() -> viser.ClientHandle:
        async with connect(live.ws_url) as ws:
            await ws.send(_camera_message())
            deadline = time.monotonic() + 10
            while not (clients := live.server.get_clients()) and time.monotonic() < deadline:
                await asyncio.sleep(0.02)
            assert clients, "the viewer was never counted as connected"
            return next(iter(clients.values()))

    client = asyncio.run(visit())
    wait_for(lambda: not live.server.get_clients() and not live.ui.lock.panels, 10, "the viewer to be released")
    live.ui.lock._on_connect(client)  # its connect callback, late
    assert not live.ui.lock.panels and live.ui.lock.operator is None


def test_the_dockerfile_runs_a_command_this_cli_accepts():
    """The container's CMD parses (a renamed flag would break the image, and no engine runs here)."""
    import json as _json

    from app.cli import build_parser
    from app.live.zenoh_config import check_listen_auth, zenoh_config
    from app.paths import ROOT

    line = next(x for x in (ROOT / "Dockerfile").read_text().splitlines() if x.startswith("CMD "))
    args = build_parser().parse_args(_json.loads(line[4:]))
    assert args.host == "0.0.0.0" and args.zenoh_listen == ["tcp/0.0.0.0:7447"]
    # the container's Zenoh listens on its own network (published on the host's loopback): it starts
    assert check_listen_auth(zenoh_config(args.zenoh_listen), args.zenoh_insecure) == ["tcp/0.0.0.0:7447"]


def test_a_replay_builds_its_terrain_and_the_page_shows_it(live):
    """The shipped stairs track replays on its own terrain and configuration: the page draws
    the stairs and its settings say what runs (not the live session's), without showing them
    restarting the robot; Reset goes back to the live settings."""
    live.app.reset(LiveSettings(body_rotator=False, model_errors=False))  # a live choice the track does not make
    wait_for(lambda: not live.ui.gui.rotator.value and live.app.loop.snapshot.t > 0.2, 30, "the live settings")
    live.app.start_replay("stairs")
    wait_for(lambda: live.app.replay is not None and live.app.loop.snapshot.t > 0.5, 30, "the replay to run")
    assert live.app.loop.session.cfg.sim.terrain == "stairs"
    wait_for(lambda: live.ui.gui.terrain.value == "stairs", 30, "the page to show the replay's settings")
    assert len(live.ui.scene.blocks) == 5
    assert live.ui.gui.rotator.value and live.ui.gui.model_errors.value  # the track's: the defaults
    t = live.app.loop.snapshot.t
    wait_for(lambda: live.app.loop.snapshot.t > t + 0.5, 30, "the replay to go on")
    assert live.app.replay is not None  # showing its terrain did not reset the session
    live.app.reset()
    wait_for(lambda: live.app.replay is None and live.ui.gui.terrain.value == "flat", 30, "the reset")
    assert live.app.loop.session.cfg.sim.terrain == "flat" and not live.ui.scene.blocks
    assert not live.ui.gui.rotator.value and not live.ui.gui.model_errors.value
    assert not live.app.loop.session.cfg.controller.rotator.enabled


def test_plain_light_sends_no_environment_map_nor_shadows(live):
    """`serve --plain-light` (for a browser that draws WebGL in software): the page's scene
    takes away its environment map and has lights that cast no shadow; by default the page
    keeps the environment map viser's client draws and its lights cast shadows."""
    plain = LiveServer(LiveSettings(), port=free_port(), plain_light=True).start()

    async def lighting(server: LiveServer) -> dict[str, dict]:
        page = await PageClient(await connect(server.ws_url)).start()
        try:
            async with asyncio.timeout(30):  # (the page's reader runs on this event loop)
                while not page.scene_sent:
                    await asyncio.sleep(0.05)
            return dict(page.lighting)
        finally:
            await page.close()

    try:
        default, bare = asyncio.run(lighting(live)), asyncio.run(lighting(plain))
    finally:
        plain.stop()
    assert "EnvironmentMapMessage" not in default  # (the client's own map stays)
    assert default["EnableLightsMessage"]["cast_shadow"] is True
    assert bare["EnvironmentMapMessage"]["hdri_data"] is None
    assert bare["EnableLightsMessage"]["cast_shadow"] is False
