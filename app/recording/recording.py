"""Reading recordings and pointer tracks, whole or cut, and replaying them (with ``--verify``).

:func:`read_mcap` reads an MCAP file in one linear pass and keeps what it holds up to the
first damage: a file cut by a killed process (no summary, a half-written chunk) or
corrupted later on yields every record before the damage, with ``truncated`` and where it
was cut. :func:`load_recording` turns a file into what a session needs; :func:`replay_file`
re-simulates it headless and compares with the recorded ``/state``.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from mcap.exceptions import EndOfFile, RecordLengthLimitExceeded
from mcap.records import Channel, DataEnd, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from app.errors import TrackError
from app.recording.metadata import robot_sha256
from app.recording.recorder import Recorder
from app.recording.settings import apply_settings, config_from_json
from app.recording.state import FORMAT, STATE_TOPIC, StateEncoder
from app.session.loop import Session, SessionConfig
from app.session.pointers import CHANNEL, SIDE_OF_CHANNEL, InvalidPointer, RejectCounter, parse_pointer
from app.session.sources import PointerSample, SampleSource
from controller import ControllerConfig

SETTLE_S = 0.5  # simulated after the last pointer of a plain track, so the last step can finish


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


def is_recording(contents: McapContents) -> bool:
    return contents.metadata.get("recording", {}).get("format") == FORMAT


def _cut_info(contents: McapContents) -> dict:
    last = contents.last_log_time
    return {
        "truncated": contents.truncated,
        "cut_at_s": None if not contents.truncated else (None if last is None else round(last * 1e-9, 4)),
        "cut_at_byte": contents.bytes_read if contents.truncated else None,
        "cut_reason": contents.cut_reason or None,
    }


def load_recording(
    path: str | pathlib.Path,
    settings: list[str] | None = None,
    cfg: SessionConfig | None = None,
    rejects: RejectCounter | None = None,
    controller: ControllerConfig | None = None,
) -> tuple[SessionConfig, SampleSource, dict]:
    """The session configuration, pointer source and description of a recording or track.

    A recording brings its own configuration (metadata ``recording``); a plain pointer track
    takes ``cfg`` (default: the default controller) on its own terrain. ``cfg`` given for a
    recording replaces its configuration, ``controller`` only its controller; ``settings``
    (``KEY=VALUE``, see :mod:`app.recording.settings`) change the result. ``info`` says what the file is
    (``kind``, ``duration_s``, ``truncated``/``cut_at_s``, ``state_ticks``, ``notes``...).
    Raises :class:`TrackError` for a missing, foreign or unusable file.
    """
    contents = read_mcap(path, topics={*CHANNEL.values(), STATE_TOPIC})
    return _load(contents, settings, cfg, rejects, controller)


def _load(
    contents: McapContents,
    settings: list[str] | None,
    cfg: SessionConfig | None,
    rejects: RejectCounter | None,
    controller: ControllerConfig | None = None,
) -> tuple[SessionConfig, SampleSource, dict]:
    path = contents.path
    samples = pointer_samples(contents, rejects)
    notes: list[str] = []
    info: dict = {"path": str(path), "topics": contents.topics, **_cut_info(contents)}
    meta = contents.metadata.get("recording")
    if is_recording(contents):
        assert meta is not None
        recorded = meta.get("robot_sha256", "")
        if recorded and recorded != robot_sha256():
            raise TrackError(
                f"{path}: recorded with another robot file (sha256 {recorded[:12]}... of {meta.get('robot_file')}, "
                f"this one is {robot_sha256()[:12]}...); replay it with the project version that recorded it"
            )
        try:
            base = config_from_json(meta["session_config"], notes)
        except (KeyError, ValueError, TypeError) as exc:
            raise TrackError(f"{path}: its recorded configuration cannot be read ({exc}); re-record it") from None
        if cfg is not None:
            base = cfg
            notes.append("a configuration given by the caller, not the recorded one")
        info.update(
            kind="recording",
            start_time=meta.get("start_time"),
            versions=json.loads(meta.get("versions", "{}") or "{}"),
            end=contents.metadata.get("end"),
        )
    else:
        track = contents.metadata.get("track", {})
        base = cfg or SessionConfig()
        if controller is not None:
            base = dataclasses.replace(base, controller=controller)
        if base.sim.terrain is None:
            base = dataclasses.replace(base, sim=dataclasses.replace(base.sim, terrain=track.get("terrain", "flat")))
        info.update(kind="track", generator=track.get("generator"))
    if controller is not None and base.controller != controller:
        base = dataclasses.replace(base, controller=controller)
        if info["kind"] == "recording":
            notes.append("--config: a controller preset, not the recorded controller")
    if settings:
        base = apply_settings(base, settings)
        info["settings"] = list(settings)
    states = contents.messages.get(STATE_TOPIC, [])
    source = SampleSource(samples)
    info.update(
        pointer_samples=len(samples),
        state_ticks=len(states),
        pointer_duration_s=round(source.duration, 4),
        recorded_duration_s=round(states[-1][0] * 1e-9, 4) if states else None,
        notes=notes,
    )
    return base, source, info


# ---------------------------------------------------------------------------- verification
def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


@dataclass
class Verifier:
    """Listener comparing each replayed tick's ``/state`` with the recorded one."""

    recorded: list[tuple[int, bytes]]
    encoder: StateEncoder | None = None
    compared: int = 0
    checkpoints: int = 0
    divergence: dict | None = None

    def __call__(self, session: Session, out) -> None:
        if self.encoder is None:
            self.encoder = StateEncoder(session)
        data = self.encoder.encode(session, out)
        i = self.encoder.tick - 1
        if self.divergence is not None or i >= len(self.recorded):
            return
        ns, rec = self.recorded[i]
        self.compared += 1
        if rec == data:
            self.checkpoints += b"state_sha256" in data
            return
        a, b = _flatten(json.loads(rec)), _flatten(json.loads(data))
        for key in a:
            if key in b and a[key] != b[key]:
                self.divergence = {
                    "tick": i,
                    "t": round(ns * 1e-9, 4),
                    "quantity": key,
                    "recorded": a[key],
                    "replayed": b[key],
                }
                return
        self.checkpoints += "state_sha256" in a and "state_sha256" in b  # differs only in fields one lacks

    def result(self) -> dict:
        verified = self.divergence is None and self.compared == len(self.recorded) and self.compared > 0
        return {
            "verified": verified,
            "compared_ticks": self.compared,
            "recorded_ticks": len(self.recorded),
            "state_hash_checkpoints": self.checkpoints,
            "first_divergence": self.divergence,
        }


