"""Test set-up: MuJoCo renders offscreen (OSMesa) when a test draws the robot; the browser
tests' real Chromium (Debian's)."""

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "osmesa")


@pytest.fixture(scope="module")
def chromium():
    """Debian's Chromium, headless, driven by Playwright (tests/browser.py); one per test
    module, closed before the next (the sync API's event loop must not outlive its module)."""
    from browser import CHROMIUM_ARGS, chromium_path
    from playwright import sync_api as playwright

    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_ARGS)
        yield browser
        browser.close()
