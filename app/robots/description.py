"""A robot as data: ``assets/robots/NAME.toml`` read into frozen dataclasses.

A description holds what the robot's model file does not say: which joints are legs (six
per side, hip to ankle) and which are held still (waist, arms, head, grippers) at which
posture, the sole frames and rectangles (their four load cells sit at the corners), the
hip and IMU frames, the servos of each joint group with the reason for their gains, the
nominal stance, the sole contact and the controller's model errors. What the file does say
(joint ranges, effort and velocity limits, masses) is read from the file, never copied.

:func:`load_robot` reads and checks a shipped description (:func:`read_robot` any file);
:attr:`RobotDescription.robot` is the controller's part of it (:class:`controller.robot.RobotSpec`).
Every key of the file is read: a key the loader does not know is an error, so no field is
silently ignored.
"""

from __future__ import annotations

import functools
import math
import pathlib
import tomllib
from dataclasses import dataclass
from typing import Any

import numpy as np

from app.errors import UnknownChoiceError
from app.paths import ASSETS
from app.robots.files import RobotFileError, resolve_model_file
from controller.model import ModelErrors
from controller.robot import CELL_CORNERS, Frame, Leg, RobotSpec, Sole, load_model_file

ROBOTS_DIR = ASSETS / "robots"
DEFAULT_ROBOT = "biped"


@dataclass(frozen=True)
class Servo:
    """The servos of one joint group (one value per joint of ``joints``).

    ``command``: ``"velocity"`` for the legs (an integrated-velocity position servo plus a
    velocity damper on the same command, as the biped's) or ``"position"`` for the held
    joints. ``kp`` [N m/rad] and ``kv`` [N m s/rad]: the gains; ``armature`` [kg m^2]: the
    reflected rotor inertia added to the joint; ``damping`` [N m s/rad]: passive joint
    damping. ``reason``: why these values.
    """

    group: str
    joints: tuple[str, ...]
    command: str
    kp: tuple[float, ...]
    kv: tuple[float, ...]
    armature: tuple[float, ...]
    damping: tuple[float, ...]
    reason: str


@dataclass(frozen=True)
class JointLimits:
    """A joint's limits as the model file gives them: range ``lower``..``upper`` [rad],
    ``effort`` [N m] and ``velocity`` [rad/s] (``inf`` where the file gives none)."""

    lower: float
    upper: float
    effort: float
    velocity: float


@dataclass(frozen=True)
class SoleContact:
    """The sole boxes that alone touch the ground: ``thickness`` [m] (the box rises from
    the sole plane), MuJoCo's ``solref`` (time constant [s], damping ratio), ``solimp``
    (dmin, dmax, width [m]) and ``friction`` (sliding, torsional [m], rolling [m]).
    ``priority``: MuJoCo's geom priority (0: the sole's values are mixed with the floor's,
    as MuJoCo mixes any two geoms'; 1: the sole's own values alone, the floor's priority
    being 0)."""

    thickness: float
    solref: tuple[float, float]
    solimp: tuple[float, float, float]
    friction: tuple[float, float, float]
    reason: str
    priority: int = 0


@dataclass(frozen=True)
class Stance:
    """What the nominal stance was solved for: the COM ``com_height`` [m] above the ground
    and the distance ``width`` [m] between the sole centres (the angles are in
    :attr:`RobotSpec.stance`); ``method`` says how it was found."""

    com_height: float
    width: float
    method: str


@dataclass(frozen=True)
class RobotDescription:
    """One robot: its ``name`` (the TOML file's), ``title``, the file it was read from
    (``source``), the controller's part (``robot``), the servos per joint group, the model
    file's joint limits, the sole contact, the stance targets and the model errors."""

    name: str
    title: str
    source: pathlib.Path
    robot: RobotSpec
    servos: tuple[Servo, ...]
    limits: dict[str, JointLimits]
    contact: SoleContact
    stance: Stance
    errors: ModelErrors

    @property
    def groups(self) -> dict[str, tuple[str, ...]]:
        """Joint group name (``legs``, ``waist``, ``arms``, ...) -> its joints."""
        return {s.group: s.joints for s in self.servos}

    def servo_of(self, joint: str) -> tuple[Servo, int]:
        """The servo group of ``joint`` and the joint's index in it."""
        for s in self.servos:
            if joint in s.joints:
                return s, s.joints.index(joint)
        raise KeyError(joint)


class RobotDescriptionError(RobotFileError):
    """A robot description is malformed; the message names the file and the key."""


_REQUIRED = object()


