"""Recording a session to MCAP: applied pointers, raw input, robot state, metadata.

A :class:`Recorder` is an observer of ``(session, ControlOutput)``: attach it to
``session.listeners`` (headless) or to the live loop's ``observers`` (it runs on the loop
thread). It writes one MCAP file:

- ``/pointer/left``, ``/pointer/right``: the pointer positions as the controller applied them
  (after validation and workspace clamping), one message whenever one changes, with
  ``log_time`` = that tick's simulation time. This is a pointer track in the documented form,
  so :class:`~app.session.sources.SampleSource` replays it exactly.
- ``/pointer/raw``: what the sources sent, accepted or not, with the reason of a refusal
  (:meth:`Recorder.raw`, called by the live app from any thread).
- ``/state``: the robot at the control rate (:func:`state_schema` lists the fields).
- ``/log``: events, falls and refusals as ``foxglove.Log`` (Foxglove's Log panel).
- metadata ``recording`` (robot file hash, the whole :class:`SessionConfig` as JSON, terrain,
  seeds, versions, start time), ``track`` (terrain, as shipped tracks have) and, when the
  file is closed properly, ``end`` (ticks, final state hash).

A recording starts at a session start (simulation time 0, before the first tick): a replay
rebuilds the same session from the metadata and re-applies the pointers, so it reproduces the
run bit for bit. Chunks are flushed at least every ``flush_s`` seconds of wall clock, so a
killed process leaves a file that replays up to its last chunk. Any write error (full disk,
removed folder) stops the recorder with a :class:`RecordingError` in :attr:`Recorder.error`;
the session goes on.
"""

from __future__ import annotations

import atexit
import collections
import contextlib
import datetime
import hashlib
import json
import logging
import pathlib
import platform
import threading
import time
import weakref
from collections.abc import Callable
from importlib import metadata as importlib_metadata
from typing import Any

import numpy as np
from mcap.writer import CompressionType, Writer

from app.errors import AppError
from app.paths import ROBOT_XML, ROOT
from app.recording.settings import config_to_dict, config_to_json
from app.session.loop import SOLE_CONTACT_N, Session
from app.session.metrics import convex_hull
from app.session.pointers import CHANNEL, POINTER_SCHEMA, SIDE_NAME
from controller.controller import ControlOutput
from controller.model import ARM_JOINT_NAMES, CELL_NAMES, LEG_JOINT_NAMES

log = logging.getLogger("biped.recording")

FORMAT = "biped-teleop recording"
FORMAT_VERSION = "1"
STATE_TOPIC = "/state"
RAW_TOPIC = "/pointer/raw"
LOG_TOPIC = "/log"
SCENE_TOPIC = "/scene"
SCENE_EVERY = 10  # ticks between two /scene messages (20 Hz at 5 ms)
JOINT_NAMES = (*LEG_JOINT_NAMES, *ARM_JOINT_NAMES)
CHECKPOINT_TICKS = 200  # a full-state hash in /state once a simulated second (at 5 ms)
RAW_MAX_CHARS = 1024  # a raw message longer than this is cut (the refusal says why anyway)


class RecordingError(AppError):
    """A recording cannot be written (unwritable folder, full disk); the session goes on."""


# ---------------------------------------------------------------------------- /state layout
# (field, components, description): every float of /state, in the order they are gathered.
STATE_VECTORS: tuple[tuple[str, tuple[str, ...], str], ...] = (
    ("zmp", ("x", "y"), "measured ZMP from the load cells, as the controller sees it [m]"),
    ("zmp_ref", ("x", "y"), "reference ZMP r_ref [m]"),
    ("ct_zmp", ("x", "y"), "cart-table ZMP of the COM shifter's command [m]"),
    ("com", ("x", "y", "z"), "estimated centre of mass [m]"),
    ("com_vel", ("x", "y", "z"), "COM velocity the controller uses [m/s]"),
    ("l_gd", ("x", "y"), "body rotator's desired angular momentum L_Gd (roll, pitch) [kg m^2/s]"),
    ("swing_ref", ("x", "y", "z"), "clamped swing-sole target [m]"),
    ("foot_l", ("x", "y", "z"), "true left sole centre [m]"),
    ("foot_r", ("x", "y", "z"), "true right sole centre [m]"),
    ("torso_pos", ("x", "y", "z"), "true torso (floating base) position [m]"),
    ("torso", ("x", "y", "z", "w"), "true torso attitude, quaternion"),
    ("support", ("x_min", "x_max", "y_min", "y_max"), "extents of the support polygon (cells of the loaded soles) [m]"),
    ("cells_l", CELL_NAMES, "left load cells, noise-free (front-left, front-right, rear-left, rear-right) [N]"),
    ("cells_r", CELL_NAMES, "right load cells, noise-free [N]"),
    ("joints", JOINT_NAMES, "joint angles [rad]"),
)


