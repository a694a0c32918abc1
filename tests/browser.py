"""Helpers of the browser tests: a real Chromium (Debian's) driving a real viser page."""

from __future__ import annotations

import io
import json
import math
import pathlib
import shutil
import subprocess
import sys
import time
from collections.abc import Callable

import numpy as np

CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
VIEWPORT = {"width": 1200, "height": 800}
# Chromium draws WebGL in software here (SwiftShader): at device scale 0.5 a frame of the page
# costs about a third (84 against 236 ms, measured), and the mouse moves in CSS pixels as before.
DEVICE_SCALE = 0.5


def new_page(browser, viewport: dict = VIEWPORT):
    """A page of ``browser`` (in a context of its own) at ``viewport`` and the tests' device scale."""
    return browser.new_page(viewport=viewport, device_scale_factor=DEVICE_SCALE)


def new_context(browser, viewport: dict = VIEWPORT):
    """A browser context (its own cookies) at ``viewport`` and the tests' device scale."""
    return browser.new_context(viewport=viewport, device_scale_factor=DEVICE_SCALE)


def chromium_path() -> str:
    path = shutil.which("chromium")
    if path is None:
        raise RuntimeError("Debian's chromium is missing: run `apt-get install chromium` (make test does it)")
    return path


def wait_for(cond: Callable[[], object], timeout: float, what: str | Callable[[], str], every: float = 0.05):
    """Poll ``cond`` until it returns something truthy; fail with ``what`` (or what it
    returns then) after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = cond()
        if value:
            return value
        time.sleep(every)
    raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what() if callable(what) else what}")


def _rot(wxyz) -> np.ndarray:
    w, x, y, z = wxyz
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def set_camera(client, position, look_at, page=None) -> None:
    """Point one browser's camera (from the server), wait until the browser reports it and,
    given its ``page``, until it has drawn the robot in the new view."""
    wait_for(lambda: client.camera.update_timestamp > 0, 30, "the browser's first camera message")
    client.camera.position, client.camera.look_at = position, look_at
    forward = np.subtract(look_at, position) / np.linalg.norm(np.subtract(look_at, position))

    def settled() -> bool:  # viser animates a camera move: the reported pose must be the final one
        cam = client.camera
        return (
            np.allclose(cam.position, position, atol=1e-3)
            and np.allclose(cam.look_at, look_at, atol=1e-3)
            and np.allclose(_rot(cam.wxyz)[:, 2], forward, atol=1e-3)  # the optical axis looks at look_at
        )

    wait_for(settled, 15, "the browser to take the camera pose")
    if page is not None:
        wait_drawn(page)


# The page's 3D canvas: the one with the most pixels (viser adds small ones for the GUI, and an
# overlay the size of the view that holds no pixels until a selection is drawn).
_LARGEST_CANVAS = """() => [...document.querySelectorAll("canvas")]
    .reduce((a, b) => (b.width * b.height > a.width * a.height ? b : a))"""


def canvas_box(page) -> dict:
    """The 3D canvas on the page, CSS pixels (in one call: a locator per canvas costs seconds)."""
    return page.evaluate(f"() => {{ const r = ({_LARGEST_CANVAS})().getBoundingClientRect(); "
                         "return {x: r.x, y: r.y, width: r.width, height: r.height}; }")  # fmt: skip


def project(client, p, box: dict | None = None) -> tuple[float, float]:
    """Pixel (u, v) of world point ``p`` in a browser's view (OpenCV camera, +z forward).

    The browser reports its camera in render pixels, which viser lowers when frames are slow
    (software WebGL under load); given the canvas ``box`` on the page, the result is in the
    page's CSS pixels, where the mouse moves."""
    cam = client.camera
    pc = _rot(cam.wxyz).T @ (np.asarray(p, dtype=float) - np.asarray(cam.position))
    f = (cam.image_height / 2) / math.tan(cam.fov / 2)
    u, v = cam.image_width / 2 + f * pc[0] / pc[2], cam.image_height / 2 + f * pc[1] / pc[2]
    if box is None:
        return u, v
    return box["x"] + u * box["width"] / cam.image_width, box["y"] + v * box["height"] / cam.image_height


def drag(page, client, start, end, steps: int = 4) -> None:
    """Press the mouse on world point ``start`` and release it on world point ``end``."""
    box = canvas_box(page)
    (u0, v0), (u1, v1) = project(client, start, box), project(client, end, box)
    page.mouse.move(u0, v0)
    page.mouse.down()
    page.mouse.move(u1, v1, steps=steps)
    for _ in range(3):  # hold at the end for a few frames: a slow page must not see the release first
        page.evaluate("() => new Promise(r => requestAnimationFrame(() => r()))")
        page.mouse.move(u1, v1)
    page.mouse.up()


def canvas_rgb(page) -> np.ndarray:
    """A screenshot of the 3D canvas as the page shows it, RGB floats. (Of the page, clipped:
    an element's screenshot waits on the element and costs three times as long here.)"""
    from PIL import Image  # matplotlib's dependency

    png = page.screenshot(clip=canvas_box(page))
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(float)


def robot_fraction(rgb: np.ndarray) -> float:
    """Share of the view's centre in the robot's bluish greys (the floor is white and grey)."""
    h, w, _ = rgb.shape
    c = rgb[h // 5 : 4 * h // 5, w // 4 : 3 * w // 4]
    return float(((c[..., 2] - c[..., 0] > 25) & (c.mean(axis=-1) < 200)).mean())


def wait_drawn(page, share: float = 0.02, timeout: float = 60) -> float:
    """Wait until the canvas shows the robot (each screenshot renders a fresh frame)."""
    return wait_for(lambda: (f := robot_fraction(canvas_rgb(page))) > share and f, timeout, "the robot to be drawn")


def replay_verify(folder) -> dict:
    """The one recording a session left in ``folder``, replayed headless by the CLI with
    ``--verify``: its JSON summary."""
    (recording,) = pathlib.Path(folder).glob("session-*.mcap")
    r = subprocess.run([sys.executable, "-m", "app.cli", "replay", str(recording), "--verify", "--json"],
                       capture_output=True, text=True, timeout=300)  # fmt: skip
    return json.loads(r.stdout.splitlines()[-1])


def refused(live, reason: str) -> int:
    """How many of ``live``'s page messages or connections the gate refused for ``reason``."""
    return live.gate.refusals.by_reason().get(reason, 0)
