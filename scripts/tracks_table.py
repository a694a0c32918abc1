"""The README's table "Measured on the shipped tracks": one row per track, from the same
summary as ``biped-teleop replay NAME --json`` (default configuration, seed 0).

    python scripts/tracks_table.py [--robot NAME] [--seeds 0,1,2,3,4] [TRACK ...]

With several seeds it prints the table of the first and, below it, the worst values over all.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from app.paths import shipped_tracks  # noqa: E402
from app.replay.verify import replay_file  # noqa: E402

README_TRACKS = (
    "stand_10s", "lift_hold_right", "steps_in_place_4", "walk_forward_6", "side_steps_2",
    "careless_fast_swing", "careless_out_of_reach", "careless_quick_steps", "scenario1_obstacle",
)  # fmt: skip


def _span(values: list[float], scale: float = 1.0, digits: int = 2) -> str:
    if not values:
        return "-"
    lo, hi = min(values) * scale, max(values) * scale
    return f"{lo:.{digits}f}" if f"{lo:.{digits}f}" == f"{hi:.{digits}f}" else f"{lo:.{digits}f}-{hi:.{digits}f}"


def row(name: str, s: dict) -> str:
    ss, fell = s["max_zmp_error_single_support_m"], s["fall_time_s"]
    return (
        f"| {name} | {'no' if fell is None else f'at {fell:.2f} s'} | {s['steps']} "
        f"| {_span(s['time_to_lift_s'])} | {_span([abs(e) for e in s['landing_error_m']], 100, 1)} "
        f"| {s['min_zmp_margin_m']:.3f} | {'-' if not ss else f'{ss:.3f}'} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tracks", nargs="*", default=list(README_TRACKS))
    ap.add_argument("--robot", default="biped")
    ap.add_argument("--seeds", default="0")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    columns = ["track", "fell", "steps", "lift time [s]", "landing error [cm]", "min ZMP margin [m]"]
    print("| " + " | ".join([*columns, "max single-support ZMP error [m]"]) + " |")
    print("|---|---|---|---|---|---|---|")
    worst: list[str] = []
    for name in args.tracks:
        path = shipped_tracks(args.robot) / f"{name}.mcap"
        runs = [replay_file(path, settings=[f"seed={seed}"], robot=args.robot) for seed in seeds]
        print(row(name, runs[0]), flush=True)
        if len(runs) > 1:
            falls = sum(r["fell"] for r in runs)
            land = max((abs(e) for r in runs for e in r["landing_error_m"]), default=0.0)
            margin = min(r["min_zmp_margin_m"] for r in runs)
            worst.append(f"{name}: {falls} falls, landings within {land * 100:.1f} cm, worst margin {margin:.3f} m")
    for line in worst:
        print(f"- seeds {args.seeds}: {line}")


if __name__ == "__main__":
    main()
