"""Figures and animations of issue 11 (turning, stairs) for docs/beyond-the-paper.md:
python scripts/beyond_figures.py [turn] [square] [stairs] [gif] (all without arguments).

Every number comes from a replay of a shipped track (seed 0) in the real simulator; the
headings, heights and joint angles are the simulator's (true), not the controller's estimate.
"""

from __future__ import annotations

import math
import os
import sys

os.environ.setdefault("MUJOCO_GL", "osmesa")

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from app.paths import RECORDINGS, ROOT
from app.replay.replay import SETTLE_S, session_from_track
from app.session.loop import Session, SessionConfig
from app.sim.terrain import TERRAINS
from controller import ControllerConfig
from controller.config import BodyRotator

FIGURES = ROOT / "docs" / "figures"
HALF_L, HALF_W = BodyRotator.foot_length / 2, BodyRotator.foot_width / 2


class Log:
    """One row per control step of what the figures show."""

    def __init__(self) -> None:
        self.t, self.torso, self.com, self.level, self.mode = [], [], [], [], []
        self.sole = {"l": [], "r": []}
        self.sole_yaw = {"l": [], "r": []}
        self.ankle = {"l": [], "r": []}
        self.landings: list[tuple[float, str, np.ndarray, float, float | None]] = []  # t, side, xyz, yaw, asked

    def __call__(self, session: Session, out) -> None:
        sim, ctl = session.sim, session.controller
        self.t.append(out.t)
        self.mode.append(out.mode.value)
        self.torso.append(sim.heading(sim.imu_site))
        self.com.append(sim.com().copy())
        self.level.append(ctl.support_level.level or 0.0)
        q = sim.data.qpos[7:19]
        for side, i in (("l", 4), ("r", 10)):
            self.sole[side].append(sim.sole_position(side))
            self.sole_yaw[side].append(sim.heading(sim.sole_site[side]))
            self.ankle[side].append(float(q[i]))
        if out.event in ("e_SDL", "e_SDR"):
            side = "r" if out.event == "e_SDL" else "l"
            self.landings.append(
                (out.t, side, sim.sole_position(side), sim.heading(sim.sole_site[side]), ctl.pointer_yaw[side])
            )


def run(track: str, seed: int = 0) -> tuple[Log, dict]:
    session = session_from_track(RECORDINGS / f"{track}.mcap", SessionConfig.seeded(ControllerConfig.default(), seed))
    log = Log()
    session.listeners.append(log)
    session.run_until(session.source.duration + SETTLE_S)
    return log, session.metrics.summary()


def _save(fig, name: str) -> None:
    FIGURES.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(FIGURES / name, dpi=110)
    plt.close(fig)
    print(f"docs/figures/{name}")


def turn_figure() -> None:
    log, s = run("turn_in_place_90")
    t = np.array(log.t)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [2, 1]})
    a.plot(t, np.degrees(log.sole_yaw["l"]), color="tab:blue", label="left sole")
    a.plot(t, np.degrees(log.sole_yaw["r"]), color="tab:red", label="right sole")
    a.plot(t, np.degrees(log.torso), color="k", lw=1.2, label="torso")
    for tl, side, _, _, asked in log.landings:
        a.axvline(tl, color="0.85", lw=0.8, zorder=0)
        if asked is not None:
            a.plot(tl, math.degrees(asked), "x", color="tab:blue" if side == "l" else "tab:red", ms=7)
    a.set_xlabel("t [s]")
    a.set_ylabel("heading [deg]")
    a.set_title("turn_in_place_90: headings (x: pointer yaw at each touchdown)")
    a.legend(loc="upper left", fontsize=8)
    steps = np.arange(1, len(log.landings) + 1)
    asked = [math.degrees(x[4]) for x in log.landings]
    landed = [math.degrees(x[3]) for x in log.landings]
    b.bar(steps - 0.18, asked, 0.36, color="0.7", label="asked (pointer yaw)")
    b.bar(steps + 0.18, landed, 0.36, color=["tab:blue" if x[1] == "l" else "tab:red" for x in log.landings],
          label="landed (sole)")  # fmt: skip
    for k, y in enumerate(landed):
        b.text(k + 1.18, y + 2, f"{y:.1f}", ha="center", fontsize=7)
    b.set_xticks(steps, [f"{k}\n{x[1]}" for k, x in zip(steps, log.landings, strict=True)])
    b.set_xlabel("step (side)")
    b.set_ylabel("sole heading [deg]")
    b.set_title(f"per step; torso ends at {math.degrees(s['heading_rad']):.1f} deg")
    b.legend(fontsize=7, loc="upper left")
    _save(fig, "turn_headings.png")


