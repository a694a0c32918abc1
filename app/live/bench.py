"""The live app's benchmark (``biped-teleop bench --live``): a real server with non-rendering
viewers in another process. It prints figures; it is not a test."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

from app.live.server import LiveServer, LiveSettings, free_port


def live_bench(seconds: float = 60.0, viewers: int = 5) -> dict:
    """Realtime factor, scene update rate and tick lateness of ``serve`` while ``viewers``
    clients receive the scene (they do not render: a software-rendered browser would take most
    of a small machine)."""
    live = LiveServer(LiveSettings(), port=free_port()).start()
    url = live.ws_url
    code = (
        "import asyncio; from app.live.viewer import watch_many; "
        f"asyncio.run(watch_many({url!r}, {viewers}, {seconds + 10}))"
    )
    proc = subprocess.Popen([sys.executable, "-c", code])
    try:
        deadline = time.monotonic() + 60
        while len(live.server.get_clients()) < viewers and time.monotonic() < deadline:
            time.sleep(0.1)
        connected = len(live.server.get_clients())
        loop, ui = live.app.loop, live.ui
        n_late = len(loop.stats.lateness_ms)
        t0, w0, f0 = loop.snapshot.t, time.monotonic(), ui.frames
        time.sleep(seconds)
        t1, w1, f1 = loop.snapshot.t, time.monotonic(), ui.frames
        late = np.array(list(loop.stats.lateness_ms)[n_late:])
    finally:
        proc.kill()
        live.stop()
    return {
        "live": {
            "viewers": connected,
            "seconds": seconds,
            "realtime_factor": round((t1 - t0) / (w1 - w0), 3),
            "scene_update_hz": round((f1 - f0) / (w1 - w0), 1),
            "tick_lateness_ms": {
                "median": round(float(np.median(late)), 3) if late.size else None,
                "p99": round(float(np.percentile(late, 99)), 3) if late.size else None,
            },
            "behind_events": loop.stats.behind_events,
        }
    }


def format_live(r: dict) -> str:
    x = r["live"]
    lat = x["tick_lateness_ms"]
    return (
        f"live          realtime x{x['realtime_factor']}, scene {x['scene_update_hz']} Hz, tick lateness median "
        f"{lat['median']} ms, p99 {lat['p99']} ms ({x['viewers']} viewers, {x['seconds']:g} s)"
    )
