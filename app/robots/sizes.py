"""A shipped robot's sizes, measured once: its :class:`~controller.robot.BodyDimensions` and
the scale of the tracks and terrains written for the paper's robot (its leg against that
robot's 0.80 m)."""

from __future__ import annotations

import functools

from app.robots.description import load_robot
from controller.robot import BodyDimensions, body_dimensions, build_model

PAPER_LEG_M = 0.80  # the paper's robot's leg, hip to ankle: tracks and terrains are written for it


@functools.cache
def robot_dimensions(name: str) -> BodyDimensions:
    """The :class:`BodyDimensions` of the shipped robot ``name`` (measured on its model)."""
    spec = load_robot(name).robot
    return body_dimensions(build_model(spec), spec)


def size_scale(name: str) -> float:
    """How much larger than the paper's robot the robot ``name`` is (leg against leg, to six
    digits: the paper's own robot is exactly 1)."""
    return round(robot_dimensions(name).leg_length / PAPER_LEG_M, 6)
