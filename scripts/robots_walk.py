"""The same controller on each robot: the targets of issue 17, tracks x seeds, one table per robot.

    python scripts/robots_walk.py                               # g1 and talos, every track, seeds 0-4
    python scripts/robots_walk.py --robots talos --tracks walk,turn --seeds 0,1
    python scripts/robots_walk.py --robots g1 --tracks pointers --pointers 20 --json out.jsonl

Every track is written for the robot through its :class:`~app.tracks.generator.Stance` (its
half width and its size against the paper's robot) and run closed loop with the default
controller sized for it (``ControllerConfig.sized_for``), sensor noise and model errors on
the seed. Tracks: ``stand`` (10 s), ``lift`` (lift and hold 3 s), ``walk`` (six steps
forward), ``side`` (two side steps), ``turn`` (90 degrees in place, 30 degrees a step
asked; the sole turns at most ``swing_yaw_max`` from the support sole), ``stairs`` (terrain ``stairs``,
scaled to the leg), ``pointers`` (the any-pointer property test's careless pointers: each
held 3 s anywhere in the 4 x 4 x 3 m box or at the message limits, brought back and lowered).

A run passes when the robot does not fall, makes every step the track asks for, each landing
is within 2 cm of its pointer (``pointers``: the foot lands, wherever the workspace put it) and
each lift (e_DTL/e_DTR to e_TS) takes at most twice the ideal cart-table time: the time for
the CT-ZMP of the robot's sized COM shifter to come within r_lift of a step of half the stance
(:func:`ideal_lift_time`). Prints per robot one row per track and seed and a summary per track.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import random
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from app.replay.settings import apply_settings  # noqa: E402
from app.robots.sizes import robot_dimensions, size_scale  # noqa: E402
from app.session.loop import Session, SessionConfig  # noqa: E402
from app.session.sources import SampleSource  # noqa: E402
from app.tracks import generator as gen  # noqa: E402
from controller import ControllerConfig  # noqa: E402
from controller.com_shifter import simulate_cart_table  # noqa: E402

TRACKS = ("stand", "lift", "walk", "side", "turn", "stairs", "pointers")
LANDING_TOLERANCE_M = 0.02


def stance(robot: str) -> gen.Stance:
    """The robot's stance for the track generator: half its sole distance, its size scale."""
    return gen.Stance(robot_dimensions(robot).stance_width / 2, size_scale(robot))


def sized_config(robot: str) -> ControllerConfig:
    return ControllerConfig.default().sized_for(robot_dimensions(robot), robot)


def ideal_lift_time(robot: str) -> float:
    """[s]: the CT-ZMP of the robot's sized COM shifter (37)-(38), from rest, reaches r_lift of
    a reference stepped by half the stance (the cart-table model, u2 = 0, as Fig. 6)."""
    cfg, half = sized_config(robot), robot_dimensions(robot).stance_width / 2
    r_lift = (
        min(cfg.rotator.foot_width / 2, cfg.dev.r_lift_fraction * half)
        if cfg.dev.r_lift_from_stance
        else cfg.modes.r_lift
    )
    t, ct, _ = simulate_cart_table(cfg.com, cfg.com.k_d, half, 5.0, cfg.dt)
    return float(t[np.argmax(np.abs(ct - half) <= r_lift)])


