"""Regenerate the README's figures: scenario plots and the animated walk (docs/)."""

import os
import pathlib
import sys

os.environ.setdefault("MUJOCO_GL", "osmesa")

import mujoco
import numpy as np
from PIL import Image

from app.loop import Session
from app.paths import RECORDINGS, ROOT
from app.scenarios import run_scenario
from app.tracks import TrackSource, read_track

DOCS = ROOT / "docs"


def walk_gif(path: pathlib.Path, track: str = "walk_forward_6", fps: int = 8) -> None:
    source = TrackSource(read_track(RECORDINGS / f"{track}.mcap"))
    s = Session(source)
    r = mujoco.Renderer(s.sim.model, 240, 320)
    cam = mujoco.MjvCamera()
    frames = []
    while s.time < source.duration:
        s.run_until(s.time + 1.0 / fps)
        cam.lookat[:] = [float(s.sim.com()[0]), 0.0, 0.65]
        cam.distance, cam.azimuth, cam.elevation = 2.6, 140.0, -12.0
        r.update_scene(s.sim.data, cam)
        frames.append(Image.fromarray(np.asarray(r.render())))
    r.close()
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=1000 // fps, loop=0, optimize=True)


if __name__ == "__main__":
    DOCS.mkdir(exist_ok=True)
    for n in [int(a) for a in sys.argv[1:]] or [1, 2, 3, 4]:
        run_scenario(n, DOCS / "figures")
    walk_gif(DOCS / "walk.gif")
    print("docs/ updated")