# ---------------------------------------------------------------------------- replay
def replay_file(
    path: str | pathlib.Path,
    settings: list[str] | None = None,
    cfg: SessionConfig | None = None,
    controller: ControllerConfig | None = None,
    verify: bool = False,
    out: str | pathlib.Path | None = None,
    progress: Callable[[float, float], None] | None = None,
) -> dict:
    """Re-simulate a recording (or a pointer track) headless; the summary dictionary.

    A recording runs for its recorded length (up to the cut of a truncated one) with its
    recorded configuration; a track for its pointers plus :data:`SETTLE_S`. ``verify``
    compares with the recorded ``/state`` tick by tick; ``out`` records the new run.
    """
    rejects = RejectCounter()
    contents = read_mcap(path, topics={*CHANNEL.values(), STATE_TOPIC})
    cfg_used, source, info = _load(contents, settings, cfg, rejects, controller)
    states = contents.messages.get(STATE_TOPIC, [])
    if verify and not states:
        raise TrackError(f"{path}: nothing to verify against: it has no {STATE_TOPIC} channel (a plain pointer track)")
    session = Session(source, cfg_used)
    verifier = Verifier(states) if verify else None
    if verifier is not None:
        session.listeners.append(verifier)
    recorder = None
    if out is not None:
        note = f"replay of {pathlib.Path(path).name}" + (f" with --set {' '.join(settings)}" if settings else "")
        recorder = Recorder(session, out, note=note)
        session.listeners.append(recorder)
    if states:
        # the recorded ticks ran at times t_0 = 0 ... t_n; tick until the last one has run
        duration = states[-1][0] * 1e-9 + 0.5 * cfg_used.controller.dt
        stop_after_fall = None if verify else SETTLE_S
    else:
        duration = source.duration + SETTLE_S
        stop_after_fall = SETTLE_S
    t0 = time.perf_counter()
    try:
        session.run_until(duration, stop_after_fall=stop_after_fall, progress=progress)
    finally:
        if recorder is not None:
            recorder.close()
    wall = time.perf_counter() - t0
    summary: dict = {"track": str(path), "kind": info["kind"], "duration_s": round(session.time, 4)}
    summary.update(session.metrics.summary())
    summary["rejected_messages"] = rejects.total
    summary["realtime_factor"] = round(session.time / wall, 2) if wall > 0 else None
    summary["final_state_sha256"] = session.sim.state_sha256()
    summary.update({k: info[k] for k in ("truncated", "cut_at_s", "cut_reason") if k in info})
    if info.get("settings"):
        summary["settings"] = info["settings"]
    if info["notes"]:
        summary["notes"] = info["notes"]
    if verifier is not None:
        summary.update(verifier.result())
        end = info.get("end") or {}
        recorded_final = end.get("final_state_sha256")
        if recorded_final and verifier.compared == len(states):
            summary["final_state_matches"] = recorded_final == summary["final_state_sha256"]
            summary["verified"] = summary["verified"] and summary["final_state_matches"]
    if recorder is not None:
        summary["out"] = str(recorder.path)
        summary["out_error"] = None if recorder.error is None else str(recorder.error)
    return summary