def box_pointers(n: int) -> list[tuple[tuple[float, float, float], str]]:
    """``n`` careless pointers: the message limits' corners and axes first, then the box's
    (the same on every robot and seed)."""
    limits = [(t, s) for t in itertools.product(gen.CARELESS_COORDINATES, repeat=3) for s in "lr"]
    r, lim = random.Random(7), random.Random(11)
    box = [((r.uniform(-2, 2), r.uniform(-2, 2), r.uniform(-1, 2)), r.choice("lr")) for _ in range(n)]
    picked = lim.sample(limits, n // 2)
    return [p for pair in itertools.zip_longest(box[: n - n // 2], picked) for p in pair if p is not None]


@dataclass(frozen=True)
class Run:
    name: str
    builder: gen.TrackBuilder
    terrain: str
    steps: int  # the touchdowns the track asks for
    land_checked: bool  # landings are judged against the pointer (not for careless pointers)


def count_steps(b: gen.TrackBuilder, scale: float) -> int:
    """Steps in a track: each pointer raised (4 cm x scale above where it last was low) and
    then lowered (4 cm x scale below where it was high) is one."""
    n, up, lo, hi = 0, {"l": False, "r": False}, {"l": 0.0, "r": 0.0}, {"l": 0.0, "r": 0.0}
    for s in b.samples:
        z = s.position[2]
        if not up[s.side]:
            lo[s.side] = min(lo[s.side], z)
            if z > lo[s.side] + 0.04 * scale:
                up[s.side], hi[s.side] = True, z
        else:
            hi[s.side] = max(hi[s.side], z)
            if z < hi[s.side] - 0.04 * scale:
                up[s.side], lo[s.side], n = False, z, n + 1
    return n


SHIPPED_NAME = {
    "stand": "stand_10s",
    "lift": "lift_hold_right",
    "walk": "walk_forward_6",
    "side": "side_steps_2",
    "turn": "turn_in_place_90",
    "stairs": "stairs",
}  # each track as scripts/make_tracks.py writes it to recordings/NAME/


def runs(robot: str, track: str, n_pointers: int) -> list[Run]:
    st = stance(robot)
    if track == "pointers":
        out = []
        for target, side in box_pointers(n_pointers):
            name = f"pointer {side} {tuple(round(v, 2) for v in target)}"
            out.append(Run(name, gen.pointer_held_and_brought_back(side, target, st), "flat", 1, False))
        return out
    name = SHIPPED_NAME[track]
    b = gen.SHIPPED[name](stance=st)
    return [Run(track, b, gen.TRACK_TERRAIN.get(name, "flat"), count_steps(b, st.scale), True)]


def run_one(robot: str, run: Run, seed: int, settings: tuple[str, ...] = ()) -> dict:
    cfg = apply_settings(SessionConfig.seeded(sized_config(robot), seed, run.terrain, robot), list(settings))
    session = Session(SampleSource(run.builder.samples), cfg)
    session.run_until(session.source.duration + 1.0)
    m = session.metrics
    margin = m.min_zmp_margin_m
    return {
        "robot": robot,
        "track": run.name,
        "seed": seed,
        "fell_at_s": m.fall_time_s if m.fell else None,
        "fall_reason": m.fall_reason,
        "steps": m.steps,
        "steps_asked": run.steps,
        "lift_s": m.time_to_lift_s,
        "landing_cm": [round(100 * e, 1) for e in m.landing_error_m],
        "land_checked": run.land_checked,
        "min_zmp_margin_cm": None if margin is None or math.isinf(margin) else round(100 * margin, 1),
        "mode": session.controller.mode.value,
    }  # fmt: skip


def verdict(r: dict, lift_limit: float) -> list[str]:
    """What the run missed ([] when it met every target)."""
    bad = []
    if r["fell_at_s"] is not None:
        bad.append(f"fell {r['fell_at_s']:.2f} s")
    if r["steps"] < r["steps_asked"] or (not r["land_checked"] and r["mode"] != "D"):
        bad.append(f"steps {r['steps']}/{r['steps_asked']}")
    if r["land_checked"] and any(e > 100 * LANDING_TOLERANCE_M for e in r["landing_cm"]):
        bad.append(f"landing {max(r['landing_cm'])} cm")
    if r["lift_s"] and max(r["lift_s"]) > lift_limit:
        bad.append(f"lift {max(r['lift_s']):.2f} s")
    return bad


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="g1,talos")
    ap.add_argument("--tracks", default=",".join(TRACKS))
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--pointers", type=int, default=10, help="careless pointers per seed (half box, half limits)")
    ap.add_argument("--json", type=Path, help="one JSON line per run")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a setting after the robot's sizing, as replay --set (repeatable)",
    )
    args = ap.parse_args()
    out = args.json.open("a") if args.json else None
    seeds = [int(s) for s in args.seeds.split(",")]
    for robot in args.robots.split(","):
        ideal = ideal_lift_time(robot)
        print(f"\n## {robot}: ideal lift {ideal:.3f} s (limit {2 * ideal:.3f} s), stance {stance(robot)}", flush=True)
        print("| track | seed | falls | steps | lift max [s] | landing max [cm] | min ZMP margin [cm] | missed |")
        print("|---|---|---|---|---|---|---|---|")
        summary: dict[str, list[list[str]]] = {}
        for track in args.tracks.split(","):
            for run, seed in itertools.product(runs(robot, track, args.pointers), seeds):
                t0 = time.perf_counter()
                r = run_one(robot, run, seed, tuple(args.set))
                bad = verdict(r, 2 * ideal)
                summary.setdefault(track, []).append(bad)
                if out:
                    out.write(json.dumps({**r, "missed": bad, "wall_s": round(time.perf_counter() - t0, 1)}) + "\n")
                    out.flush()
                lift = f"{max(r['lift_s']):.2f}" if r["lift_s"] else "-"
                land = f"{max(r['landing_cm']):.1f}" if r["landing_cm"] else "-"
                falls = 0 if r["fell_at_s"] is None else 1
                print(f"| {r['track']} | {seed} | {falls} | {r['steps']}/{r['steps_asked']} | {lift} | {land} | "
                      f"{r['min_zmp_margin_cm']} | {'; '.join(bad) or 'ok'} |", flush=True)  # fmt: skip
        print(f"\n{robot} summary (runs meeting every target):")
        for track, verdicts in summary.items():
            print(f"  {track}: {sum(not v for v in verdicts)} of {len(verdicts)}")


if __name__ == "__main__":
    main()
