"""One run of a sweep: a pure function of (track, configuration, seed, robot), and its key.

The **run key** is sha256 over everything that decides a run's result:

- the track's bytes (sha256 of the file: a renamed or moved file keeps its results, an
  edited one does not),
- the configuration as written (the ``replay --config`` preset and the ``--set`` list in
  order; its name is left out, so renaming a row keeps its runs),
- the seed (None: the file's own),
- the robot's name and a sha256 over its files (``spec.robot_files``),
- the code version (:func:`code_version`): the source of every module a replay executes,
  and the versions of Python, NumPy, MuJoCo and Pinocchio.

Left out: the machine (a replay is bit for bit the same on one machine; the ``host`` column
says where each ran), the wall time, where the results go.

:func:`execute` runs on a worker: it checks that the worker's code is the client's, replays
the track exactly as ``biped-teleop replay`` does, and returns one row; an exception is a row
with its ``error``, never an exception out of the worker.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import pathlib
import platform
import shlex
import socket
import tempfile
import time
import traceback
from importlib import metadata

from app.paths import ROOT

KEY_VERSION = 1
# Packages whose code cannot change a headless replay: the live app, devices, figures, the
# paper's scenarios, and the sweep's own tables, figures and command line.
_NOT_IN_A_RUN = ("app/live/", "app/devices/", "app/figures/", "app/paper/", "app/replay/sweep/")
_SWEEP_RUN = "app/replay/sweep/run.py"  # but the row a run returns is made here


def _source_files() -> list[pathlib.Path]:
    files = []
    for pkg in ("controller", "app"):
        for f in sorted((ROOT / pkg).rglob("*.py")):
            rel = f.relative_to(ROOT).as_posix()
            if rel == _SWEEP_RUN or not rel.startswith(_NOT_IN_A_RUN):
                files.append(f)
    return files


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "unknown"


@functools.cache
def code_version() -> str:
    """16 hex digits of sha256 over the run's source files (path and bytes) and the versions
    of the libraries that compute it; the same in a checkout and in an installed wheel."""
    h = hashlib.sha256()
    for f in _source_files():
        h.update(f.relative_to(ROOT).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    libs = {"python": platform.python_version(), **{d: _version(d) for d in ("numpy", "mujoco", "pin")}}
    h.update(json.dumps(libs, sort_keys=True).encode())
    return h.hexdigest()[:16]


@functools.cache
def file_sha256(path: pathlib.Path) -> str:
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


@dataclasses.dataclass(frozen=True)
class Run:
    """What a run is: its track, configuration, seed and robot, and the versions it needs."""

    track: str  # the name in the table
    track_file: str  # the path a user gives replay
    track_sha256: str
    configuration: str
    config_key: str
    preset: str | None
    settings: tuple[str, ...]
    seed: int | None
    robot: str
    robot_sha256: str
    code_version: str

    @property
    def key(self) -> str:
        """The run key (module docstring): 64 hex digits."""
        what = {
            "v": KEY_VERSION,
            "track_sha256": self.track_sha256,
            "config": self.preset,
            "set": list(self.settings),
            "seed": self.seed,
            "robot": self.robot,
            "robot_sha256": self.robot_sha256,
            "code": self.code_version,
        }
        return hashlib.sha256(json.dumps(what, sort_keys=True).encode()).hexdigest()

    def replay_settings(self) -> list[str]:
        """The settings ``replay --seed N --set ...`` applies, in its order."""
        return ([f"seed={self.seed}"] if self.seed is not None else []) + list(self.settings)

    def command(self) -> str:
        """The ``biped-teleop replay`` command of this run (the same final state hash)."""
        args = ["biped-teleop", "replay", self.track_file]
        if self.robot != "biped":
            args += ["--robot", self.robot]
        if self.seed is not None:
            args += ["--seed", str(self.seed)]
        if self.preset is not None:
            args += ["--config", self.preset]
        for s in self.settings:
            args += ["--set", s]
        return shlex.join(args)


class OtherCodeError(RuntimeError):
    """A worker whose code version is not the client's."""


def _local_track(sha: str, data: bytes) -> pathlib.Path:
    """The track's bytes as a file on this worker (written once per content)."""
    folder = pathlib.Path(tempfile.gettempdir()) / "biped-teleop-sweep"
    folder.mkdir(exist_ok=True)
    path = folder / f"{sha}.mcap"
    if not path.is_file() or path.stat().st_size != len(data):
        tmp = folder / f"{sha}.{os.getpid()}.tmp"
        tmp.write_bytes(data)
        tmp.replace(path)
    return path


def base_row(run: Run) -> dict:
    d = dataclasses.asdict(run)
    d["settings"] = " ".join(run.settings)
    d["run_key"] = run.key
    d["command"] = run.command()
    return d


def _measured(summary: dict) -> dict:
    modes = summary.get("modes") or []
    return {
        "fell": bool(summary["fell"]),
        "fall_time_s": summary["fall_time_s"],
        "fall_reason": summary["fall_reason"],
        "steps": summary["steps"],
        "final_mode": modes[-1][1] if modes else None,
        "time_to_lift_s": list(summary["time_to_lift_s"]),
        "landing_error_m": list(summary["landing_error_m"]),
        "landing_yaw_error_rad": list(summary["landing_yaw_error_rad"]),
        "min_zmp_margin_m": summary["min_zmp_margin_m"],
        "max_zmp_error_single_support_m": summary["max_zmp_error_single_support_m"],
        "heading_rad": summary["heading_rad"],
        "swing_obstacle_contacts": summary["swing_obstacle_contacts"],
        "sole_riser_contacts": summary["sole_riser_contacts"],
        "rejected_messages": summary["rejected_messages"],
        "duration_s": summary["duration_s"],
        "final_state_sha256": summary["final_state_sha256"],
    }


def execute(run: Run, track_bytes: bytes) -> dict:
    """Replay ``run`` on this worker: the row of the table (``error`` None) or the row of
    its failure (``error`` says what happened). A worker with other code raises
    :class:`OtherCodeError`."""
    here = code_version()
    if here != run.code_version:  # the worker's fault, not the run's: raised, so the row is not cached
        raise OtherCodeError(
            f"worker {socket.gethostname()} runs other code (version {here}, the sweep's {run.code_version}): "
            "install the same project, NumPy, MuJoCo and Pinocchio on every worker"
        )
    t0, cpu0 = time.perf_counter(), time.process_time()
    row = base_row(run) | {"host": socket.gethostname(), "error": None}
    try:
        from app.replay.verify import replay_file
        from controller import ControllerConfig

        path = _local_track(run.track_sha256, track_bytes)
        controller = None
        if run.preset is not None:
            controller = ControllerConfig.paper() if run.preset == "paper" else ControllerConfig.default()
        summary = replay_file(path, settings=run.replay_settings(), controller=controller, robot=run.robot)
        row |= _measured(summary)
    except Exception as exc:  # a run that raises is a row with its error, not the end of the sweep
        last = traceback.extract_tb(exc.__traceback__)[-1]
        row["error"] = f"{type(exc).__name__}: {exc} ({pathlib.Path(last.filename).name}:{last.lineno})"
    row["wall_s"] = round(time.perf_counter() - t0, 3)
    row["cpu_s"] = round(time.process_time() - cpu0, 3)  # the wall time on a core of its own
    return row