def _vector_schema(components: tuple[str, ...], description: str) -> dict:
    return {
        "type": "object",
        "description": description,
        "properties": {c: {"type": "number"} for c in components},
        "required": list(components),
    }


def state_schema() -> dict:
    props: dict[str, Any] = {
        "t": {"type": "number", "description": "simulation time [s]"},
        "tick": {"type": "integer", "description": "control tick since the session start"},
        "mode": {"type": "string", "enum": ["D", "TL", "TR", "SL", "SR"], "description": "mode of Fig. 4"},
        "event": {"type": ["string", "null"], "description": "event of this tick (e_DTL, e_TS, e_SDL, ...)"},
        "status": {"type": "string", "description": "the controller's status line"},
        "fell": {"type": "boolean"},
        "clamped": {"type": "boolean", "description": "the swing target was clamped to the reach"},
        "loaded_l": {"type": "boolean", "description": "the left sole carries weight (> 20 N)"},
        "loaded_r": {"type": "boolean"},
        "r_lift": {"type": "number", "description": "e_TS radius [m]"},
        "state_sha256": {"type": "string", "description": "hash of the full physical state, once a second"},
    }
    for name, comps, desc in STATE_VECTORS:
        props[name] = _vector_schema(comps, desc)
    required = [k for k in props if k != "state_sha256"]
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "biped_teleop.State",
        "description": "The robot at one control tick (world frame: x forward, y left, z up).",
        "type": "object",
        "properties": props,
        "required": required,
    }


RAW_SCHEMA: dict = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "biped_teleop.RawPointer",
    "description": "A pointer message as a source sent it, before validation, and what became of it.",
    "type": "object",
    "properties": {
        "side": {"type": "string", "enum": ["left", "right"]},
        "source": {"type": "string", "description": "producer: browser, device:NAME, ..."},
        "accepted": {"type": "boolean"},
        "reason": {"type": ["string", "null"], "description": "why it was refused or clamped"},
        "raw": {"type": "string", "description": "the message as received (cut to 1024 characters)"},
        "wall_s": {"type": "number", "description": "wall-clock seconds since the recording started"},
    },
    "required": ["side", "source", "accepted", "raw"],
}

LOG_SCHEMA: dict = {  # the fields of Foxglove's well-known foxglove.Log that we fill
    "title": "foxglove.Log",
    "description": "A log message",
    "type": "object",
    "properties": {
        "timestamp": {
            "type": "object",
            "title": "time",
            "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}},
        },
        "level": {"type": "integer", "description": "1 debug, 2 info, 3 warning, 4 error, 5 fatal"},
        "message": {"type": "string"},
        "name": {"type": "string"},
        "file": {"type": "string"},
        "line": {"type": "integer", "minimum": 0},
    },
    "required": ["timestamp", "level", "message", "name", "file", "line"],
}


def _obj(props: dict, title: str = "") -> dict:
    out = {"type": "object", "properties": props, "required": list(props)}
    return {"title": title, **out} if title else out


