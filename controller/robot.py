"""What the controller reads of a robot: one small typed interface, the same for every robot.

A :class:`RobotSpec` names the model file (URDF or MJCF) and, in it, the six leg joints of
each side (hip to ankle), the sole frames and rectangles with their four load cells, the hip
frames (where a leg's reach is measured from), the IMU frame, the floating-base link, the
joints outside the legs with the posture at which the robot holds them, and the nominal
stance. It carries no number of a particular robot in code: the application reads them from
the robot's description (``assets/robots/*.toml``) and hands them over as this dataclass.

:func:`build_model` loads the file into Pinocchio with a free-flyer root and adds the frames
the file lacks (``OP_FRAME``); a frame the file already has (the sites of an MJCF file) must
sit where the spec says. Pinocchio's configuration is then ``[base (7), legs left (6), legs
right (6), held joints]`` and its velocity ``[base (6), legs (12), held]``: the controller's
Jacobians take the 12 leg columns as one slice.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin

from controller.errors import ModelError

Vec3 = tuple[float, float, float]
SIDES = ("l", "r")
CELL_CORNERS = ("fl", "fr", "rl", "rr")  # front-left, front-right, rear-left, rear-right
KNEE, ANKLE_PITCH, ANKLE_ROLL = 3, 4, 5  # a leg's joints after its three hip joints


@dataclass(frozen=True)
class Frame:
    """A frame fixed to a link of the model file.

    ``name``: the frame's own name (added to the Pinocchio model when the file lacks it);
    ``parent``: the link (URDF) or body (MJCF) it is fixed to; ``xyz`` [m] and ``rpy``
    [rad] (roll, pitch, yaw about the fixed x, y, z axes, as URDF) place it in the parent's
    frame.
    """

    name: str
    parent: str
    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)

    @property
    def placement(self) -> pin.SE3:
        """The frame in its parent's frame."""
        return pin.SE3(pin.rpy.rpyToMatrix(np.array(self.rpy)), np.array(self.xyz))


@dataclass(frozen=True)
class Sole:
    """One sole: ``frame`` at the centre of its contact rectangle on the ground plane (x
    forward, z out of the ground), the rectangle's ``length`` (along x) and ``width``
    (along y) [m], and its four load ``cells`` in the order of :data:`CELL_CORNERS`."""

    frame: Frame
    length: float
    width: float
    cells: tuple[Frame, Frame, Frame, Frame]


@dataclass(frozen=True)
class Leg:
    """One leg: its six ``joints`` in chain order, three hip joints (about x, y and z in any
    order), the knee, the ankle pitch and the ankle roll (indices :data:`KNEE`,
    :data:`ANKLE_PITCH`, :data:`ANKLE_ROLL`); its ``sole``; its ``hip`` frame (fixed in the
    base: the point from which the leg's reach is measured)."""

    joints: tuple[str, str, str, str, str, str]
    sole: Sole
    hip: Frame


@dataclass(frozen=True)
class RobotSpec:
    """Everything the controller reads of a robot.

    ``model_file``: the URDF or MJCF file (``model_format``); ``package_dirs``: the folders
    in which its ``package://`` mesh URIs resolve (a folder holding the package's folder, as
    Pinocchio's ``package_dirs``; empty for a file without meshes). ``base``: the link of the
    floating base. ``left``, ``right``: the legs. ``imu``: the IMU frame (on ``base``: the
    controller takes the base attitude from it). ``held``: every joint outside the legs with
    the angle [rad] its servo holds, in the model's joint order. ``stance``: the 12 leg
    joint angles [rad] of the nominal stance (left leg, then right, each hip to ankle), a
    crouch with both soles flat on the ground and the COM between them.
    """

    model_file: pathlib.Path
    model_format: Literal["urdf", "mjcf"]
    package_dirs: tuple[pathlib.Path, ...]
    base: str
    left: Leg
    right: Leg
    imu: Frame
    held: tuple[tuple[str, float], ...]
    stance: tuple[float, ...]

    def leg(self, side: str) -> Leg:
        """The leg of side ``"l"`` or ``"r"``."""
        return self.left if side == "l" else self.right

    @property
    def leg_joints(self) -> tuple[str, ...]:
        """The 12 leg joints: left leg, then right, each hip to ankle."""
        return self.left.joints + self.right.joints

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Every actuated joint in the model's order: the legs, then the held joints."""
        return self.leg_joints + tuple(name for name, _ in self.held)

    @property
    def frames(self) -> tuple[Frame, ...]:
        """Every frame the controller reads: soles, load cells, hips, IMU."""
        out: list[Frame] = []
        for leg in (self.left, self.right):
            out += [leg.sole.frame, *leg.sole.cells, leg.hip]
        return (*out, self.imu)

    def q_nominal(self) -> np.ndarray:
        """The joint angles [rad] of the stance (legs) and the held posture, in model order."""
        return np.array(self.stance + tuple(angle for _, angle in self.held))


