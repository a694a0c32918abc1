"""Careless pointers swept one after another, wider than the property test draws them:

    python scripts/pointer_sweep.py box --seeds 0,1,2,3,4      # 120 random pointers in the 4 x 4 x 3 m box
    python scripts/pointer_sweep.py limits --seeds 0,1         # the 125 x 2 pointers at the message limits
    python scripts/pointer_sweep.py box --seeds 0 --out box0.jsonl

Each pointer is a track of its own (``trackgen.pointer_held_and_brought_back``: lift the foot,
carry the pointer there, hold it 3 s, bring it back and lower it), run closed loop with the
default controller on that seed (noise and model errors). A pointer fails if the robot falls
or the foot never lands. Prints, per seed, the count of each and the failing pointers;
``--out`` writes one JSON line per pointer. About 1 s per pointer on one core.
"""

from __future__ import annotations

import argparse
import itertools
import json
import random
import time
from pathlib import Path

from app.session.loop import Session, SessionConfig
from app.session.sources import SampleSource
from app.tracks.generator import CARELESS_COORDINATES, pointer_held_and_brought_back
from controller import ControllerConfig


def pointers(which: str) -> list[tuple[tuple[float, float, float], str]]:
    if which == "limits":
        return [(t, s) for t in itertools.product(CARELESS_COORDINATES, repeat=3) for s in "lr"]
    r = random.Random(7)  # the same 120 pointers on every seed
    return [((r.uniform(-2, 2), r.uniform(-2, 2), r.uniform(-1, 2)), r.choice("lr")) for _ in range(120)]


def run_one(target: tuple[float, float, float], side: str, seed: int) -> dict:
    track = pointer_held_and_brought_back(side, target).samples
    session = Session(SampleSource(track), SessionConfig.seeded(ControllerConfig.default(), seed))
    session.run_until(session.source.duration)
    m = session.metrics
    landed = session.controller.mode.value == "D" and m.steps >= 1
    return {"target": list(target), "side": side, "seed": seed, "fell_at_s": m.fall_time_s if m.fell else None,
            "landed": landed, "mode": session.controller.mode.value, "steps": m.steps}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("which", choices=("box", "limits"))
    ap.add_argument("--seeds", default="0", help="comma-separated seeds (default 0)")
    ap.add_argument("--out", type=Path, help="one JSON line per pointer")
    args = ap.parse_args()
    out = args.out.open("w") if args.out else None
    for seed in (int(s) for s in args.seeds.split(",")):
        t0, results = time.perf_counter(), []
        for target, side in pointers(args.which):
            r = run_one(target, side, seed)
            results.append(r)
            if out:
                out.write(json.dumps(r) + "\n")
                out.flush()
        fell = [r for r in results if r["fell_at_s"] is not None]
        up = [r for r in results if r["fell_at_s"] is None and not r["landed"]]
        print(f"{args.which} seed {seed}: {len(results)} pointers, {len(fell)} fell, {len(up)} never landed "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)  # fmt: skip
        for r in fell + up:
            print(f"  {r['side']} {[round(v, 3) for v in r['target']]}: fell at {r['fell_at_s']} s, mode {r['mode']}")


if __name__ == "__main__":
    main()
