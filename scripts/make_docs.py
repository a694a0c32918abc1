"""Regenerate the README's figures: scenario plots and the animated obstacle course (docs/)."""

import os
import pathlib
import sys

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np
from PIL import Image

from app.paper.plots import render_frames
from app.paper.scenarios import run_scenario
from app.paths import RECORDINGS, ROOT
from app.replay.replay import session_from_track
from app.session.loop import SessionConfig
from controller import ControllerConfig

DOCS = ROOT / "docs"


def course_gif(path: pathlib.Path, track: str = "scenario1_obstacle", fps: int = 8) -> None:
    s = session_from_track(RECORDINGS / f"{track}.mcap", SessionConfig.seeded(ControllerConfig.default(), 0))
    times = np.arange(1, int(s.source.duration * fps) + 1) / fps
    frames = [Image.fromarray(f) for f in render_frames(s, times, size=(240, 320), distance=2.6)]
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=1000 // fps, loop=0, optimize=True)


if __name__ == "__main__":
    DOCS.mkdir(exist_ok=True)
    for n in [int(a) for a in sys.argv[1:]] or [1, 2, 3, 4]:
        run_scenario(n, DOCS / "figures")
    course_gif(DOCS / "scenario1.gif")
    print("docs/ updated")
