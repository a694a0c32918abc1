"""The README's screenshot (docs/app.png): the browser app after one turning step of the right
foot, driven with the mouse in Debian's Chromium, the left foot lifted and carried by its gizmo.

    python scripts/screenshot_app.py [--out docs/app.png]
    python scripts/screenshot_app.py --robot g1 --out docs/app_g1.png  # its right foot lifted and carried
"""

from __future__ import annotations

import argparse
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from browser import CHROMIUM_ARGS, chromium_path, set_camera, wait_for  # noqa: E402
from playwright import sync_api as playwright  # noqa: E402
from test_browser import Mouse, open_page  # noqa: E402

from app.live.server import LiveServer, LiveSettings, free_port  # noqa: E402


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", default=str(ROOT / "docs" / "app.png"))
    p.add_argument("--robot", default="biped")
    args = p.parse_args()
    live = LiveServer(LiveSettings(robot=args.robot), port=free_port()).start()
    try:
        with playwright.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_ARGS)
            page, client = open_page(browser, live)
            right = Mouse(page, client, live, "r")
            right.lift()
            if args.robot == "biped":
                right.carry(0.2)
                right.turn(-20.0)
                right.lower()
                left = Mouse(page, client, live, "l")
                z = live.app.loop.snapshot.feet["l"][2]
                left.drag((0, 0, 0.15), (0, 0, 0.08), lambda q: q[2] > z + 0.05, "the left handle to rise")
                wait_for(lambda: live.app.loop.snapshot.mode == "SR", 60, "the left foot to lift")
                left.carry(0.15)
            else:
                right.carry(0.1)
            snap = live.app.loop.snapshot
            x, y, z = 0.5 * (snap.feet["l"] + snap.feet["r"])
            set_camera(client, (x + 1.3, y - 1.5, z + 1.0), (x, y, z + 0.45), page=page)
            for close in page.locator(".mantine-Notification-closeButton").all():  # "software WebGL"
                close.click()
            page.screenshot(path=args.out)
            browser.close()
    finally:
        live.stop()
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
