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

from app.paths import ROBOT_XML, ROOT
from app.recorder.state import FORMAT, FORMAT_VERSION
from app.replay.settings import config_to_dict, config_to_json
from app.session.loop import Session

# ---------------------------------------------------------------------------- metadata
_ROBOT_SHA: dict[str, str] = {}


def robot_sha256(path: pathlib.Path = ROBOT_XML) -> str:
    key = str(path)
    if key not in _ROBOT_SHA:
        _ROBOT_SHA[key] = hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()
    return _ROBOT_SHA[key]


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
    try:
        robot_file = str(ROBOT_XML.relative_to(ROOT))
    except ValueError:
        robot_file = str(ROBOT_XML)
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "start_time": now.isoformat(timespec="seconds"),
        "robot_file": robot_file,
        "robot_sha256": robot_sha256(),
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
