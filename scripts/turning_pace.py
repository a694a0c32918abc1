"""Turning at an operator's pace (issue 18), over seeds: every landing's heading error, and
where a closed square ends against where it started.

    python scripts/turning_pace.py [--seeds 0-4] [--tracks turn_at_pace_90,square_at_pace]
                                   [--set landing_yaw_tol=None]

One line per track and seed: fell, steps, the largest landing heading error [rad] and
position error [m], the time walked [s], and where the robot ends: the midpoint of its
soles against the track's last pointers [m] and its heading (the mean of the soles')
against the last asked [rad]."""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from app.session.loop import Session, SessionConfig
from app.session.sources import SampleSource
from app.tracks.generator import SHIPPED, TrackBuilder, walk_square
from controller import ControllerConfig
from controller.rotations import mean_yaw, wrap_angle


def track(name: str) -> TrackBuilder:
    """A shipped track, or ``square[_right]_CARRY_LOWER``: :func:`walk_square` turning left
    (right) with each turning step carried in CARRY [s] and lowered in LOWER [s]."""
    if not name.startswith("square_") or name in SHIPPED:
        return SHIPPED[name]()
    *words, carry, lower = name.split("_")
    turn = -math.pi / 2 if "right" in words else math.pi / 2
    return walk_square(turn=turn, carry=float(carry), lower=float(lower))


def run(name: str, seed: int, dev: dict) -> dict:
    """One closed-loop run of :func:`track` ``name``; the numbers of the module's docstring."""
    b = track(name)
    cfg = ControllerConfig.default().with_dev(**dev) if dev else ControllerConfig.default()
    s = Session(SampleSource(b.samples), SessionConfig.seeded(cfg, seed))
    t0 = time.perf_counter()
    s.run_until(b.t + 0.5)
    m, sim = s.metrics, s.sim
    end = 0.5 * (b.pos["l"][:2] + b.pos["r"][:2])
    mid = 0.5 * (sim.sole_position("l")[:2] + sim.sole_position("r")[:2])
    heading = mean_yaw(sim.heading(sim.sole_site["l"]), sim.heading(sim.sole_site["r"]))
    asked = mean_yaw(b.yaw["l"] or 0.0, b.yaw["r"] or 0.0)
    return {
        "track": name,
        "seed": seed,
        "fell": m.fell,
        "steps": m.steps,
        "yaw_err": max((abs(e) for e in m.landing_yaw_error_rad), default=0.0),
        "land_err": max(m.landing_error_m, default=0.0),
        "end_offset": float(np.linalg.norm(mid - end)),
        "end_heading": abs(wrap_angle(heading - asked)),
        "sim_s": sim.time,
        "wall_s": time.perf_counter() - t0,
    }


def _value(text: str) -> object:
    """A ``--set`` value: None, a bool or a number."""
    words = {"none": None, "true": True, "false": False}
    return words[text.lower()] if text.lower() in words else float(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-4", help="e.g. 0-4 or 0,2")
    ap.add_argument("--tracks", default="turn_at_pace_90,square_at_pace", help="names of run(), comma-separated")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="a Deviations field")
    a = ap.parse_args()
    lo, _, hi = a.seeds.partition("-")
    seeds = list(range(int(lo), int(hi) + 1)) if hi else [int(x) for x in a.seeds.split(",")]
    dev = {k: _value(v) for k, v in (s.split("=", 1) for s in a.set)}
    print(f"{'track':16} seed fell steps  yaw_err  land_err  end_offset  end_heading   sim_s  wall_s")
    for name in a.tracks.split(","):
        for seed in seeds:
            r = run(name, seed, dev)
            print(
                f"{r['track']:16} {seed:4} {'yes' if r['fell'] else 'no':>4} {r['steps']:5} {r['yaw_err']:8.4f} "
                f"{r['land_err']:9.4f} {r['end_offset']:11.4f} {r['end_heading']:12.4f} {r['sim_s']:7.1f} "
                f"{r['wall_s']:7.1f}",
                flush=True,
            )
    print(f"(largest |heading error| at a landing [rad], landing error [m]; end: soles' midpoint to the last "
          f"pointers' [m], mean sole heading to the asked [rad]){' with ' + str(dev) if dev else ''}")  # fmt: skip


if __name__ == "__main__":
    main()
