"""Pointer tracks: MCAP files with channels ``/pointer/left`` and ``/pointer/right``.

Each message is JSON ``{"position": [x, y, z]}`` (world frame, metres, sole centres), or
``{"position": [x, y, z], "yaw": rad}`` with the heading asked for that foot (about z), with
``log_time`` = simulation time in nanoseconds from the start of the run. A track with no yaw
at all is written exactly as before (the same schema and bytes). A track is
replayed by :class:`app.session.sources.SampleSource`, which gives, at any simulation time,
the latest message of each channel whose log time has come.
"""

from __future__ import annotations

import contextlib
import json
import pathlib
from collections.abc import Iterable, Iterator

from mcap.reader import McapReader, make_reader
from mcap.writer import Writer

from app.errors import TrackError
from app.session.pointers import CHANNEL, SIDE_OF_CHANNEL, InvalidPointer, RejectCounter, parse_pointer
from app.session.pushes import PUSH_SCHEMA, PUSH_TOPIC, Push
from app.session.sources import PointerSample

SCHEMA = json.dumps(
    {
        "type": "object",
        "properties": {"position": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}},
        "required": ["position"],
    }
).encode()
SCHEMA_YAW = json.dumps(
    {
        "type": "object",
        "properties": {
            "position": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
            "yaw": {"type": "number", "description": "heading of the foot about z [rad]"},
        },
        "required": ["position"],
    }
).encode()


def write_track(
    path: str | pathlib.Path,
    samples: Iterable[PointerSample],
    metadata: dict[str, str] | None = None,
    pushes: Iterable[Push] = (),
) -> None:
    """Write pointer samples to an MCAP track (sorted by time), and ``pushes`` on ``/push``
    (each at its start time: :mod:`app.session.pushes`)."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    samples = list(samples)
    with_yaw = any(s.yaw is not None for s in samples)
    with path.open("wb") as f:
        w = Writer(f)
        w.start(profile="", library="biped-teleop")
        schema = w.register_schema(name="Pointer", encoding="jsonschema", data=SCHEMA_YAW if with_yaw else SCHEMA)
        ch = {
            side: w.register_channel(topic=topic, message_encoding="json", schema_id=schema)
            for side, topic in CHANNEL.items()
        }
        if metadata:
            w.add_metadata("track", metadata)
        pushes = sorted(pushes, key=lambda p: p.t)
        if pushes:
            push_schema = w.register_schema(name="Push", encoding="jsonschema", data=json.dumps(PUSH_SCHEMA).encode())
            push_ch = w.register_channel(topic=PUSH_TOPIC, message_encoding="json", schema_id=push_schema)
            for p in pushes:
                ns = round(p.t * 1e9)
                w.add_message(channel_id=push_ch, log_time=ns, publish_time=ns, data=p.to_json())
        for s in sorted(samples, key=lambda s: (s.t, s.side)):
            ns = round(s.t * 1e9)
            msg: dict = {"position": [round(v, 6) for v in s.position]}
            if s.yaw is not None:
                msg["yaw"] = round(s.yaw, 6)
            data = json.dumps(msg).encode()
            w.add_message(channel_id=ch[s.side], log_time=ns, publish_time=ns, data=data)
        w.finish()


@contextlib.contextmanager
def _reader(path: pathlib.Path) -> Iterator[McapReader]:
    """An MCAP reader of ``path``; a missing or unreadable file is a :class:`TrackError`."""
    if not path.is_file():
        raise TrackError(f"track {path} not found: pass an .mcap file (see recordings/)")
    try:
        with path.open("rb") as f:
            yield make_reader(f)
    except TrackError:
        raise
    except Exception as exc:  # the mcap reader raises many kinds on a corrupt file
        raise TrackError(
            f"track {path} is not a readable MCAP file ({exc.__class__.__name__}: {exc}); re-record it"
        ) from exc


def read_track(path: str | pathlib.Path, rejects: RejectCounter | None = None) -> list[PointerSample]:
    """All valid pointer samples of a track; invalid messages are counted in ``rejects``.

    Raises :class:`TrackError` when the file is missing or is not a readable MCAP file.
    """
    out: list[PointerSample] = []
    with _reader(pathlib.Path(path)) as reader:
        for _schema, channel, message in reader.iter_messages(topics=list(CHANNEL.values())):
            side = SIDE_OF_CHANNEL[channel.topic]
            try:
                msg = parse_pointer(message.data)
            except InvalidPointer as exc:
                if rejects is not None:
                    rejects.add(channel.topic, str(exc))
                continue
            p = msg.position
            out.append(PointerSample(message.log_time * 1e-9, side, (float(p[0]), float(p[1]), float(p[2])), msg.yaw))
    out.sort(key=lambda s: s.t)
    return out


def read_track_metadata(path: str | pathlib.Path) -> dict[str, str]:
    """The ``track`` metadata record of a track (``generator``, ``terrain``); {} without one.

    Raises :class:`TrackError` like :func:`read_track`.
    """
    with _reader(pathlib.Path(path)) as reader:
        records = [m.metadata for m in reader.iter_metadata() if m.name == "track"]
    return dict(records[0]) if records else {}
