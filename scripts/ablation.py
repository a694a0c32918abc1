"""Ablation of the project's deviations from the paper: falls and ZMP error on the shipped
tracks with each deviation switched back to the paper's choice alone, plus the paper's
configuration. Prints a markdown table (python scripts/ablation.py [--seeds 0,1])."""

from __future__ import annotations

import argparse

import numpy as np

from app.paths import RECORDINGS
from app.replay.replay import replay
from app.session.loop import SessionConfig
from controller import ControllerConfig
from controller.deviations import Deviations

TRACKS = (
    "lift_hold_right",
    "steps_in_place_4",
    "walk_forward_6",
    "side_steps_2",
    "careless_fast_swing",
    "careless_quick_steps",
    "careless_out_of_reach",
    "careless_high_pointer",
    "turn_in_place_90",
    "stairs",
)
# Each ablation: a name and the Deviations fields that return to the paper's value.
GROUPS = {
    "grounded foot hard": ("grounded_foot_hard",),
    "torso weight in single support": ("torso_weight_single",),
    "swing weight w_S1": ("w_s1",),
    "ZMP low-pass": ("zmp_filter_tau",),
    "W_A,1-2 cap and low-pass": ("w_l_cap", "w_l_tau"),
    "touchdown hysteresis": ("touchdown_hysteresis",),
    "swing acceleration limit": ("swing_acc_max",),
    "torso acceleration limit": ("torso_acc_max",),
    "lift-off clearance": ("liftoff_clearance",),
    "landing speed": ("landing_speed",),
    "landing approach": ("landing_approach_gain",),
    "r_lift from stance": ("r_lift_from_stance",),
    "reach clamp": ("reach_clamp",),
    "swing workspace (height, ahead/behind, min apart)": (
        "swing_height_max",
        "swing_reach_ahead",
        "swing_reach_behind",
        "swing_reach_out",
        "feet_min_apart",
    ),
    "Chan-Dubey outside/cap": ("limit_weight_outside", "limit_weight_max"),
    "abort transfer": ("abort_transfer",),
    "abort before lift-off": ("abort_before_liftoff",),
    "capture point at e_TS": ("lift_capture_point",),
    "keep-apart after the workspace": ("keep_apart_after_workspace",),
    "rotator bounds, leak, delay, gate": (
        "rotator_ldot_max",
        "rotator_l_max",
        "rotator_leak_tau",
        "rotator_delay",
        "rotator_unsaturated_only",
    ),
    "rotator W_A,1-2 floor and free pitch": ("rotator_w_l_floor", "rotator_torso_pitch_weight"),
    "rotator: the swing foot yields": ("rotator_swing_weight",),
    "rotator: the free pitch held again beyond 0.5 rad of tilt": ("rotator_pitch_free_tilt",),
    "rotator: the swing foot held again within 4 cm of the ground": ("rotator_swing_hold_height",),
    "turning (headings of 17b/17d, rules in the support sole's frame)": ("turning",),
    "ground map and COM height over the support level (stairs)": ("ground_map", "com_height_follows_ground"),
}


def evaluate(cfg: ControllerConfig, seeds: list[int]) -> dict:
    falls, steps, errs, margins, landings, turned = 0, 0, [], [], [], []
    for seed in seeds:
        for t in TRACKS:
            s = replay(RECORDINGS / f"{t}.mcap", SessionConfig.seeded(cfg, seed))
            falls += s["fell"]
            steps += s["steps"]
            errs.append(s["max_zmp_error_single_support_m"])
            margins.append(s["min_zmp_margin_m"])
            if t not in ("careless_out_of_reach", "careless_high_pointer"):  # land short of the pointer by design
                landings += s["landing_error_m"]
            if t == "turn_in_place_90":
                turned.append(np.degrees(s["heading_rad"]))
    return {
        "runs": len(seeds) * len(TRACKS),
        "falls": falls,
        "steps": steps,
        "median_max_ss_zmp_error_m": float(np.median(errs)),
        "median_min_zmp_margin_m": float(np.median(margins)),
        "p90_landing_error_m": float(np.percentile(landings, 90)) if landings else float("nan"),
        "turned_deg": float(np.mean(turned)),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--only", default="", help="comma-separated substrings: only the rows whose name has one")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    only = [w for w in args.only.split(",") if w]
    paper = Deviations.none()
    rows = [("default (all deviations)", ControllerConfig.default())]
    for name, fields in GROUPS.items():
        rows.append((f"without: {name}", ControllerConfig.default().with_dev(**{f: getattr(paper, f) for f in fields})))
    rows.append(("paper (no deviation, lift threshold 0)", ControllerConfig.paper()))
    print(
        "| configuration | runs | falls | completed steps | median of max single-support ZMP error [m]"
        " | median of min ZMP margin [m] | 90th percentile of landing error [cm] | turn_in_place_90 heading [deg] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, cfg in rows:
        if only and not any(w in name for w in only):
            continue
        r = evaluate(cfg, seeds)
        err, margin, landing = r["median_max_ss_zmp_error_m"], r["median_min_zmp_margin_m"], r["p90_landing_error_m"]
        print(
            f"| {name} | {r['runs']} | {r['falls']} | {r['steps']} | {err:.3f} | {margin:.3f} | {100 * landing:.1f}"
            f" | {r['turned_deg']:.1f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
