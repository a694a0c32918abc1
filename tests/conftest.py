"""Test set-up: MuJoCo renders offscreen (OSMesa) when a test draws the robot."""

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")
