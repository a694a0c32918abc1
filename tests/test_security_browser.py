"""The page's access in a real Chromium (Debian's, through Playwright): the printed URL works and
a page without it is told where to go, the watch-only link never drives, and a page of another
origin (served from 127.0.0.2) cannot connect nor drive. One browser and one server for the
module; each test opens its own browser context (its own cookies) and closes it."""

from __future__ import annotations

import http.server
import re
import threading

import msgspec
import pytest
import viser
from browser import new_context, refused, wait_for

from app.live.server import LiveServer, LiveSettings, free_port

pytestmark = [pytest.mark.serial, pytest.mark.browser]  # a real Chromium (scripts/test.sh: the realtime lane)


@pytest.fixture(scope="module")
def live():
    server = LiveServer(
        LiveSettings(), port=free_port(), plain_light=True, frame_hz=10.0
    ).start()  # (see test_browser.serve)
    yield server
    server.stop()


SMALL = {"width": 900, "height": 600}  # software rendering costs by the pixel; nothing here looks at the scene


def connected(live, n: int) -> None:
    wait_for(lambda: len(live.lock.panels) == n, 60, f"{n} browser(s) on the page")


def watch_link_text(page) -> str:
    """The text of the page's "Watch-only link" folder (closed at first: its text is in the page)."""
    page.get_by_text("Watch-only link", exact=True).wait_for(timeout=30_000)
    return page.locator("code", has_text="/watch?token=").text_content(timeout=30_000)


def test_the_printed_url_opens_the_page_and_a_page_without_it_is_told_where_to_go(chromium, live):
    context = new_context(chromium, SMALL)
    try:
        page = context.new_page()
        page.goto(f"http://127.0.0.1:{live.port}/")
        page.get_by_text("This page needs its link").wait_for(timeout=10_000)
        assert "biped-teleop serve" in page.content() and refused(live, "no token") > 0
        page.goto(live.url)  # its websocket carries the cookie this load sets (its URL drops the query)
        page.get_by_text("You are driving.").wait_for(timeout=60_000)
        connected(live, 1)
        assert live.watch_url in watch_link_text(page)  # the page offers the watch-only link
    finally:
        context.close()
    connected(live, 0)


def test_the_watch_only_link_watches_and_never_drives(chromium, live):
    """The link read off the operator's page, opened while no browser drives: it watches, has no
    button to take control, and its clicks are dropped before they reach the app."""
    before = refused(live, "watch-only")
    context = new_context(chromium, SMALL)
    try:
        operator = context.new_page()
        operator.goto(live.url)
        operator.get_by_text("You are driving.").wait_for(timeout=60_000)
        link = re.search(r"http://\S+/watch\?token=\w+", watch_link_text(operator))[0]
        operator.close()
        connected(live, 0)
        watcher = new_context(chromium, SMALL).new_page()  # another browser: no cookie of the operator's
        watcher.goto(link)
        watcher.get_by_text("Watch-only link: you see everything").wait_for(timeout=60_000)
        connected(live, 1)
        assert live.lock.operator is None and watcher.get_by_role("button", name="Take control").count() == 0
        watcher.get_by_role("button", name="Pause").dispatch_event("click")  # sent, and dropped at the gate
        wait_for(lambda: refused(live, "watch-only") > before, 30, "the watcher's click to be refused")
        assert not live.app.loop.snapshot.paused and live.lock.operator is None
        watcher.context.close()
    finally:
        context.close()
    connected(live, 0)


EVIL_PAGE = """<!doctype html><html><body><h1>A page of another site</h1><script>
const drag = new Uint8Array(%(drag)s);
function attempt(url) {
  return new Promise((resolve) => {
    const ws = new WebSocket(url, ["%(protocol)s"]);
    ws.binaryType = "arraybuffer";
    ws.onopen = () => { for (let i = 0; i < 50; i++) ws.send(drag); setTimeout(() => resolve("open"), 1000); };
    ws.onerror = () => resolve("error");
  });
}
window.results = Promise.all(%(urls)s.map(attempt));
</script></body></html>"""


def test_a_page_from_another_origin_cannot_connect_nor_drive(chromium, live):
    """The user has the app open (its cookie set) and visits another site, served from 127.0.0.2 on
    the app's own port number: its page opens websockets to the app, even with the token (as if
    it had leaked), and sends gizmo drags. Every one is refused; nothing reaches the robot."""
    x, y, _ = (float(v) for v in live.app.loop.snapshot.feet["r"])
    drag = msgspec.msgpack.encode({"type": "TransformControlsUpdateMessage", "name": "/pointer/right", "owner": "",
                                   "position": [x, y, 0.3], "wxyz": [1.0, 0.0, 0.0, 0.0]})  # fmt: skip
    urls = [f"ws://127.0.0.1:{live.port}/", live.ws_url, live.ws_url.replace("127.0.0.1", "localhost"),
            f"ws://127.0.0.1:{live.port}/watch"]  # fmt: skip
    body = (EVIL_PAGE % {"drag": list(drag), "protocol": f"viser-v{viser.__version__}", "urls": urls}).encode()

    class Evil(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args) -> None:
            pass

    evil = http.server.ThreadingHTTPServer(("127.0.0.2", live.port), Evil)
    threading.Thread(target=evil.serve_forever, daemon=True).start()
    before = refused(live, "origin")
    context = new_context(chromium, SMALL)
    try:
        app = context.new_page()
        app.goto(live.url)  # the user's own tab: the browser now holds the app's cookie
        app.get_by_text("You are driving.").wait_for(timeout=60_000)
        connected(live, 1)
        page = context.new_page()
        page.goto(f"http://127.0.0.2:{live.port}/")
        assert page.evaluate("window.results") == ["error"] * len(urls)
    finally:
        context.close()
        evil.shutdown()
        evil.server_close()
    assert refused(live, "origin") - before == len(urls)
    assert live.app.loop.snapshot.mode == "D"
    target = live.app.loop.snapshot.targets["r"]
    assert target is None or target[2] < 0.02  # the foot's pointer never rose
    connected(live, 0)
