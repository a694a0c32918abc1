"""What a recording says about where it came from: robot file hash, configuration, versions,
file name."""

from __future__ import annotations

import datetime
import hashlib
import json
import pathlib
import platform
from importlib import metadata as importlib_metadata

import numpy as np

from app.paths import ROOT
from app.recorder.state import FORMAT, FORMAT_VERSION
from app.replay.settings import config_to_dict, config_to_json
from app.robots import DEFAULT_ROBOT, load_robot
from app.session.loop import Session

# ---------------------------------------------------------------------------- metadata
_ROBOT_SHA: dict[str, str] = {}


def robot_sha256(robot: str = DEFAULT_ROBOT) -> str:
    """Digest of the robot's model file and its description (``assets/robots/NAME.toml``):
    a recording replays on the robot it was made with."""
    if robot not in _ROBOT_SHA:
        desc = load_robot(robot)
        h = hashlib.sha256(desc.robot.model_file.read_bytes())
        h.update(desc.source.read_bytes())
        _ROBOT_SHA[robot] = h.hexdigest()
    return _ROBOT_SHA[robot]


def legacy_robot_sha256(robot: str = DEFAULT_ROBOT) -> str:
    """The digest format 1 recordings hold: the model file alone (``assets/biped.xml``)."""
    return hashlib.sha256(load_robot(robot).robot.model_file.read_bytes()).hexdigest()


def _relative(path: pathlib.Path) -> str:
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return str(path)


def _version(dist: str) -> str:
    try:
        return importlib_metadata.version(dist)
    except importlib_metadata.PackageNotFoundError:
        return "unknown"


def _git_commit() -> str:
    """The project's checked-out commit, read from .git without running git ('' if none)."""
    try:
        git = ROOT / ".git"
        if git.is_file():  # a worktree: "gitdir: PATH"
            git = pathlib.Path(git.read_text().split(":", 1)[1].strip())
        head = (git / "HEAD").read_text().strip()
        if not head.startswith("ref:"):
            return head
        ref = head.split(" ", 1)[1]
        for base in (git, git / "commondir"):
            if base.name == "commondir" and base.is_file():
                base = (git / base.read_text().strip()).resolve()
            f = base / ref
            if f.is_file():
                return f.read_text().strip()
        packed = (git / "packed-refs") if (git / "packed-refs").is_file() else None
        if packed is not None:
            for line in packed.read_text().splitlines():
                if line.endswith(" " + ref):
                    return line.split(" ", 1)[0]
    except (OSError, IndexError):
        pass
    return ""


def versions() -> dict[str, str]:
    return {
        "python": platform.python_version(),
        "biped-teleop": _version("biped-teleop"),
        "numpy": np.__version__,
        "mujoco": _version("mujoco"),
        "pin": _version("pin"),
        "mcap": _version("mcap"),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "git_commit": _git_commit(),
    }


def recording_metadata(session: Session, note: str = "") -> dict[str, str]:
    cfg = session.cfg
    now = datetime.datetime.now(datetime.UTC)
    desc = session.description
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "start_time": now.isoformat(timespec="seconds"),
        "robot": cfg.robot,
        "robot_file": _relative(desc.robot.model_file),
        "robot_description": _relative(desc.source),
        "robot_sha256": robot_sha256(cfg.robot),
        "session_config": config_to_json(cfg),
        "controller_config": json.dumps(config_to_dict(cfg.controller), sort_keys=True),
        "terrain": cfg.sim.terrain or "flat",
        "sim_seed": str(cfg.sim.seed),
        "model_errors": "off" if cfg.model_errors.seed is None else "on",
        "model_error_seed": str(cfg.model_errors.seed),
        "control_dt_s": repr(session.controller.cfg.dt),
        "physics_dt_s": repr(float(session.sim.model.opt.timestep)),
        "versions": json.dumps(versions(), sort_keys=True),
        "note": note,
    }


def default_path(folder: str | pathlib.Path = "recordings", when: datetime.datetime | None = None) -> pathlib.Path:
    """``folder/session-YYYYmmdd-HHMMSS.mcap`` (``-2``, ``-3``... if that name is taken)."""
    when = when or datetime.datetime.now()
    folder = pathlib.Path(folder)
    stem = f"session-{when:%Y%m%d-%H%M%S}"
    path, k = folder / f"{stem}.mcap", 1
    while path.exists():
        k += 1
        path = folder / f"{stem}-{k}.mcap"
    return path