def load_model_file(path: pathlib.Path, model_format: str) -> pin.Model:
    """The file as Pinocchio reads it, with a free-flyer root (an MJCF file brings its own
    ``<freejoint/>``), before any frame of a spec is added."""
    if not path.is_file():
        raise ModelError(f"robot file {path} not found: check the robot description's model file")
    try:
        if model_format == "urdf":
            return pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        if model_format == "mjcf":
            return pin.buildModelFromMJCF(str(path))
    except Exception as exc:  # Pinocchio raises plain RuntimeErrors
        raise ModelError(f"Pinocchio cannot read {path}: {exc}") from exc
    raise ModelError(f"model format {model_format!r}: choose 'urdf' or 'mjcf'")


def _check_joints(model: pin.Model, spec: RobotSpec) -> None:
    if model.joints[1].shortname() != "JointModelFreeFlyer":
        raise ModelError(f"{spec.model_file}: the first joint must be a free flyer (an MJCF <freejoint/>)")
    names = tuple(model.names[2:])
    if names != spec.joint_names:
        raise ModelError(
            f"{spec.model_file}: list the leg joints first (left, right, hip to ankle), then the held "
            f"joints, in the order Pinocchio reads them: {list(names)}; the description says {list(spec.joint_names)}"
        )
    if any(model.joints[j].nq != 1 or model.joints[j].nv != 1 for j in range(2, model.njoints)):
        raise ModelError(f"{spec.model_file}: every joint but the root must have one degree of freedom")
    for leg in (spec.left, spec.right):
        kinds = [model.joints[model.getJointId(j)].shortname().removeprefix("JointModel") for j in leg.joints]
        if sorted(kinds[:3]) != ["RX", "RY", "RZ"] or kinds[3:] != ["RY", "RY", "RX"]:
            raise ModelError(
                f"{spec.model_file}: a leg is three hip joints (about x, y, z), the knee and the ankle pitch "
                f"(about y) and the ankle roll (about x); {list(leg.joints)} turn about {kinds}"
            )


def _add_frame(model: pin.Model, f: Frame) -> None:
    if not model.existFrame(f.parent, pin.BODY):
        raise ModelError(f"frame {f.name!r}: the model has no link {f.parent!r}")
    parent_id = model.getFrameId(f.parent, pin.BODY)
    parent = model.frames[parent_id]
    placement = parent.placement * f.placement  # in the parent joint's frame
    if model.existFrame(f.name):
        have = model.frames[model.getFrameId(f.name)]
        if have.parentJoint != parent.parentJoint or not have.placement.isApprox(placement, 1e-9):
            raise ModelError(
                f"the model's frame {f.name!r} is not where the description puts it "
                f"({f.parent!r}, xyz {f.xyz}, rpy {f.rpy}): make the two agree"
            )
        return
    model.addFrame(pin.Frame(f.name, parent.parentJoint, parent_id, placement, pin.OP_FRAME))


def build_model(spec: RobotSpec) -> pin.Model:
    """The Pinocchio model of ``spec``: free-flyer root, joints in the spec's order, and an
    ``OP_FRAME`` for every frame of the spec the file lacks. Raises :class:`ModelError`
    with what to change when the file and the spec disagree."""
    model = load_model_file(spec.model_file, spec.model_format)
    _check_joints(model, spec)
    base = model.getFrameId(spec.base, pin.BODY) if model.existFrame(spec.base, pin.BODY) else None
    if base is None or model.frames[base].parentJoint != 1:
        raise ModelError(f"{spec.model_file}: the floating base must be the link {spec.base!r} of the root joint")
    for f in spec.frames:
        _add_frame(model, f)
    imu = model.frames[model.getFrameId(spec.imu.name)]
    if imu.parentJoint != 1 or not np.allclose(imu.placement.rotation, np.eye(3), atol=1e-9):
        raise ModelError(
            f"the IMU frame {spec.imu.name!r} must be fixed to the floating base {spec.base!r} with its axes: "
            "the controller takes the base attitude from the IMU"
        )
    return model


