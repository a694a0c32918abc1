"""Robots as data: a description per robot (``assets/robots/*.toml``), the controller's part of
it (:class:`controller.robot.RobotSpec`) and the MuJoCo model built from it."""

from app.robots.description import DEFAULT_ROBOT, RobotDescription, available_robots, load_robot
from app.robots.mujoco_model import SimNames, build_mujoco

__all__ = ["DEFAULT_ROBOT", "RobotDescription", "SimNames", "available_robots", "build_mujoco", "load_robot"]
