"""Render a PNG of the robot mid-step (MUJOCO_GL=osmesa; apt-get install libosmesa6)."""

import os
import sys

os.environ.setdefault("MUJOCO_GL", "osmesa")

import mujoco
import numpy as np

from app.loop import Session
from app.paths import RECORDINGS
from app.tracks import TrackSource, read_track

out = sys.argv[1] if len(sys.argv) > 1 else "docs/robot.png"
t_at = float(sys.argv[2]) if len(sys.argv) > 2 else 3.0
s = Session(TrackSource(read_track(RECORDINGS / "walk_forward_6.mcap")))
s.run_until(t_at)
r = mujoco.Renderer(s.sim.model, 480, 640)
cam = mujoco.MjvCamera()
cam.lookat[:] = [float(s.sim.com()[0]), 0.0, 0.7]
cam.distance, cam.azimuth, cam.elevation = 2.6, 140.0, -12.0
r.update_scene(s.sim.data, cam)
img = r.render()
os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
import matplotlib.pyplot as plt  # noqa: E402

plt.imsave(out, np.asarray(img))
r.close()
print(out)
