"""Reading MCAP recordings and pointer tracks, whole or cut.

:func:`read_mcap` reads an MCAP file in one linear pass and keeps what it holds up to the
first damage: a file cut by a killed process (no summary, a half-written chunk) or
corrupted later on yields every record before the damage, with ``truncated`` and where it
was cut. :func:`pointer_samples` takes the valid pointer samples out of it.
"""

from __future__ import annotations

import pathlib
import struct
from dataclasses import dataclass, field

from mcap.exceptions import EndOfFile, RecordLengthLimitExceeded
from mcap.records import Channel, DataEnd, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from app.errors import TrackError
from app.recorder.state import FORMAT
from app.session.pointers import CHANNEL, SIDE_OF_CHANNEL, InvalidPointer, RejectCounter, parse_pointer
from app.session.pushes import PUSH_TOPIC, InvalidPush, Push, parse_push
from app.session.sources import PointerSample


@dataclass
class McapContents:
    """What one linear read of an MCAP file found."""

    path: pathlib.Path
    library: str = ""
    channels: dict[int, Channel] = field(default_factory=dict)
    schemas: dict[int, Schema] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    messages: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)  # topic -> (log_time ns, data)
    complete: bool = False  # the data section ended properly (DataEnd / Footer seen)
    truncated: bool = False
    cut_reason: str = ""
    bytes_read: int = 0
    size: int = 0

    @property
    def topics(self) -> list[str]:
        return sorted({c.topic for c in self.channels.values()})

    @property
    def last_log_time(self) -> int | None:
        ends = [m[-1][0] for m in self.messages.values() if m]
        return max(ends) if ends else None


def read_mcap(path: str | pathlib.Path, topics: set[str] | None = None) -> McapContents:
    """Read ``path`` linearly; keep the messages of ``topics`` (all when None).

    Raises :class:`TrackError` when the file is missing, empty or not MCAP at all; a file
    that starts as MCAP but is cut or damaged further on is returned with ``truncated``.
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise TrackError(f"{path}: no such file (pass an .mcap recording or track, e.g. from recordings/)")
    out = McapContents(path=path, size=path.stat().st_size)
    with path.open("rb") as f:
        magic = f.read(8)
        if magic[:5] != b"\x89MCAP":
            raise TrackError(f"{path}: not an MCAP file (it does not start with the MCAP magic bytes)")
        f.seek(0)
        reader = StreamReader(f, validate_crcs=True, record_size_limit=out.size + 1)
        try:
            for record in reader.records:
                if isinstance(record, Message):
                    ch = out.channels.get(record.channel_id)
                    if ch is None:
                        raise ValueError(f"message on channel {record.channel_id} before its channel record")
                    if topics is None or ch.topic in topics:
                        out.messages.setdefault(ch.topic, []).append((record.log_time, record.data))
                elif isinstance(record, Channel):
                    out.channels[record.id] = record
                elif isinstance(record, Schema):
                    out.schemas[record.id] = record
                elif isinstance(record, Metadata):
                    out.metadata.setdefault(record.name, dict(record.metadata))
                elif isinstance(record, Header):
                    out.library = record.library
                elif isinstance(record, DataEnd | Footer):
                    out.complete = True
                    break  # the summary repeats what the data section held
        except Exception as exc:  # the mcap reader raises many kinds on a cut or damaged file
            out.truncated = True
            out.bytes_read = f.tell()
            what = f"{exc.__class__.__name__}: {exc}"[:160]
            if isinstance(exc, EndOfFile | struct.error | RecordLengthLimitExceeded):  # longer than the file
                out.cut_reason = "the file ends inside a record: it was not closed (killed, crashed or still written)"
            else:
                out.cut_reason = f"damaged data after byte {out.bytes_read} ({what})"
        else:
            out.bytes_read = f.tell()
    if not out.complete and not out.truncated:
        out.truncated, out.cut_reason = True, "the file ends before its data section does"
    for msgs in out.messages.values():
        msgs.sort(key=lambda m: m[0])
    return out


def pointer_samples(contents: McapContents, rejects: RejectCounter | None = None) -> list[PointerSample]:
    """The valid pointer samples of the pointer channels; a bad message is counted and skipped,
    a file whose pointer channels hold none at all is a :class:`TrackError`."""
    path = contents.path
    pointer_channels = [c for c in contents.channels.values() if c.topic in SIDE_OF_CHANNEL]
    if not pointer_channels and contents.truncated:
        raise TrackError(
            f"{path}: not a readable MCAP file: it holds no complete chunk with a pointer channel "
            f"(byte {contents.bytes_read} of {contents.size}: {contents.cut_reason})"
        )
    if not pointer_channels:
        found = ", ".join(contents.topics) or "none"
        raise TrackError(f"{path}: no pointer channel ({' or '.join(CHANNEL.values())}); its channels: {found}")
    for c in pointer_channels:
        if c.message_encoding != "json":
            raise TrackError(f"{path}: channel {c.topic} is {c.message_encoding!r}-encoded; pointers are JSON")
    out: list[PointerSample] = []
    first_bad, bad = "", 0
    for topic, side in SIDE_OF_CHANNEL.items():
        for ns, data in contents.messages.get(topic, []):
            try:
                msg = parse_pointer(data)
            except InvalidPointer as exc:
                bad += 1
                first_bad = first_bad or f"{topic} at {ns * 1e-9:.3f} s: {exc}"
                if rejects is not None:
                    rejects.add(topic, str(exc))
                continue
            p = msg.position
            out.append(PointerSample(ns * 1e-9, side, (float(p[0]), float(p[1]), float(p[2])), msg.yaw))
    if not out:
        if bad:
            raise TrackError(f"{path}: none of its {bad} pointer messages is valid (first: {first_bad})")
        if not contents.truncated:
            raise TrackError(f"{path}: its pointer channels hold no message")
    out.sort(key=lambda s: s.t)
    return out


def push_samples(contents: McapContents, rejects: RejectCounter | None = None) -> list[Push]:
    """The valid pushes of the ``/push`` channel, each starting at its log time; a bad message
    is counted and skipped (a file without the channel has none)."""
    out = []
    for ns, data in contents.messages.get(PUSH_TOPIC, []):
        try:
            out.append(parse_push(data, ns * 1e-9))
        except InvalidPush as exc:
            if rejects is not None:
                rejects.add(PUSH_TOPIC, str(exc))
    return sorted(out, key=lambda p: p.t)


def is_recording(contents: McapContents) -> bool:
    return contents.metadata.get("recording", {}).get("format") == FORMAT


def cut_info(contents: McapContents) -> dict:
    last = contents.last_log_time
    return {
        "truncated": contents.truncated,
        "cut_at_s": None if not contents.truncated else (None if last is None else round(last * 1e-9, 4)),
        "cut_at_byte": contents.bytes_read if contents.truncated else None,
        "cut_reason": contents.cut_reason or None,
    }