def _footprint(ax, xy, yaw, color, alpha=0.35) -> None:
    c, s = math.cos(yaw), math.sin(yaw)
    corners = [(-HALF_L, -HALF_W), (HALF_L, -HALF_W), (HALF_L, HALF_W), (-HALF_L, HALF_W), (-HALF_L, -HALF_W)]
    pts = np.array([(xy[0] + c * u - s * v, xy[1] + s * u + c * v) for u, v in corners])
    ax.fill(pts[:, 0], pts[:, 1], color=color, alpha=alpha, lw=0)
    ax.plot([xy[0], xy[0] + c * HALF_L], [xy[1], xy[1] + s * HALF_L], color=color, lw=0.8)


def square_figure() -> None:
    log, s = run("walk_square")
    fig, ax = plt.subplots(figsize=(5.6, 5.6))
    for side in ("l", "r"):
        _footprint(ax, log.sole[side][0][:2], log.sole_yaw[side][0], "0.5", 0.5)
    for _, side, p, yaw, _ in log.landings:
        _footprint(ax, p[:2], yaw, "tab:blue" if side == "l" else "tab:red")
    com = np.array(log.com)
    ax.plot(com[:, 0], com[:, 1], color="k", lw=0.8, label="COM")
    end = 0.5 * (np.array(s["feet_final"]["left"][:2]) + np.array(s["feet_final"]["right"][:2]))
    ax.plot(0, 0, "o", color="tab:green", label="start (midpoint of the soles)")
    ax.plot(*end, "x", color="tab:green", ms=9, label=f"end: {100 * float(np.hypot(*end)):.1f} cm from the start")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"walk_square: {s['steps']} steps, grey = start, blue/red = landed soles")
    ax.legend(fontsize=7, loc="center")
    _save(fig, "square_path.png")


def stairs_figure() -> None:
    log, s = run("stairs")
    t = np.array(log.t)
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    com = np.array(log.com)
    h_g = ControllerConfig.default().com.h_g
    a.plot(t, com[:, 2], color="k", label="COM height (true)")
    a.plot(t, h_g + np.array(log.level), color="k", ls="--", lw=0.9, label="reference: h_g + level of (15b)")
    for side, color in (("l", "tab:blue"), ("r", "tab:red")):
        a.plot(t, np.array(log.sole[side])[:, 2] + h_g, color=color, lw=0.9, label=f"{side} sole height + h_g")
    a.set_ylabel("height [m]")
    a.set_title(f"stairs (3 x 8 cm up, 3 down): {s['steps']} steps, fell: {s['fell']}, "
                f"riser contacts: {s['sole_riser_contacts']}")  # fmt: skip
    a.legend(fontsize=7, loc="upper left")
    for side, color in (("l", "tab:blue"), ("r", "tab:red")):
        b.plot(t, log.ankle[side], color=color, lw=0.9, label=f"{side} ankle pitch")
    b.axhline(-0.9, color="0.4", ls="--", lw=0.8, label="Chan-Dubey threshold -0.9")
    b.axhline(-1.0, color="0.1", ls=":", lw=0.8, label="joint range -1.0")
    b.set_ylabel("ankle pitch [rad]")
    b.set_xlabel("t [s]")
    b.legend(fontsize=7, loc="lower left", ncol=2)
    _save(fig, "stairs_com_height.png")
    print(f"  min ankle pitch l {min(log.ankle['l']):.3f} r {min(log.ankle['r']):.3f} rad")


def gif(track: str, name: str, fps: int = 5, distance: float = 2.8) -> None:
    from PIL import Image

    from app.paper.plots import render_frames

    session = session_from_track(RECORDINGS / f"{track}.mcap", SessionConfig.seeded(ControllerConfig.default(), 0))
    times = np.arange(1, int(session.source.duration * fps) + 1) / fps
    frames = [Image.fromarray(f) for f in render_frames(session, times, size=(240, 300), distance=distance)]
    FIGURES.mkdir(parents=True, exist_ok=True)
    path = FIGURES / name
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=1000 // fps, loop=0, optimize=True)
    print(f"docs/figures/{name}: {len(frames)} frames, {path.stat().st_size / 1e6:.1f} MB")


if __name__ == "__main__":
    todo = set(sys.argv[1:]) or {"turn", "square", "stairs", "gif"}
    assert "stairs" in TERRAINS
    if "turn" in todo:
        turn_figure()
    if "square" in todo:
        square_figure()
    if "stairs" in todo:
        stairs_figure()
    if "gif" in todo:
        gif("turn_in_place_90", "turn90.gif")
        gif("stairs", "stairs.gif", fps=4, distance=3.2)