_NUM = {"type": "number"}
_VEC3 = _obj({"x": _NUM, "y": _NUM, "z": _NUM}, "foxglove.Vector3")
_QUAT = _obj({"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM}, "foxglove.Quaternion")
_COLOR = _obj({"r": _NUM, "g": _NUM, "b": _NUM, "a": _NUM}, "foxglove.Color")
_POSE = _obj({"position": _VEC3, "orientation": _QUAT}, "foxglove.Pose")
_TIME = {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}}
_SHAPE = _obj({"pose": _POSE, "size": _VEC3, "color": _COLOR})
_LINE = _obj(
    {
        "type": {"type": "integer", "description": "0 line strip, 1 line loop, 2 line list"},
        "pose": _POSE,
        "thickness": _NUM,
        "scale_invariant": {"type": "boolean"},
        "points": {"type": "array", "items": _VEC3},
        "color": _COLOR,
        "colors": {"type": "array", "items": _COLOR},
        "indices": {"type": "array", "items": {"type": "integer"}},
    },
    "foxglove.LinePrimitive",
)
_ANY_ARRAY = {"type": "array", "items": {"type": "object"}}
SCENE_SCHEMA: dict = {  # the parts of Foxglove's well-known foxglove.SceneUpdate that we fill
    **_obj(
        {
            "deletions": _ANY_ARRAY,
            "entities": {
                "type": "array",
                "items": _obj(
                    {
                        "timestamp": _TIME,
                        "frame_id": {"type": "string"},
                        "id": {"type": "string"},
                        "lifetime": _TIME,
                        "frame_locked": {"type": "boolean"},
                        "metadata": _ANY_ARRAY,
                        "arrows": _ANY_ARRAY,
                        "cubes": {"type": "array", "items": _SHAPE},
                        "spheres": {"type": "array", "items": _SHAPE},
                        "cylinders": _ANY_ARRAY,
                        "lines": {"type": "array", "items": _LINE},
                        "triangles": _ANY_ARRAY,
                        "texts": _ANY_ARRAY,
                        "models": _ANY_ARRAY,
                    },
                    "foxglove.SceneEntity",
                ),
            },
        },
        "foxglove.SceneUpdate",
    ),
    "description": "Torso, soles, COM, ZMP, pointers and support polygon for the 3D panel",
}


def _state_template() -> str:
    parts = []
    for name, comps, _ in STATE_VECTORS:
        parts.append(f'"{name}":{{' + ",".join(f'"{c}":%.6f' for c in comps) + "}")
    return ",".join(parts)


_TF = ("false", "true")
_HEAD = sum(len(c) for name, c, _ in STATE_VECTORS[: [n for n, _, _ in STATE_VECTORS].index("torso")])


class StateEncoder:
    """The ``/state`` message of one tick, in two halves: :meth:`snapshot` copies the numbers
    on the loop thread (a few microseconds), :meth:`format` makes the JSON bytes anywhere
    later (positions to the micrometre). The replay's ``--verify`` uses the same encoder, so
    it compares like with like."""

    def __init__(self, session: Session) -> None:
        sim = session.sim
        self._sites = np.array([sim.sole_site["l"], sim.sole_site["r"]])
        self._q_adr = sim.q_adr
        self._torso = 1  # the floating base body
        a, b = sim.sole_half  # the rigid sole plate on four equal cells (app.sim.simulation)
        self._cell_x = (1 / (4 * a), 1 / (4 * a), -1 / (4 * a), -1 / (4 * a))
        self._cell_y = (1 / (4 * b), -1 / (4 * b), 1 / (4 * b), -1 / (4 * b))
        self._full_scale = sim.cfg.cell_full_scale
        self._sole_half = sim.sole_half
        self._offsets: dict[str, int] = {}
        k = 0
        for name, comps, _ in STATE_VECTORS[: [n for n, _, _ in STATE_VECTORS].index("support")]:
            self._offsets[name] = k
            k += len(comps)
        self._offsets["_wrench"] = k  # after the quaternion: wrenches (6), cell positions (16), joints
        self._offsets["_cells"] = k + 6
        self._template = _state_template()
        self._status: tuple[str, str] = ("", '""')
        self.tick = 0

    def snapshot(self, session: Session, out: ControlOutput) -> tuple:
        """The numbers of this tick (plain copies, safe to format on another thread)."""
        sim = session.sim
        d = sim.data
        wl, wr = sim.mean_wrench("l"), sim.mean_wrench("r")
        vals = np.concatenate(
            (
                out.zmp,
                out.zmp_ref,
                out.ct_zmp,
                out.com,
                out.com_vel,
                out.l_gd,
                out.swing_ref,
                d.site_xpos[self._sites].ravel(),
                d.xpos[self._torso],
                d.xquat[self._torso],
                wl,
                wr,
                sim.cell_xy(("l", "r")).ravel(),
                d.qpos[self._q_adr],
            )
        )
        sha = sim.state_sha256()  # printed once a second; the last one ends the file
        snap = (self.tick, out.t, out.mode.value, out.event, out.status, out.fell, out.clamped, out.r_lift, vals, sha)
        self.tick += 1
        return snap

    def format(self, snap: tuple) -> bytes:
        tick, t, mode, event, status, fell, clamped, r_lift, vals, sha = snap
        v = vals.tolist()
        if not np.isfinite(vals).all():
            v = np.nan_to_num(vals, nan=0.0, posinf=1e300, neginf=-1e300).tolist()
        h = _HEAD  # zmp ... foot_r, then the quaternion (w, x, y, z), wrenches, cell positions, joints
        head = v[:h]
        w, x, y, z = v[h : h + 4]
        fl, ml, myl, fr, mr, myr = v[h + 4 : h + 10]
        cells = v[h + 10 : h + 26]
        q = v[h + 26 :]
        loaded_l, loaded_r = fl > SOLE_CONTACT_N, fr > SOLE_CONTACT_N
        pts = cells if loaded_l == loaded_r else cells[:8] if loaded_l else cells[8:]
        xs, ys = pts[0::2], pts[1::2]
        fs, cx, cy = self._full_scale, self._cell_x, self._cell_y
        c_l = [min(fs, max(-fs, 0.25 * fl - myl * cx[i] + ml * cy[i])) for i in range(4)]
        c_r = [min(fs, max(-fs, 0.25 * fr - myr * cx[i] + mr * cy[i])) for i in range(4)]
        body = self._template % (*head, x, y, z, w, min(xs), max(xs), min(ys), max(ys), *c_l, *c_r, *q)
        last, status_json = self._status
        if status != last:
            status_json = json.dumps(status)
            self._status = (status, status_json)
        ev = "null" if event is None else f'"{event}"'
        text = (
            f'{{"t":{t:.6f},"tick":{tick},"mode":"{mode}","event":{ev},"status":{status_json},'
            f'"fell":{_TF[fell]},"clamped":{_TF[clamped]},"loaded_l":{_TF[loaded_l]},"loaded_r":{_TF[loaded_r]},'
            f'"r_lift":{r_lift:.6f},{body}' + (f',"state_sha256":"{sha}"}}' if tick % CHECKPOINT_TICKS == 0 else "}")
        )
        return text.encode()

    def encode(self, session: Session, out: ControlOutput) -> bytes:
        return self.format(self.snapshot(session, out))

    def scene(self, snap: tuple, pointers: dict[str, list[float] | None]) -> bytes:
        """A ``foxglove.SceneUpdate`` of this tick for Foxglove's 3D panel (frame "world"):
        torso, soles, COM and its ground projection, measured and reference ZMP, pointers,
        support polygon."""
        _, t, *_rest, vals, _sha = snap
        v = np.nan_to_num(vals).tolist()
        sec, nsec = divmod(round(t * 1e9), 1_000_000_000)
        ident = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}

        def vec(x: float, y: float, z: float) -> dict:
            return {"x": round(x, 4), "y": round(y, 4), "z": round(z, 4)}

        def rgba(r: float, g: float, b: float, a: float = 1.0) -> dict:
            return {"r": r, "g": g, "b": b, "a": a}

        def sphere(p: tuple, d: float, colour: dict) -> dict:
            return {"pose": {"position": vec(*p), "orientation": ident}, "size": vec(d, d, d), "color": colour}

        o = self._offsets
        zmp, zref, com = v[o["zmp"] : o["zmp"] + 2], v[o["zmp_ref"] : o["zmp_ref"] + 2], v[o["com"] : o["com"] + 3]
        tp, tq = v[o["torso_pos"] : o["torso_pos"] + 3], v[o["torso"] : o["torso"] + 4]
        a, b = self._sole_half
        quat = {k: round(c, 5) for k, c in zip("wxyz", tq, strict=True)}
        cubes = [
            {
                "pose": {"position": vec(*tp), "orientation": quat},
                "size": vec(0.12, 0.2, 0.25),
                "color": rgba(0.6, 0.6, 0.65, 0.6),
            }
        ]
        for side, colour in (("foot_l", rgba(0.2, 0.4, 0.9, 0.8)), ("foot_r", rgba(0.9, 0.3, 0.2, 0.8))):
            x, y, z = v[o[side] : o[side] + 3]
            cubes.append({"pose": {"position": vec(x, y, z + 0.005), "orientation": ident},
                          "size": vec(2 * a, 2 * b, 0.01), "color": colour})  # fmt: skip
        spheres = [
            sphere((com[0], com[1], com[2]), 0.05, rgba(1.0, 0.55, 0.0)),
            sphere((com[0], com[1], 0.0), 0.02, rgba(1.0, 0.55, 0.0, 0.6)),
            sphere((zmp[0], zmp[1], 0.0), 0.03, rgba(0.1, 0.3, 1.0)),
            sphere((zref[0], zref[1], 0.0), 0.02, rgba(0.0, 0.0, 0.0)),
        ]
        for side, colour in (("l", rgba(0.2, 0.4, 0.9, 0.35)), ("r", rgba(0.9, 0.3, 0.2, 0.35))):
            p = pointers.get(side)
            if p is not None:
                spheres.append(sphere(tuple(p), 0.04, colour))
        fl, fr = v[o["_wrench"]], v[o["_wrench"] + 3]
        cells = v[o["_cells"] : o["_cells"] + 16]
        pts = cells if (fl > SOLE_CONTACT_N) == (fr > SOLE_CONTACT_N) else cells[:8] if fl > fr else cells[8:]
        hull = convex_hull(np.array(pts).reshape(-1, 2)).tolist()
        line = {
            "type": 1,  # LINE_LOOP
            "pose": {"position": vec(0.0, 0.0, 0.001), "orientation": ident},
            "thickness": 0.005,
            "scale_invariant": False,
            "points": [vec(x, y, 0.0) for x, y in hull],
            "color": rgba(0.85, 0.1, 0.1),
            "colors": [],
            "indices": [],
        }
        entity = {
            "timestamp": {"sec": sec, "nsec": nsec},
            "frame_id": "world",
            "id": "biped",
            "lifetime": {"sec": 0, "nsec": 0},
            "frame_locked": False,
            "metadata": [],
            "arrows": [],
            "cubes": cubes,
            "spheres": spheres,
            "cylinders": [],
            "lines": [line],
            "triangles": [],
            "texts": [],
            "models": [],
        }
        return json.dumps({"deletions": [], "entities": [entity]}).encode()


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


