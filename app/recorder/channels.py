"""The channels of a recording file, registered on an MCAP writer with their JSON Schemas
(docs/recording.md lists them), the text of a ``/pointer`` message, and when one is due."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass

from mcap.writer import Writer

from app.recorder.state import (
    LOG_SCHEMA,
    LOG_TOPIC,
    RAW_SCHEMA,
    RAW_TOPIC,
    SCENE_SCHEMA,
    SCENE_TOPIC,
    STATE_TOPIC,
    state_schema,
)
from app.session.pointers import CHANNEL, POINTER_SCHEMA, SIDE_NAME
from app.session.pushes import PUSH_SCHEMA, PUSH_TOPIC, Push
from controller import Controller


@dataclass(frozen=True)
class Channels:
    """The MCAP channel ids of one file."""

    pointer: dict[str, int]  # per side ("l", "r"): the applied pointers
    state: int
    raw: int
    log: int
    scene: int


def register_channels(w: Writer, joints: tuple[str, ...]) -> Channels:
    """The file's channels, ``/state``'s schema for a robot with these ``joints``."""

    def schema(name: str, body: dict) -> int:
        return w.register_schema(name, "jsonschema", json.dumps(body).encode())

    pointer = schema("biped_teleop.Pointer", POINTER_SCHEMA)
    return Channels(
        pointer={
            side: w.register_channel(topic, "json", pointer, {"side": SIDE_NAME[side], "applied": "true"})
            for side, topic in CHANNEL.items()
        },
        state=w.register_channel(STATE_TOPIC, "json", schema("biped_teleop.State", state_schema(joints))),
        raw=w.register_channel(RAW_TOPIC, "json", schema("biped_teleop.RawPointer", RAW_SCHEMA)),
        log=w.register_channel(LOG_TOPIC, "json", schema("foxglove.Log", LOG_SCHEMA)),
        scene=w.register_channel(SCENE_TOPIC, "json", schema("foxglove.SceneUpdate", SCENE_SCHEMA)),
    )


def pointer_text(v: Sequence[float], yaw: float | None) -> str:
    """A ``/pointer`` message, full precision (``repr``), so that a replay applies the same bits."""
    return f'{{"position":[{v[0]!r},{v[1]!r},{v[2]!r}]' + ("}" if yaw is None else f',"yaw":{yaw!r}}}')


def register_push_channel(w: Writer) -> int:
    """The ``/push`` channel, registered at a file's first push (a file without any has none)."""
    schema = w.register_schema("biped_teleop.Push", "jsonschema", json.dumps(PUSH_SCHEMA).encode())
    return w.register_channel(PUSH_TOPIC, "json", schema, {"applied": "true"})


def push_text(p: Push) -> str:
    """A ``/push`` message, full precision (``repr``), so that a replay applies the same bits."""
    f = p.force
    return f'{{"force":[{f[0]!r},{f[1]!r},{f[2]!r}],"duration":{p.duration!r}}}'


class PointerChanges:
    """The sides whose applied pointer (position or yaw) changed since the last call: what the
    ``/pointer`` channels carry. Cheap while nothing changes: the controller keeps the array a
    source gave it (a new one per sample), so the same object means the same position."""

    def __init__(self) -> None:
        self._obj: dict[str, object] = {"l": None, "r": None}
        self._yaw: dict[str, float | None] = {"l": None, "r": None}
        self._last: dict[str, tuple | None] = {"l": None, "r": None}  # (position, yaw) last given

    def __call__(self, ctl: Controller) -> list[tuple[str, list[float], float | None]]:
        out = []
        for side in ("l", "r"):
            p, yaw = ctl.pointer[side], ctl.pointer_yaw[side]
            if p is None or (p is self._obj[side] and yaw == self._yaw[side]):
                continue
            self._obj[side], self._yaw[side] = p, yaw
            v = p.tolist()
            if (v, yaw) != self._last[side]:
                self._last[side] = (v, yaw)
                out.append((side, v, yaw))
        return out
