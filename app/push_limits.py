"""``biped-teleop push-limits``: the largest push the robot withstands, measured.

A push is a horizontal force on the robot's base body for a fixed ``duration`` (0.1 s),
forward, back, left or right (:mod:`app.session.pushes`). For each COM generator (the COM
shifter (37) and preview control) and each phase, the force is bisected between one the
robot withstood and one that threw it, to within ``resolution`` [N]; the table gives the
impulse ``F x duration`` [N s] withstood:

- double support: standing, pushed 1.5 s after the start, watched for ``WATCH_S`` more;
- single support: the right foot lifted 7 cm (the swing workspace of the lift_hold_right
  track), pushed 1.5 s after the lift, held 1.5 s more, lowered and watched for 1.5 s.
  Withstood: no fall, and the foot landed.

A run stops at its fall, so a bisection of ten runs takes a few seconds; the whole table
(2 generators x 2 phases x 4 directions) a few minutes on one core. The robot takes no
step by itself: beyond the double-support limit the operator must step
(:func:`app.session.capture.catching_step`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from app.errors import AppError
from app.robots import DEFAULT_ROBOT
from app.session.loop import Session, SessionConfig
from app.session.pushes import MAX_DURATION_S, MAX_FORCE_N
from app.session.sources import SampleSource
from app.tracks.builder import PAPER, Stance, TrackBuilder
from controller import ControllerConfig

DIRECTIONS = {"forward": (1.0, 0.0), "back": (-1.0, 0.0), "left": (0.0, 1.0), "right": (0.0, -1.0)}
PHASES = {"double": "double support", "single": "single support"}
GENERATORS = {"shifter": ("COM shifter", "com_shifter"), "preview": ("preview control", "preview")}  # label, config
PUSH_AT_S = 1.5  # after the start (double support) or after the lift (single support) [s]
WATCH_S = 3.0  # watched after a push in double support [s]


def push_track(phase: str, force: tuple[float, float, float], duration: float, stance: Stance = PAPER) -> TrackBuilder:
    """The track of one trial (``phase`` "double" or "single"): stand (or lift the right
    foot 7 cm x scale), push, watch (or hold, lower and watch)."""
    b, k, y = TrackBuilder(stance=stance).hold(1.0), stance.scale, stance.y("r")
    if phase == "double":
        b.hold(PUSH_AT_S).push(force, duration).hold(WATCH_S)
    else:
        b.move("r", (0.0, y, 0.07 * k), 0.25).hold(PUSH_AT_S - 0.25)
        b.push(force, duration).hold(1.5).move("r", (0.0, y, -0.03 * k), 0.5).hold(1.5)
    return b


@dataclass(frozen=True)
class Trial:
    withstood: bool
    mode_at_push: str  # the mode when the push began (single support must be SL/SR)


def trial(
    phase: str, direction: str, force: float, duration: float, cfg: SessionConfig, stance: Stance = PAPER
) -> Trial:
    """One run: whether the robot withstood ``force`` [N] for ``duration`` [s] that way."""
    ux, uy = DIRECTIONS[direction]
    b = push_track(phase, (force * ux, force * uy, 0.0), duration, stance)
    s = Session(SampleSource(b.samples, b.pushes), cfg)
    t_push = b.pushes[0].t
    while s.time < t_push - 1e-9:
        s.tick()
    mode = s.controller.mode.value
    s.run_until(b.t, stop_after_fall=0.0)
    landed = phase == "double" or s.controller.mode.value == "D"
    return Trial(not s.metrics.fell and landed, mode)


def largest_force(
    phase: str, direction: str, duration: float, cfg: SessionConfig, hi: float, resolution: float, stance: Stance
) -> tuple[float, bool, int]:
    """The largest force [N] withstood (bisection from 0, withstood, to ``hi``), whether
    ``hi`` itself was withstood (the limit is beyond), and the runs it took."""
    runs = 0

    def withstood(force: float) -> bool:
        nonlocal runs
        t = trial(phase, direction, force, duration, cfg, stance)
        runs += 1
        if phase == "single" and t.mode_at_push not in ("SL", "SR"):
            raise AppError(f"the single-support trial was in {t.mode_at_push}, not single support, at the push")
        return t.withstood

    if withstood(hi):
        return hi, True, runs
    lo = 0.0
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if withstood(mid) else (lo, mid)
    return lo, False, runs


def push_limits(
    robot: str = DEFAULT_ROBOT,
    seed: int = 0,
    duration: float = 0.1,
    max_force: float = 1000.0,
    resolution: float = 5.0,
    generators: tuple[str, ...] = tuple(GENERATORS),
    phases: tuple[str, ...] = tuple(PHASES),
    directions: tuple[str, ...] = tuple(DIRECTIONS),
    progress=None,
) -> dict:
    """The table's rows: per generator and phase, per direction the impulse withstood [N s]."""
    if not (0.0 < duration <= MAX_DURATION_S and 0.0 < max_force <= MAX_FORCE_N and resolution > 0.0):
        raise AppError(
            f"push-limits: --duration in (0, {MAX_DURATION_S:g}] s, --max-force in (0, {MAX_FORCE_N:g}] N and "
            f"--resolution > 0 N, got {duration:g} s, {max_force:g} N, {resolution:g} N"
        )
    from app.robots.sizes import robot_dimensions, size_scale

    stance = PAPER if robot == DEFAULT_ROBOT else Stance(robot_dimensions(robot).stance_width / 2, size_scale(robot))
    rows, t0, runs = [], time.perf_counter(), 0
    for gen in generators:
        label, generator = GENERATORS[gen]
        cfg = SessionConfig.seeded(ControllerConfig.default().with_(com_generator=generator), seed, "flat", robot)
        for phase in phases:
            row: dict = {"generator": label, "phase": PHASES[phase], "impulse_ns": {}, "beyond": {}}
            for d in directions:
                force, beyond, n = largest_force(phase, d, duration, cfg, max_force, resolution, stance)
                runs += n
                row["impulse_ns"][d] = round(force * duration, 2)
                row["beyond"][d] = beyond
                if progress is not None:
                    progress(f"{label}, {PHASES[phase]}, {d}: {force * duration:.1f} N s ({n} runs)")
            rows.append(row)
    return {
        "robot": robot,
        "seed": seed,
        "duration_s": duration,
        "resolution_ns": resolution * duration,
        "rows": rows,
        "runs": runs,
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def format_push_limits(r: dict) -> str:
    """The result as a Markdown table."""
    dirs = list(r["rows"][0]["impulse_ns"]) if r["rows"] else []
    lines = [
        f"Largest impulse withstood [N s] ({r['robot']}, seed {r['seed']}; a {r['duration_s']:g} s push on the "
        f"base, bisected to {r['resolution_ns']:g} N s; {r['runs']} runs, {r['wall_s']:.0f} s)",
        "",
        f"| COM generator | phase | {' | '.join(dirs)} |",
        "|---|---|" + "---|" * len(dirs),
    ]
    for row in r["rows"]:
        cells = [f"{'>' if row['beyond'][d] else ''}{row['impulse_ns'][d]:.1f}" for d in dirs]
        lines.append(f"| {row['generator']} | {row['phase']} | {' | '.join(cells)} |")
    return "\n".join(lines)