class _Table:
    """A TOML table read key by key; :meth:`done` fails on a key that was never read."""

    def __init__(self, data: Any, where: str) -> None:
        if not isinstance(data, dict):
            raise RobotDescriptionError(f"{where}: expected a table")
        self.data, self.where, self.seen = data, where, set()

    def take(self, key: str, kind: type | tuple[type, ...], default: Any = _REQUIRED) -> Any:
        if key not in self.data:
            if default is _REQUIRED:
                raise RobotDescriptionError(f"{self.where}: the key {key!r} is missing")
            return default
        self.seen.add(key)
        value = self.data[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind):
            raise RobotDescriptionError(f"{self.where}.{key}: expected {kind}, got {value!r}")
        return value

    def table(self, key: str) -> _Table:
        return _Table(self.take(key, dict), f"{self.where}.{key}")

    def floats(self, key: str, n: int, default: Any = _REQUIRED) -> tuple[float, ...]:
        value = self.take(key, list, default)
        if len(value) != n or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in value):
            raise RobotDescriptionError(f"{self.where}.{key}: expected {n} numbers, got {value!r}")
        return tuple(float(x) for x in value)

    def names(self, key: str) -> tuple[str, ...]:
        value = self.take(key, list)
        if not value or not all(isinstance(x, str) for x in value):
            raise RobotDescriptionError(f"{self.where}.{key}: expected a list of joint names")
        return tuple(value)

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.seen)
        if unknown:
            raise RobotDescriptionError(f"{self.where}: unknown keys {unknown} (a typo?)")


def _frame(t: _Table, name: str) -> Frame:
    f = Frame(name, t.take("parent", str), t.floats("xyz", 3, [0, 0, 0]), t.floats("rpy", 3, [0, 0, 0]))
    t.done()
    return f


def _per_joint(t: _Table, key: str, n: int, repeat: int = 1) -> tuple[float, ...]:
    """A servo value: one number for every joint, or a list of ``n`` (repeated ``repeat`` times)."""
    value = t.take(key, (int, float, list))
    values = t.floats(key, n) if isinstance(value, list) else (float(value),) * n
    if any(not math.isfinite(v) or v < 0.0 for v in values):
        raise RobotDescriptionError(f"{t.where}.{key}: the values must be finite and not negative")
    return values * repeat


def _servo(t: _Table, group: str, joints: tuple[str, ...], command: str, n: int, repeat: int = 1) -> Servo:
    s = Servo(
        group,
        joints,
        command,
        kp=_per_joint(t, "kp", n, repeat),
        kv=_per_joint(t, "kv", n, repeat),
        armature=_per_joint(t, "armature", n, repeat),
        damping=_per_joint(t, "damping", n, repeat),
        reason=t.take("reason", str),
    )
    t.done()
    return s


def _sole(t: _Table, side: str, length: float, width: float) -> Sole:
    frame = _frame(t, f"{side}_sole")
    R = np.array(frame.placement.rotation)
    cells = []
    for corner in CELL_CORNERS:
        sx = 1.0 if corner[0] == "f" else -1.0
        sy = 1.0 if corner[1] == "l" else -1.0
        xyz = np.array(frame.xyz) + R @ np.array([sx * length / 2, sy * width / 2, 0.0])
        cells.append(Frame(f"{side}_cell_{corner}", frame.parent, tuple(float(x) for x in xyz), frame.rpy))
    return Sole(frame, length, width, tuple(cells))  # type: ignore[arg-type]


def _positive(t: _Table, key: str) -> float:
    v = t.take(key, float)
    if not (math.isfinite(v) and v > 0.0):
        raise RobotDescriptionError(f"{t.where}.{key}: expected a positive length, got {v}")
    return v


def _limits(raw: Any) -> dict[str, JointLimits]:
    """Every joint's limits as Pinocchio read them from the file (URDF ``<limit>``, MJCF
    ``range`` and ``actuatorfrcrange``)."""
    out = {}
    for j in range(2, raw.njoints):
        iq, iv = raw.joints[j].idx_q, raw.joints[j].idx_v
        out[raw.names[j]] = JointLimits(
            float(raw.lowerPositionLimit[iq]),
            float(raw.upperPositionLimit[iq]),
            float(raw.effortLimit[iv]),
            float(raw.velocityLimit[iv]),
        )
    return out