def leg_velocity_slice(model: pin.Model, spec: RobotSpec) -> slice:
    """The 12 leg columns of the velocity vector, which :func:`build_model` guarantees
    contiguous, left then right, right after the base."""
    idx = [model.joints[model.getJointId(n)].idx_v for n in spec.leg_joints]
    if idx != list(range(6, 18)):
        raise ModelError(f"the leg joints must come first in the velocity vector: they are at {idx}")
    return slice(6, 18)


@dataclass(frozen=True)
class BodyDimensions:
    """The sizes of a robot that the controller's size-tied parameters follow
    (:func:`controller.config.for_robot`), measured on its Pinocchio model.

    ``mass`` [kg]; ``com_height`` [m]: the COM above the soles at the stance; ``leg_length``
    [m]: hip frame to ankle pitch axis with the leg straight; ``ankle_height`` [m]: the ankle
    pitch axis above the sole; ``sole_length``, ``sole_width`` [m]: the sole rectangle;
    ``stance_width`` [m]: between the sole centres at the stance; ``q_lower``, ``q_upper``
    [rad]: the 12 leg joints' ranges (left, then right, hip to ankle); ``hip_yaw`` [rad]: the
    smaller side of the hip yaw joints' range; ``leg_velocity`` [rad/s]: the 12 leg joints'
    velocity limits (``inf`` where the file gives none).
    """

    mass: float
    com_height: float
    leg_length: float
    ankle_height: float
    sole_length: float
    sole_width: float
    stance_width: float
    q_lower: tuple[float, ...]
    q_upper: tuple[float, ...]
    hip_yaw: float
    leg_velocity: tuple[float, ...]


def body_dimensions(model: pin.Model, spec: RobotSpec) -> BodyDimensions:
    """The :class:`BodyDimensions` of ``model`` (built by :func:`build_model` from ``spec``,
    with its true inertias: measure before adding model errors)."""
    data = model.createData()
    q = pin.neutral(model)
    q[7:] = spec.q_nominal()
    pin.framesForwardKinematics(model, data, q)
    com = pin.centerOfMass(model, data, q)
    sole = {s: data.oMf[model.getFrameId(spec.leg(s).sole.frame.name)].translation.copy() for s in SIDES}
    straight = pin.neutral(model)
    straight[7:19] = 0.0
    pin.framesForwardKinematics(model, data, straight)
    hip = data.oMf[model.getFrameId(spec.left.hip.name)].translation
    ankle_joint = model.getJointId(spec.left.joints[ANKLE_PITCH])
    ankle = data.oMi[ankle_joint].translation
    sole_straight = data.oMf[model.getFrameId(spec.left.sole.frame.name)].translation
    legs = [model.getJointId(n) for n in spec.leg_joints]
    lower = tuple(float(model.lowerPositionLimit[model.joints[j].idx_q]) for j in legs)
    upper = tuple(float(model.upperPositionLimit[model.joints[j].idx_q]) for j in legs)
    yaw = [i for i, j in enumerate(legs) if model.joints[j].shortname() == "JointModelRZ"]
    return BodyDimensions(
        mass=float(sum(i.mass for i in model.inertias)),
        com_height=float(com[2] - 0.5 * (sole["l"][2] + sole["r"][2])),
        leg_length=float(np.linalg.norm(ankle - hip)),
        ankle_height=float(ankle[2] - sole_straight[2]),
        sole_length=spec.left.sole.length,
        sole_width=spec.left.sole.width,
        stance_width=float(np.linalg.norm(sole["l"][:2] - sole["r"][:2])),
        q_lower=lower,
        q_upper=upper,
        hip_yaw=float(min(min(-lower[i], upper[i]) for i in yaw)),
        leg_velocity=tuple(float(model.velocityLimit[model.joints[j].idx_v]) for j in legs),
    )
