"""``biped-teleop bench``: where the time goes. A benchmark that prints figures, not a test."""

from __future__ import annotations

import platform
import time

import numpy as np

from app.paths import shipped_tracks
from app.replay.replay import session_from_track


def _stats(us: list[float]) -> dict[str, float]:
    a = np.array(us)
    return {"median": round(float(np.median(a)), 1), "p99": round(float(np.percentile(a, 99)), 1)}


def run_bench(seconds: float = 6.0, track: str | None = None, robot: str = "biped") -> dict:
    """Time the control step (sensing to u_d), the physics period and a whole replay of
    ``robot``'s ``lift_hold_right`` (or ``track``)."""
    track = track or shipped_tracks(robot) / "lift_hold_right.mcap"
    session = session_from_track(track)
    sim, ctl, source = session.sim, session.controller, session.source
    control, physics = [], []
    while sim.time < seconds:
        for side, p in source.poll(sim.time).items():
            ctl.set_pointer(side, p)
        reading = sim.sensors()
        t0 = time.perf_counter()
        out = ctl.step(reading)
        t1 = time.perf_counter()
        sim.step(out.u)
        t2 = time.perf_counter()
        control.append((t1 - t0) * 1e6)
        physics.append((t2 - t1) * 1e6 / sim.cfg.substeps)
    replay = session_from_track(track)
    t0 = time.perf_counter()
    replay.run_until(seconds)
    wall = time.perf_counter() - t0
    return {
        "control_step_us": _stats(control),
        "physics_step_us": _stats(physics),
        "headless_realtime_factor": round(seconds / wall, 2),
        "simulated_s": seconds,
        "robot": robot,
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip()
        + f", python {platform.python_version()}",
    }


def format_bench(r: dict) -> str:
    c, p = r["control_step_us"], r["physics_step_us"]
    return (
        f"control step  median {c['median']} us, p99 {c['p99']} us (sensing to u_d)\n"
        f"physics step  median {p['median']} us, p99 {p['p99']} us (1 ms of MuJoCo)\n"
        f"replay        {r['headless_realtime_factor']}x realtime over {r['simulated_s']} s\n"
        f"machine       {r['machine']}"
    )