def _joints(top: _Table, where: str, joints: tuple[str, ...]) -> tuple[dict[str, tuple[str, ...]], list[Servo]]:
    """The legs (per side) and the servos of every joint group, the legs' first."""
    legs = top.table("legs")
    leg_joints = {side: legs.names(key) for side, key in (("l", "left"), ("r", "right"))}
    if any(len(names) != 6 for names in leg_joints.values()):
        raise RobotDescriptionError(f"{where}: legs.left and legs.right: six joints per leg, hip to ankle")
    if joints[:12] != leg_joints["l"] + leg_joints["r"]:
        raise RobotDescriptionError(
            f"{where}: the model file does not list the leg joints first (left, then right, hip to ankle): "
            f"its joints are {list(joints)}"
        )
    servos = [_servo(legs.table("servo"), "legs", joints[:12], "velocity", 6, repeat=2)]
    legs.done()
    held = top.table("held")
    for group in list(held.data):
        t = held.table(group)
        group_joints = t.names("joints")
        servos.append(_servo(t, group, group_joints, "position", len(group_joints)))
    held.done()
    grouped = [j for s in servos[1:] for j in s.joints]
    if sorted(grouped) != sorted(joints[12:]):
        raise RobotDescriptionError(
            f"{where}: every joint outside the legs must be in exactly one [held.*] group; "
            f"the file's are {list(joints[12:])}, the groups list {grouped}"
        )
    return leg_joints, servos


def _soles(top: _Table) -> tuple[dict[str, Sole], SoleContact]:
    soles = top.table("soles")
    length, width = _positive(soles, "length"), _positive(soles, "width")
    sole = {side: _sole(soles.table(key), side, length, width) for side, key in (("l", "left"), ("r", "right"))}
    c = soles.table("contact")
    contact = SoleContact(
        _positive(c, "thickness"), c.floats("solref", 2), c.floats("solimp", 3), c.floats("friction", 3),
        c.take("reason", str), c.take("priority", int, 0),
    )  # fmt: skip
    if contact.priority not in (0, 1):
        raise RobotDescriptionError(f"{c.where}.priority: choose 0 (mixed with the floor's) or 1 (the sole's own)")
    c.done()
    soles.done()
    return sole, contact


def _stance(top: _Table, legs: tuple[str, ...]) -> tuple[Stance, tuple[float, ...]]:
    st = top.table("stance")
    stance = Stance(_positive(st, "com_height"), _positive(st, "width"), st.take("method", str))
    angles_t = st.table("joints")
    angles = tuple(angles_t.take(j, float) for j in legs)
    angles_t.done()
    st.done()
    return stance, angles


def _parse(name: str, path: pathlib.Path, data: dict[str, Any]) -> RobotDescription:
    top = _Table(data, path.name)
    title = top.take("title", str)
    model = top.table("model")
    model_format = model.take("format", str)
    model_file, package_dirs = resolve_model_file(model.take("file", str), model.take("distribution", str, None))
    base = model.take("base", str)
    model.done()
    raw = load_model_file(model_file, model_format)
    joints = tuple(raw.names[2:])

    leg_joints, servos = _joints(top, path.name, joints)
    posture_t = top.table("posture")
    posture = {j: posture_t.take(j, float, 0.0) for j in joints[12:]}
    posture_t.done()
    sole, contact = _soles(top)
    hips = top.table("hips")
    hip = {side: _frame(hips.table(key), f"{side}_hip") for side, key in (("l", "left"), ("r", "right"))}
    hips.done()
    imu = _frame(top.table("imu"), "imu")
    stance, angles = _stance(top, joints[:12])
    me = top.table("model_errors")
    errors = ModelErrors(me.take("seed", int), me.take("mass", float), me.take("com", float))
    me.done()
    top.done()

    robot = RobotSpec(
        model_file=model_file,
        model_format=model_format,  # type: ignore[arg-type]  # load_model_file refused any other
        package_dirs=package_dirs,
        base=base,
        left=Leg(leg_joints["l"], sole["l"], hip["l"]),  # type: ignore[arg-type]  # six, checked
        right=Leg(leg_joints["r"], sole["r"], hip["r"]),  # type: ignore[arg-type]
        imu=imu,
        held=tuple((j, posture[j]) for j in joints[12:]),
        stance=angles,
    )
    return RobotDescription(name, title, path, robot, tuple(servos), _limits(raw), contact, stance, errors)


def available_robots() -> tuple[str, ...]:
    """The names of the shipped descriptions (``assets/robots/*.toml``)."""
    return tuple(sorted(p.stem for p in ROBOTS_DIR.glob("*.toml")))


def read_robot(path: pathlib.Path) -> RobotDescription:
    """The description in the TOML file ``path`` (named after the file), read and checked."""
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise RobotDescriptionError(f"{path}: not valid TOML: {exc}") from exc
    return _parse(path.stem, path, data)


@functools.cache
def load_robot(name: str = DEFAULT_ROBOT) -> RobotDescription:
    """The shipped description ``assets/robots/NAME.toml`` (cached: it is immutable)."""
    path = ROBOTS_DIR / f"{name}.toml"
    if not path.is_file():
        raise UnknownChoiceError(f"unknown robot {name!r}: choose one of {list(available_robots())}")
    return read_robot(path)
