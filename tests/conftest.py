"""Test set-up: MuJoCo renders offscreen (OSMesa) when a test draws the robot; the browser
tests' real Chromium (Debian's); hypothesis without deadlines."""

import os

import pytest
from hypothesis import settings

os.environ.setdefault("MUJOCO_GL", "osmesa")
# A property is about values, not speed (the benchmarks are `biped-teleop bench`): the suite
# runs its computing tests beside others at a low priority, where one example may take 0.3 s.
settings.register_profile("suite", deadline=None)
settings.load_profile("suite")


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