# ---------------------------------------------------------------------------- the recorder
def _cannot_record(path: pathlib.Path, exc: OSError) -> RecordingError:
    return RecordingError(f"cannot record to {path}: {exc.strerror or exc}; choose a writable folder")


class Recorder:
    """Writes one session to one MCAP file; call it as an observer, :meth:`close` at the end.

    The observer (loop thread) only copies this tick's numbers into a queue; a writer thread
    formats them, writes the MCAP records and flushes a chunk to disk every ``flush_s``
    seconds of wall clock, so the loop never waits for compression or the disk.

    ``Recorder.start(session, folder)`` opens ``folder/session-YYYYmmdd-HHMMSS.mcap`` (or
    ``Recorder(session, path)``) and writes the metadata; the session must not have ticked
    yet. An unwritable folder raises :class:`RecordingError` there. Afterwards nothing
    raises: a write error stops the recorder, sets :attr:`error` and calls
    ``on_error(error)`` once, on the writer thread.
    """

    MAX_QUEUE = 200_000  # messages waiting for the writer (about 15 min at 200 Hz): the disk does not keep up

    def __init__(
        self,
        session: Session,
        path: str | pathlib.Path,
        *,
        flush_s: float = 1.0,
        chunk_size: int = 1024 * 1024,
        clock: Callable[[], float] = time.monotonic,
        on_error: Callable[[RecordingError], None] | None = None,
        note: str = "",
        first: ControlOutput | None = None,
    ) -> None:
        # A recording starts with the session: created before its first tick, or (``first``)
        # from the observer call of that first tick, which sees the same thing.
        fresh = session.time == 0.0 and not session.metrics.modes
        first_tick = first is not None and first.t == 0.0 and len(session.metrics.modes) == 1
        if not (first_tick if first is not None else fresh):
            raise RecordingError(
                f"a recording starts at a session start, but this session is at t = {session.time:.3f} s: "
                "reset the session (or create the recorder with it), then record"
            )
        self.path = pathlib.Path(path)
        self.session = session
        self.flush_s = flush_s
        self.clock = clock
        self.on_error = on_error
        self.error: RecordingError | None = None
        self.closed = False
        self.ticks = 0
        self.end_reason = ""
        self._fell_logged = False
        self._queue: collections.deque = collections.deque()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._last_obj: dict[str, object] = {"l": None, "r": None}
        self._last_pointer: dict[str, list[float] | None] = {"l": None, "r": None}
        self._last_ns = 0
        self._written: tuple[int, int, str] = (0, 0, "")  # ticks, last log time, last state hash (writer)
        self._scene_pointers: dict[str, list[float] | None] = {"l": None, "r": None}
        self._encoder = StateEncoder(session)
        self._bytes = 0
        self._t_wall0 = clock()
        self._close_lock = threading.Lock()
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = self.path.open("wb")
        except OSError as exc:
            raise _cannot_record(self.path, exc) from None
        try:
            w = self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
            w.start(profile="", library=f"biped-teleop {_version('biped-teleop')}")
            pointer = w.register_schema("biped_teleop.Pointer", "jsonschema", json.dumps(POINTER_SCHEMA).encode())
            self._ch_pointer = {
                side: w.register_channel(topic, "json", pointer, {"side": SIDE_NAME[side], "applied": "true"})
                for side, topic in CHANNEL.items()
            }
            state = w.register_schema("biped_teleop.State", "jsonschema", json.dumps(state_schema()).encode())
            self._ch_state = w.register_channel(STATE_TOPIC, "json", state)
            raw = w.register_schema("biped_teleop.RawPointer", "jsonschema", json.dumps(RAW_SCHEMA).encode())
            self._ch_raw = w.register_channel(RAW_TOPIC, "json", raw)
            lg = w.register_schema("foxglove.Log", "jsonschema", json.dumps(LOG_SCHEMA).encode())
            self._ch_log = w.register_channel(LOG_TOPIC, "json", lg)
            sc = w.register_schema("foxglove.SceneUpdate", "jsonschema", json.dumps(SCENE_SCHEMA).encode())
            self._ch_scene = w.register_channel(SCENE_TOPIC, "json", sc)
            self.metadata = recording_metadata(session, note)
            w.add_metadata("recording", self.metadata)
            w.add_metadata("track", {"generator": "biped-teleop recorder", "terrain": self.metadata["terrain"]})
            w.flush()
            self._bytes = self._file.tell()
        except OSError as exc:
            self._file.close()
            raise _cannot_record(self.path, exc) from None
        self._thread = threading.Thread(target=self._run, name="biped-recorder", daemon=True)
        _OPEN.add(self)
        self._thread.start()
        log.info("recording to %s", self.path)
        if first is not None:
            self(session, first)

    @classmethod
    def start(cls, session: Session, folder: str | pathlib.Path = "recordings", **kw: Any) -> Recorder:
        """A recorder of ``session`` writing ``folder/session-YYYYmmdd-HHMMSS.mcap``."""
        return cls(session, default_path(folder), **kw)

    # ------------------------------------------------------------------ status (any thread)
    @property
    def bytes_written(self) -> int:
        """Bytes in the file so far (grows at each flush, once a second)."""
        return self._bytes

    @property
    def recording(self) -> bool:
        return not self.closed and self.error is None

    def status(self) -> dict:
        """What a page shows: file name, size, simulated length, error."""
        return {
            "path": str(self.path),
            "name": self.path.name,
            "bytes": self._bytes,
            "seconds": round(self.ticks * self.session.controller.cfg.dt, 3),
            "recording": self.recording,
            "error": None if self.error is None else str(self.error),
        }

    # ------------------------------------------------------------------ input from the live app
    def raw(
        self, side: str, source: str, message: bytes | str | dict, accepted: bool, reason: str | None = None
    ) -> None:
        """A pointer message as ``source`` sent it for ``side`` ("l"/"r" or "left"/"right"),
        whether it was accepted and ``reason`` (why it was refused or clamped). Safe from any
        thread; stamped with the simulation time of the last tick."""
        if self.recording:
            self._queue.append(("raw", self._last_ns, (side, source, message, accepted, reason, self.clock())))

    # ------------------------------------------------------------------ the observer (loop thread)
    def __call__(self, session: Session, out: ControlOutput) -> None:
        if self.closed or self.error is not None:
            return
        if session is not self.session:
            self.close(reason="the session was replaced (reset or new settings)", wait=False)
            return
        try:
            q = self._queue
            ns = round(out.t * 1e9)
            self._last_ns = ns
            pointer = session.controller.pointer
            for side in ("l", "r"):
                p = pointer[side]
                if p is None or p is self._last_obj[side]:
                    continue
                self._last_obj[side] = p
                v = p.tolist()
                if v != self._last_pointer[side]:
                    self._last_pointer[side] = v
                    q.append(("pointer", ns, (side, f'{{"position":[{v[0]!r},{v[1]!r},{v[2]!r}]}}', v)))
            q.append(("state", ns, self._encoder.snapshot(session, out)))
            if out.event is not None:
                q.append(("log", ns, (2, f"{out.event}: {out.status}")))
            if out.fell and not self._fell_logged:
                self._fell_logged = True
                reason = session.metrics.fall_reason or session.controller.fall_reason
                q.append(("log", ns, (4, f"fall: {reason}")))
            self.ticks += 1
            if len(q) > self.MAX_QUEUE:
                raise OSError(f"{len(q)} messages wait for the disk: it does not keep up")
        except Exception as exc:  # never out of the observer: the session goes on
            self._fail(exc, out.t)

    # ------------------------------------------------------------------ the writer thread
    def _run(self) -> None:
        try:
            self._write_loop()
        finally:
            _OPEN.discard(self)

    def _write_loop(self) -> None:
        last_flush = self.clock()
        while True:
            stopping = self._stop.is_set()
            try:
                self._drain()
                if stopping:
                    self._finish()
                    return
                if self.clock() - last_flush >= self.flush_s:
                    self._writer.flush()
                    self._bytes = self._file.tell()
                    last_flush = self.clock()
            except Exception as exc:
                self._fail(exc, self._last_ns * 1e-9)
                return
            self._wake.wait(min(0.02, self.flush_s / 4))
            self._wake.clear()

    def _drain(self) -> None:
        q, w, enc = self._queue, self._writer, self._encoder
        while q:
            kind, ns, item = q.popleft()
            if kind == "state":
                w.add_message(self._ch_state, log_time=ns, data=enc.format(item), publish_time=ns)
                self._written = (item[0] + 1, ns, item[-1])
                if item[0] % SCENE_EVERY == 0:
                    w.add_message(
                        self._ch_scene, log_time=ns, data=enc.scene(item, self._scene_pointers), publish_time=ns
                    )
            elif kind == "pointer":
                side, text, v = item
                self._scene_pointers[side] = v
                w.add_message(self._ch_pointer[side], log_time=ns, data=text.encode(), publish_time=ns)
            elif kind == "log":
                self._log(ns, *item)
            else:
                self._write_raw(ns, *item)

    def _write_raw(
        self, ns: int, side: str, source: str, message: Any, accepted: bool, reason: Any, wall: float
    ) -> None:
        if isinstance(message, bytes):
            text = message[: RAW_MAX_CHARS * 4].decode("utf-8", errors="replace")
        elif isinstance(message, str):
            text = message
        else:
            try:
                text = json.dumps(message)
            except (TypeError, ValueError):
                text = repr(message)
        side = SIDE_NAME.get(side, side)
        body = {
            "side": side,
            "source": str(source),
            "accepted": bool(accepted),
            "reason": None if reason is None else str(reason),
            "raw": text[:RAW_MAX_CHARS],
            "wall_s": round(wall - self._t_wall0, 6),
        }
        self._writer.add_message(self._ch_raw, log_time=ns, data=json.dumps(body).encode(), publish_time=ns)
        if not accepted or reason:
            self._log(ns, 3, f"{side} pointer from {source} {'refused' if not accepted else 'clamped'}: {reason}")

    def _log(self, ns: int, level: int, message: str) -> None:
        body = {
            "timestamp": {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000},
            "level": level,
            "message": message,
            "name": "biped-teleop",
            "file": "",
            "line": 0,
        }
        self._writer.add_message(self._ch_log, log_time=ns, data=json.dumps(body).encode(), publish_time=ns)

    def _finish(self) -> None:
        dt = self.session.controller.cfg.dt
        ticks, last_ns, sha = self._written
        end = {
            "end_time": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "reason": self.end_reason,
            "ticks": str(ticks),
            "duration_s": repr(round(ticks * dt, 6)),
            "final_time_s": repr(round(last_ns * 1e-9 + dt, 6)) if ticks else "0.0",
            "final_state_sha256": sha,  # after the last tick written, whichever thread closed
            "steps": str(self.session.metrics.steps),
            "fell": _TF[self.session.metrics.fell],
        }
        self._writer.add_metadata("end", end)
        self._writer.finish()
        self._file.flush()
        self._bytes = self._file.tell()
        self._file.close()

    def _fail(self, exc: BaseException, t: float) -> None:
        if self.error is not None:
            return
        reason = getattr(exc, "strerror", None) or str(exc) or exc.__class__.__name__
        self.error = RecordingError(
            f"recording {self.path} stopped at t = {t:.2f} s: {reason}; the session goes on "
            f"(the file replays up to its last flushed chunk; free space or record to another folder)"
        )
        self.end_reason = "error"
        self._queue.clear()
        log.error("%s", self.error)
        if threading.current_thread() is self._thread:
            with contextlib.suppress(OSError):
                self._file.close()
        else:
            self._stop.set()
            self._wake.set()
        if self.on_error is not None:
            try:
                self.on_error(self.error)
            except Exception:
                log.exception("the recorder's on_error callback failed")

    # ------------------------------------------------------------------ the end
    def close(self, reason: str = "closed", wait: bool = True, timeout: float = 10.0) -> None:
        """Finish the file (summary, index, footer); safe to call twice and from any thread.
        ``wait``: until the writer has finished it (a few ms; ``False`` on the loop thread
        if that matters: the writer finishes on its own)."""
        with self._close_lock:
            first = not self.closed
            if first:
                self.closed = True
                if self.error is None:
                    self.end_reason = reason
                self._stop.set()
                self._wake.set()
        if wait and threading.current_thread() is not self._thread:
            self._thread.join(timeout)
        if first and self.error is None:
            log.info("recording %s closed (%s): %d ticks", self.path, reason, self.ticks)


