"""The one reach into viser (app/live/viser_hook.py) is in place, and fails loudly when a viser
upgrade moves what it hooks: the server then refuses to start rather than run unguarded."""

from __future__ import annotations

import asyncio
import urllib.error
import urllib.request

import pytest
import viser
from browser import wait_for

from app.live.access import Access, Tokens
from app.live.page_gate import PageGate
from app.live.server import LiveServer, LiveSettings, free_port
from app.live.viewer import PageClient, connect
from app.live.viser_hook import HookError, ViserGuard, quiet_viser_server


def test_viser_is_the_version_the_hook_was_checked_against():
    """viser 1.1 serves its page through websockets' process_request and reads each message with
    recv(); a new minor version must be read (app/live/viser_hook.py) before the pin moves."""
    assert viser.__version__.startswith("1.1."), (
        f"viser {viser.__version__}: check app/live/viser_hook.py against it, then update this test"
    )


def test_the_hook_sees_every_request_and_every_message():
    live = LiveServer(LiveSettings(), port=free_port()).start()
    try:
        with pytest.raises(urllib.error.HTTPError) as exc:  # process_request: the page needs the token
            urllib.request.urlopen(f"http://127.0.0.1:{live.port}/", timeout=10)
        assert exc.value.code == 403 and exc.value.headers["X-Frame-Options"] == "DENY"
        with urllib.request.urlopen(live.url, timeout=10) as r:  # viser's page behind it, with our headers
            assert r.status == 200 and b"<html" in r.read(200).lower()
            assert "SameSite=Strict" in r.headers["Set-Cookie"] and r.headers["Referrer-Policy"] == "no-referrer"

        async def send_unoffered() -> None:
            page = await PageClient(await connect(live.ws_url)).start()
            wait_for(lambda: live.server.get_clients(), 10, "the page to connect")
            await page.send({"type": "RunJavascriptMessage", "source": "alert(1)"})  # recv(): dropped
            wait_for(lambda: live.gate.refusals.by_reason().get("not offered"), 10, "the message to be refused")
            (cid,) = live.server.get_clients()
            assert live.guard.may_drive(cid) and live.guard.connection(cid).received == 2  # camera, the message
            await page.close()

        asyncio.run(send_unoffered())
    finally:
        live.stop()


@pytest.mark.parametrize("moved", ["_gui_input_handle_from_uuid", "_handle_from_transform_controls_name"])
def test_a_viser_that_moved_an_internal_fails_at_start(moved):
    server = quiet_viser_server("127.0.0.1", free_port())
    try:
        owner = server.gui if moved.startswith("_gui") else server.scene
        delattr(owner, moved)  # as if an upgrade renamed it
        with pytest.raises(HookError, match=rf"has no \w+\.{moved}: the page's access checks cannot be installed"):
            ViserGuard(server, PageGate(Access("127.0.0.1", server.get_port(), Tokens.random())))
    finally:
        server.stop()
