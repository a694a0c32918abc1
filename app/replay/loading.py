"""A recording or a pointer track turned into what a session needs: its configuration, its
pointer source and a description (:func:`load_recording`). Reading the file is
:mod:`app.tracks.mcap_reader`; replaying it with ``--verify`` is :mod:`app.replay.verify`.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib

from app.errors import TrackError
from app.recorder.metadata import legacy_robot_sha256, robot_sha256
from app.recorder.state import STATE_TOPIC
from app.replay.settings import apply_settings, config_from_json
from app.robots import DEFAULT_ROBOT
from app.session.loop import SessionConfig
from app.session.pointers import CHANNEL, RejectCounter
from app.session.pushes import PUSH_TOPIC
from app.session.sources import SampleSource
from app.tracks.mcap_reader import McapContents, cut_info, is_recording, pointer_samples, push_samples, read_mcap
from controller import ControllerConfig

SETTLE_S = 0.5  # simulated after the last pointer of a plain track, so the last step can finish


def load_recording(
    path: str | pathlib.Path,
    settings: list[str] | None = None,
    cfg: SessionConfig | None = None,
    rejects: RejectCounter | None = None,
    controller: ControllerConfig | None = None,
    robot: str | None = None,
) -> tuple[SessionConfig, SampleSource, dict]:
    """The session configuration, pointer source and description of a recording or track.

    A recording brings its own configuration (metadata ``recording``); a plain pointer track
    takes ``cfg`` (default: the default controller) on its own terrain. ``cfg`` given for a
    recording replaces its configuration, ``controller`` only its controller; ``settings``
    (``KEY=VALUE``, see :mod:`app.replay.settings`) change the result. ``info`` says what the file is
    (``kind``, ``duration_s``, ``truncated``/``cut_at_s``, ``state_ticks``, ``notes``...).
    ``robot``: the robot asked for (None: the file's own; a track without one is the biped's);
    a file made for another robot is refused in one line.
    Raises :class:`TrackError` for a missing, foreign or unusable file.
    """
    contents = read_mcap(path, topics={*CHANNEL.values(), STATE_TOPIC, PUSH_TOPIC})
    return load_contents(contents, settings, cfg, rejects, controller, robot)


def _refuse_other_robot(path: object, kind: str, own: str, asked: str | None) -> None:
    if asked is not None and asked != own:
        raise TrackError(f"{path} is a {kind} for the {own} robot, not the {asked}: replay it with --robot {own}")


def load_contents(
    contents: McapContents,
    settings: list[str] | None,
    cfg: SessionConfig | None,
    rejects: RejectCounter | None,
    controller: ControllerConfig | None = None,
    robot: str | None = None,
) -> tuple[SessionConfig, SampleSource, dict]:
    """:func:`load_recording` of a file already read."""
    path = contents.path
    samples = pointer_samples(contents, rejects)
    notes: list[str] = []
    info: dict = {"path": str(path), "topics": contents.topics, **cut_info(contents)}
    meta = contents.metadata.get("recording")
    if is_recording(contents):
        assert meta is not None
        try:
            base = config_from_json(meta["session_config"], notes)
        except (KeyError, ValueError, TypeError) as exc:
            raise TrackError(f"{path}: its recorded configuration cannot be read ({exc}); re-record it") from None
        _refuse_other_robot(path, "recording", base.robot, robot)
        recorded = meta.get("robot_sha256", "")
        if recorded and recorded not in (robot_sha256(base.robot), legacy_robot_sha256(base.robot)):
            raise TrackError(
                f"{path}: recorded with another version of the {base.robot} robot (sha256 {recorded[:12]}... of "
                f"{meta.get('robot_file')}, this one is {robot_sha256(base.robot)[:12]}...); replay it with the "
                "project version that recorded it"
            )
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
        own = track.get("robot", DEFAULT_ROBOT)
        _refuse_other_robot(path, "track", own, robot)
        if cfg is not None:
            _refuse_other_robot(path, "track", own, cfg.robot)
        base = cfg or SessionConfig(robot=own)
        if controller is not None:
            base = dataclasses.replace(base, controller=controller)
        if base.sim.terrain is None:
            base = dataclasses.replace(base, sim=dataclasses.replace(base.sim, terrain=track.get("terrain", "flat")))
        info.update(kind="track", generator=track.get("generator"))
    if controller is not None and base.controller != controller:
        base = dataclasses.replace(base, controller=controller)
        if info["kind"] == "recording":
            notes.append("--config: a controller preset, not the recorded controller")
    base = base.sized()  # the robot's size-tied parameters first, then the --set changes
    if settings:
        base = apply_settings(base, settings)
        info["settings"] = list(settings)
    states = contents.messages.get(STATE_TOPIC, [])
    pushes = push_samples(contents, rejects)
    source = SampleSource(samples, pushes)
    info.update(
        pointer_samples=len(samples),
        pushes=len(pushes),
        state_ticks=len(states),
        pointer_duration_s=round(source.duration, 4),
        recorded_duration_s=round(states[-1][0] * 1e-9, 4) if states else None,
        notes=notes,
    )
    return base, source, info


# ---------------------------------------------------------------------------- verification