def format_summary(s: dict) -> str:
    fell = f"yes, at {s['fall_time_s']:.2f} s ({s['fall_reason']})" if s["fell"] else "no"
    lines = [
        f"{s.get('kind', 'track'):<16} {s['track']}",
        f"simulated        {s['duration_s']:.2f} s at {s['realtime_factor']}x realtime",
    ]
    if s.get("truncated"):
        lines.append(f"truncated        cut at {s.get('cut_at_s')} s ({s.get('cut_reason')}): replayed what it holds")
    if s.get("settings"):
        lines.append(f"settings         {' '.join(s['settings'])}")
    lines += [
        f"fell             {fell}",
        f"steps            {s['steps']}",
        f"modes            {' '.join(m for _, m in s['modes'])}",
        f"time to lift     {', '.join(f'{x:.3f}' for x in s['time_to_lift_s']) or '-'} s",
        f"landing error    {', '.join(f'{x * 100:.1f}' for x in s['landing_error_m']) or '-'} cm",
        f"min ZMP margin   {s['min_zmp_margin_m']} m",
        f"max ZMP error SS {s['max_zmp_error_single_support_m']} m",
        f"rejected msgs    {s['rejected_messages']}",
        f"final state      {s['final_state_sha256'][:16]}...",
    ]
    if "verified" in s:
        if s["verified"]:
            extra = ", final state identical" if s.get("final_state_matches") else ""
            lines.append(
                f"verified         yes: {s['compared_ticks']} ticks identical "
                f"({s['state_hash_checkpoints']} full-state hash checkpoints{extra})"
            )
        elif s["first_divergence"]:
            d = s["first_divergence"]
            lines.append(
                f"verified         NO: first divergence at tick {d['tick']} (t = {d['t']} s), {d['quantity']}: "
                f"recorded {d['recorded']}, replayed {d['replayed']}"
            )
        else:
            lines.append(f"verified         NO: compared {s['compared_ticks']} of {s['recorded_ticks']} recorded ticks")
    for n in s.get("notes", []):
        lines.append(f"note             {n}")
    if s.get("out"):
        lines.append(f"written          {s['out']}" + (f" ({s['out_error']})" if s.get("out_error") else ""))
    return "\n".join(lines)