_OPEN: weakref.WeakSet[Recorder] = weakref.WeakSet()


@atexit.register
def _close_open_recorders() -> None:
    """An interpreter that exits (Ctrl-C included) finishes its recordings properly."""
    for r in list(_OPEN):
        r.close(reason="the program exited")


class Recording:
    """The live app's recording switch: one observer for ``loop.observers`` that keeps
    recording across resets, one file per session.

    :meth:`arm` (the Record button, or ``serve --record DIR`` before the loop starts): the
    next session start (a tick at t = 0: right after a reset, or the very first tick) opens
    ``folder/session-YYYYmmdd-HHMMSS.mcap``; :meth:`start` records a session that has not
    ticked yet, at once. While on, every new session (reset, new settings) closes the file
    and opens the next. :meth:`stop` (the Stop button) closes it. :meth:`raw` forwards the
    sources' messages. Nothing here raises into the loop: an error ends up in
    :meth:`status` and ``on_error``.
    """

    def __init__(
        self,
        folder: str | pathlib.Path = "recordings",
        on_error: Callable[[RecordingError], None] | None = None,
        on_file: Callable[[pathlib.Path], None] | None = None,
        **recorder_kw: Any,
    ) -> None:
        self.folder = pathlib.Path(folder)
        self.on_error = on_error
        self.on_file = on_file
        self.recorder_kw = recorder_kw
        self.armed = False
        self.recorder: Recorder | None = None
        self.error: RecordingError | None = None
        self.files: list[pathlib.Path] = []

    def arm(self) -> None:
        """Record from the next session start on (reset the session to begin now)."""
        self.error = None
        self.armed = True

    def start(self, session: Session) -> Recorder:
        """Record ``session`` (not ticked yet) now; raises :class:`RecordingError` if the
        folder is not writable."""
        self.arm()
        return self._open(session, None)

    def stop(self, wait: bool = True) -> pathlib.Path | None:
        """Stop recording; the finished file's path (None if nothing was recorded)."""
        self.armed = False
        rec, self.recorder = self.recorder, None
        if rec is None:
            return None
        rec.close(wait=wait)
        return rec.path

    def raw(self, side: str, source: str, message: Any, accepted: bool, reason: str | None = None) -> None:
        rec = self.recorder
        if rec is not None:
            rec.raw(side, source, message, accepted, reason)

    def status(self) -> dict:
        rec = self.recorder
        if rec is not None:
            return {**rec.status(), "armed": self.armed}
        err = None if self.error is None else str(self.error)
        return {"recording": False, "armed": self.armed, "path": None, "name": None, "bytes": 0, "error": err}

    def _open(self, session: Session, first: ControlOutput | None) -> Recorder:
        def failed(e: RecordingError) -> None:
            self.error = e
            self.armed = False
            if self.on_error is not None:
                self.on_error(e)

        try:
            rec = Recorder(session, default_path(self.folder), on_error=failed, first=first, **self.recorder_kw)
        except RecordingError as e:
            failed(e)
            raise
        self.recorder = rec
        self.files.append(rec.path)
        if self.on_file is not None:
            self.on_file(rec.path)
        return rec

    def __call__(self, session: Session, out: ControlOutput) -> None:
        rec = self.recorder
        if rec is not None and rec.session is session:
            rec(session, out)
            return
        if rec is not None:  # a new session: this file ends here
            rec.close(reason="the session was replaced (reset or new settings)", wait=False)
            self.recorder = None
        if self.armed and out.t == 0.0:
            with contextlib.suppress(RecordingError):  # reported through on_error and status()
                self._open(session, out)
