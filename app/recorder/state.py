"""The layout of ``/state``: its JSON Schema and :class:`StateEncoder`, which copies one tick's
numbers on the loop thread and formats them on the recorder's writer thread."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from app.session.loop import SOLE_CONTACT_N, Session
from app.session.metrics import convex_hull
from controller.model import CELL_NAMES
from controller.output import ControlOutput

FORMAT = "biped-teleop recording"
FORMAT_VERSION = "2"  # 2: sole_yaw added (version 1 files replay and verify as before)
STATE_TOPIC = "/state"
RAW_TOPIC = "/pointer/raw"
LOG_TOPIC = "/log"
SCENE_TOPIC = "/scene"
SCENE_EVERY = 10  # ticks between two /scene messages (20 Hz at 5 ms)
CHECKPOINT_TICKS = 200  # a full-state hash in /state once a simulated second (at 5 ms)
RAW_MAX_CHARS = 1024  # a raw message longer than this is cut (the refusal says why anyway)


# ---------------------------------------------------------------------------- /state layout
# (field, components, description): every float of /state, in the order they are gathered;
# the joints' components are the robot's joint names (state_vectors).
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
    (
        "cells_l",
        CELL_NAMES,
        "left load cells as the controller read them, noise and full scale included "
        "(front-left, front-right, rear-left, rear-right) [N]",
    ),
    ("cells_r", CELL_NAMES, "right load cells as the controller read them [N]"),
    ("joints", (), "joint angles [rad], the legs' then the held joints', by the robot's joint names"),
    ("sole_yaw", ("l", "r"), "true heading of each sole about the world's z axis [rad]"),
)


def state_vectors(joints: tuple[str, ...]) -> tuple[tuple[str, tuple[str, ...], str], ...]:
    """:data:`STATE_VECTORS` for a robot with these ``joints`` (its joint names, in order)."""
    return tuple((name, joints if name == "joints" else comps, desc) for name, comps, desc in STATE_VECTORS)


def _vector_schema(components: tuple[str, ...], description: str) -> dict:
    return {
        "type": "object",
        "description": description,
        "properties": {c: {"type": "number"} for c in components},
        "required": list(components),
    }


def state_schema(joints: tuple[str, ...]) -> dict:
    """The JSON Schema of ``/state`` for a robot with these ``joints`` (its joint names)."""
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
    for name, comps, desc in state_vectors(joints):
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


def _state_template(joints: tuple[str, ...]) -> str:
    parts = []
    for name, comps, _ in state_vectors(joints):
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
        self._sole_half = sim.sole_half
        self._offsets: dict[str, int] = {}
        k = 0
        for name, comps, _ in STATE_VECTORS[: [n for n, _, _ in STATE_VECTORS].index("support")]:
            self._offsets[name] = k
            k += len(comps)
        self._offsets["_wrench"] = k  # after the quaternion: normal forces (2), cell positions (16), cells read, joints
        self._offsets["_cells"] = k + 2
        self._template = _state_template(sim.names.joints)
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
                wl[:1],
                wr[:1],
                sim.cell_xy(("l", "r")).ravel(),
                session.reading.cells_left,
                session.reading.cells_right,
                d.qpos[self._q_adr],
                (sim.heading(self._sites[0]), sim.heading(self._sites[1])),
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
        h = _HEAD  # zmp ... foot_r, then the quaternion (w, x, y, z), normal forces, cell positions, cells read, joints
        head = v[:h]
        w, x, y, z = v[h : h + 4]
        fl, fr = v[h + 4], v[h + 5]
        cells = v[h + 6 : h + 22]
        read = v[h + 22 : h + 30]
        q = v[h + 30 : -2]
        yaws = v[-2:]
        loaded_l, loaded_r = fl > SOLE_CONTACT_N, fr > SOLE_CONTACT_N
        pts = cells if loaded_l == loaded_r else cells[:8] if loaded_l else cells[8:]
        xs, ys = pts[0::2], pts[1::2]
        body = self._template % (*head, x, y, z, w, min(xs), max(xs), min(ys), max(ys), *read, *q, *yaws)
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
        fl, fr = v[o["_wrench"]], v[o["_wrench"] + 1]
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
