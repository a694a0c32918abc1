"""The paper's step-by-step teleoperation controller (Zhang & Kikuuwe), pure numpy + Pinocchio.

It reads sensors (joint angles, foot load cells, torso IMU) and pointer positions and returns
joint velocity commands for the leg servos; it never imports a simulator, a UI or a transport,
so the same code could drive real hardware.
"""

from controller.config import ControllerConfig
from controller.controller import Controller
from controller.errors import ControllerError, ModelError
from controller.modes import Mode
from controller.output import ControlOutput
from controller.sensors import SensorReading

__all__ = [
    "ControlOutput",
    "Controller",
    "ControllerConfig",
    "ControllerError",
    "Mode",
    "ModelError",
    "SensorReading",
]
