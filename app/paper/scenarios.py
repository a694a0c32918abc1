"""The paper's four scenarios (section V), headless, with figures and metrics.

``biped-teleop scenario N [--out DIR] [--json]`` runs scenario N on its tracks in
``recordings/`` (default configuration, model errors and sensor noise on), also runs the
``paper`` configuration next to it, writes PNG figures and ``metrics.json`` to DIR, and
returns the metrics.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
from collections.abc import Callable

import numpy as np

from app.errors import UnknownChoiceError
from app.paths import shipped_tracks
from app.replay.replay import session_from_track
from app.session.loop import Session, SessionConfig
from app.session.telemetry import Telemetry
from app.tracks.generator import SCENARIO4_WINDOW
from controller import ControllerConfig

CONFIGS: dict[str, Callable[[], ControllerConfig]] = {
    "default": ControllerConfig.default,
    "paper": ControllerConfig.paper,
}


def run_track(name: str, cfg: ControllerConfig, seed: int = 0, robot: str = "biped") -> tuple[Session, Telemetry]:
    """One headless run of the track ``NAME`` shipped for ``robot`` with telemetry."""
    track = shipped_tracks(robot) / f"{name}.mcap"
    session = session_from_track(track, SessionConfig.seeded(cfg, seed, None, robot))
    tel = Telemetry().attach(session)
    session.run_until(session.source.duration + 0.3)
    return session, tel


def _beyond_blocks(session: Session) -> bool:
    """Both soles wholly past the far face of the blocks (x)."""
    far = max(b.x + b.half[0] for b in session.sim.blocks)
    half_foot = session.controller.cfg.rotator.foot_length / 2.0
    return all(session.sim.sole_position(side)[0] - half_foot > far for side in ("l", "r"))


def scenario1(out: pathlib.Path, seed: int = 0, robot: str = "biped") -> dict:
    """Walking across an obstacle (Figs. 7-8)."""
    from app.paper.plots import plot_scenario1, snapshots

    metrics = {}
    for cname, make in CONFIGS.items():
        s, tel = run_track("scenario1_obstacle", make(), seed, robot)
        m = s.metrics.summary()
        metrics[cname] = {k: m[k] for k in ("fell", "steps", "min_zmp_margin_m")}
        metrics[cname]["swing_obstacle_contacts"] = m["swing_obstacle_contacts"]
        metrics[cname]["crossed"] = not m["fell"] and _beyond_blocks(s)
        if cname == "default":
            plot_scenario1(tel, out / "scenario1_zmp_com.png")
            track = shipped_tracks(robot) / "scenario1_obstacle.mcap"
            fresh = session_from_track(track, SessionConfig.seeded(make(), seed, None, robot))
            snapshots(fresh, [2.3, 5.7, 6.2, 7.8, 9.3, 11.0], out / "scenario1_snapshots.png")
    return metrics


def _steady_error(tel: Telemetry, last_s: float = 1.0) -> float:
    a = tel.arrays()
    sel = (a["t"] > a["t"][-1] - last_s) & np.array([m in ("SL", "SR") for m in tel.mode])
    if not sel.any():
        return float("nan")
    return float(np.linalg.norm(np.mean(a["zmp"][sel] - a["zmp_ref"][sel], axis=0)))


def scenario2(out: pathlib.Path, seed: int = 0, robot: str = "biped") -> dict:
    """Lifting one foot: COM shifter against preview control N = 240 and 120 (Figs. 9-10)."""
    from app.paper.plots import plot_scenario2

    variants = {
        "com_shifter": ControllerConfig.default(),
        "preview_240": ControllerConfig.default().with_(com_generator="preview", preview_n=240),
        "preview_120": ControllerConfig.default().with_(com_generator="preview", preview_n=120),
    }
    sessions = {name: run_track("scenario2_lift", cfg, seed, robot) for name, cfg in variants.items()}
    runs = {name: tel for name, (_, tel) in sessions.items()}
    paper, paper_tel = run_track("scenario2_lift", ControllerConfig.paper(), seed, robot)
    metrics = {
        "time_to_lift_s": {k: (s.metrics.time_to_lift_s or [None])[0] for k, (s, _) in sessions.items()},
        "steady_state_zmp_error_m": {k: round(_steady_error(t), 4) for k, t in runs.items()},
        "paper_config": {
            "time_to_lift_s": (paper.metrics.time_to_lift_s or [None])[0],
            "fell": "SL" not in paper_tel.mode,
        },
    }
    plot_scenario2(runs, out / "scenario2_lift.png")
    return metrics


def scenario3(out: pathlib.Path, seed: int = 0, robot: str = "biped") -> dict:
    """Switching the support foot with three timings of e_DTR (Figs. 11-12)."""
    from app.paper.plots import plot_scenario3

    metrics, runs = {}, {}
    for timing in ("1.2s", "1.7s", "2.2s"):
        per = {}
        for cname, make in CONFIGS.items():
            s, tel = run_track(f"scenario3_switch_{timing}", make(), seed, robot)
            lifts = s.metrics.time_to_lift_s
            per[cname] = {
                "fell": s.metrics.fell,
                "reached_SR": "SR" in tel.mode,
                "e_DTR_to_e_TS_s": lifts[1] if len(lifts) > 1 else None,
                "e_DTR_s": round(tel.event_times("e_DTR")[0], 3) if tel.event_times("e_DTR") else None,
            }
            if cname == "default":
                runs[timing] = tel
        metrics[timing] = per
    plot_scenario3(runs, out / "scenario3_switch.png")
    return metrics


def scenario4(out: pathlib.Path, seeds: tuple[int, ...] = (0, 1, 2), robot: str = "biped") -> dict:
    """Fast swing in single support with the body rotator on and off (Figs. 13-14)."""
    from app.paper.plots import plot_scenario4

    on = ControllerConfig.default()
    off = on.with_(rotator=dataclasses.replace(on.rotator, enabled=False))
    t0, t1 = SCENARIO4_WINDOW
    metrics: dict = {}
    for axis, label in ((0, "x"), (1, "y")):
        errs: dict[str, list[np.ndarray]] = {"body_rotator_on": [], "body_rotator_off": []}
        feet: dict[str, list[np.ndarray]] = {"body_rotator_on": [], "body_rotator_off": []}
        fell = {"body_rotator_on": False, "body_rotator_off": False}
        shown = {}
        for seed in seeds:
            for name, cfg in (("body_rotator_on", on), ("body_rotator_off", off)):
                s, tel = run_track(f"scenario4_swing_{label}", cfg, seed, robot)
                a = tel.arrays()
                sel = (a["t"] >= t0) & (a["t"] <= t1)
                errs[name].append(a["zmp"][sel, axis] - a["zmp_ref"][sel, axis])
                feet[name].append(np.array([p["r"][axis] for p, k in zip(tel.soles, sel, strict=True) if k]))
                fell[name] = fell[name] or s.metrics.fell
                if seed == seeds[0]:
                    shown[name] = tel
        diffs = []
        for a, b in zip(feet["body_rotator_on"], feet["body_rotator_off"], strict=True):
            n = min(len(a), len(b))
            diffs.append(np.sqrt(np.mean((a[:n] - b[:n]) ** 2)))
        metrics[f"swing_{label}"] = {
            "zmp_error_rms_m": {k: round(float(np.sqrt(np.mean(np.concatenate(v) ** 2))), 4) for k, v in errs.items()},
            "zmp_error_p99_m": {
                k: round(float(np.percentile(np.abs(np.concatenate(v)), 99)), 4) for k, v in errs.items()
            },
            "fell": fell,
            "foot_rms_difference_m": round(float(np.mean(diffs)), 4),
            "seeds": list(seeds),
        }
        plot_scenario4(shown, axis, out / f"scenario4_swing_{label}.png")
    return metrics


SCENARIOS = {1: scenario1, 2: scenario2, 3: scenario3, 4: scenario4}


def run_scenario(n: int, out: str | pathlib.Path, robot: str = "biped") -> dict:
    """Run scenario ``n`` on ``robot``'s tracks, write its figures and ``metrics.json`` under ``out``."""
    if n not in SCENARIOS:
        raise UnknownChoiceError(f"there is no scenario {n}: choose 1, 2, 3 or 4")
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    metrics = {"scenario": n, "robot": robot, **SCENARIOS[n](out, robot=robot)}
    (out / f"scenario{n}_metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics
