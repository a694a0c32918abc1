"""The page's one door into the live app: what its widgets may read and ask.

The widgets (:mod:`app.live.ui`, :mod:`app.live.gizmos`, :mod:`app.live.record_panel`) see
the app only through :class:`PageApi`. Its asks take only values the page offers and check
them again here, whoever calls: a recording by its listed name (re-listed at the ask, so a
file that vanished is refused; never a path, and never a file outside the recordings
folders), a replay speed inside its range (refused, not clamped), settings among their
choices, a foot by its side. A refused ask raises :class:`PageRefused` (one line for the
browser's notification) and is counted with the page's other refusals.
"""

from __future__ import annotations

import pathlib
from collections.abc import Callable

import numpy as np

from app.errors import AppError, TrackError
from app.live.live_app import LiveApp
from app.live.runner import Snapshot
from app.live.settings import LiveSettings
from app.paths import shipped_tracks
from app.session.pointers import SIDE_NAME, PointerMessage


class PageRefused(AppError, ValueError):
    """A page asked for something it was not offered; the message says what."""


def recording_choices(user_dir: pathlib.Path, robot: str = "biped") -> dict[str, pathlib.Path]:
    """The user's recordings (newest first), then the tracks shipped for ``robot``, by display name."""
    user = sorted(user_dir.glob("session-*.mcap"), reverse=True) if user_dir.is_dir() else []
    shipped = sorted(p for p in shipped_tracks(robot).glob("*.mcap") if not p.name.startswith("session-"))
    return {**{p.name: p for p in user}, **{f"track: {p.stem}": p for p in shipped}}


class PageApi:
    """``app`` (and the Zenoh ``bridge``, when there is one) as the page may use them.
    ``refused(what, reason, detail)`` counts a refused ask (the gate's counter)."""

    def __init__(self, app: LiveApp, bridge=None, refused: Callable[[str, str, str], None] | None = None) -> None:
        self._app, self._bridge = app, bridge
        self._refused = refused or (lambda what, reason, detail: None)

    def _refuse(self, reason: str, text: str) -> PageRefused:
        self._refused("a page's ask", reason, text)
        return PageRefused(text)

    # ------------------------------------------------------------------ what the page reads
    @property
    def snapshot(self) -> Snapshot | None:
        return self._app.loop.snapshot

    def history(self) -> list[tuple]:
        """The plots' last 10 s: (t, zmp x, y, zmp_ref x, y, com x, y) per tick."""
        return list(self._app.loop.history)

    @property
    def model(self):
        """The MuJoCo model the robot is drawn from."""
        return self._app.loop.session.sim.model

    @property
    def drawn_groups(self) -> tuple[int, ...]:
        """The geom groups that show the robot (its visual meshes, not its collision shapes)."""
        return self._app.loop.session.sim.names.drawn_groups

    @property
    def sole_half(self) -> tuple[float, float]:
        return self._app.loop.session.sim.sole_half

    @property
    def settings(self) -> LiveSettings:
        """The live settings (what Reset rebuilds)."""
        return self._app.settings

    def running(self) -> LiveSettings:
        """The settings of the session that runs (a replay runs with its own)."""
        return LiveSettings.of_session(self._app.loop.session.cfg)

    @property
    def paused(self) -> bool:
        return self._app.loop.paused

    @property
    def speed(self) -> float:
        return self._app.loop.speed

    @property
    def replay(self) -> dict | None:
        """What is being replayed (its ``path``, ``duration_s``...), None when live."""
        return self._app.replay

    def pointers(self) -> dict[str, dict]:
        """Per foot ("left", "right"): who drives it, its target, whether it is stale."""
        return self._app.mailbox.status()

    def pointer_target(self, side: str) -> np.ndarray | None:
        return self._app.mailbox.target(side)

    @property
    def pointer_refusals(self) -> int:
        return self._app.rejects.total

    def recordings(self) -> dict[str, pathlib.Path]:
        """The recordings the page lists, by the names it shows."""
        return recording_choices(self._app.recording.folder, self._app.settings.robot)

    def recording(self) -> dict:
        """The recording's status (``recording``, ``armed``, ``name``, ``bytes``, ``error``), the
        ``files`` saved, and whether Record ``restarts`` the robot (else it records a taken-over
        session from its replay's start)."""
        history = self._app.history
        return {**self._app.recording.status(), "files": list(self._app.recording.files),
                "restarts": history is None or history.too_long}  # fmt: skip

    def devices(self) -> dict | None:
        """The Zenoh devices seen (None: no Zenoh)."""
        return None if self._bridge is None else self._bridge.devices()

    @property
    def devices_allowed(self) -> bool:
        return self._bridge is None or self._bridge.devices_allowed

    def on_reset(self, fn: Callable[[], None]) -> None:
        """Call ``fn()`` (on the loop thread) after each reset or replay start."""
        self._app.on_reset.append(lambda _app: fn())

    # ------------------------------------------------------------------ what the page asks
    def set_paused(self, paused: bool) -> None:
        self._app.set_paused(bool(paused))

    def reset(self, settings: LiveSettings | None = None) -> None:
        """Restart the robot, with new ``settings`` among the choices (default: the current ones)."""
        if settings is not None:
            try:
                settings.check()
            except AppError as exc:
                raise self._refuse("not offered", str(exc)) from None
        self._app.reset(settings)

    def toggle_record(self) -> None:
        """Record (from a session start) or stop recording."""
        if self._app.recording.armed or self._app.recording.recorder is not None:
            self._app.stop_recording()
        else:
            self._app.record()

    def start_replay(self, name: str) -> dict:
        """Replay the listed recording ``name`` from its start; its description."""
        path = self.recordings().get(name) if isinstance(name, str) else None
        if path is None:
            raise self._refuse("not offered", f"no recording is listed as {str(name)[:80]!r} (deleted?)")
        real = path.resolve()
        folders = (self._app.recording.folder.resolve(), shipped_tracks(self._app.settings.robot).resolve())
        if not real.is_file() or not any(real.is_relative_to(f) for f in folders):
            raise self._refuse("not offered", f"{name} is not a file in the recordings folders")
        try:
            return self._app.start_replay(path)
        except TrackError as exc:
            raise PageRefused(str(exc)) from None

    def set_speed(self, speed: float) -> None:
        try:
            self._app.set_speed(speed)
        except ValueError as exc:
            raise self._refuse("out of range", str(exc)) from None

    def take_over(self) -> None:
        self._app.take_over()

    def take_back(self, side: str) -> None:
        """The browser drives ``side`` ("l" or "r") again, from a device."""
        if side not in SIDE_NAME:
            raise self._refuse("not offered", f"no foot {str(side)[:8]!r}")
        self._app.mailbox.claim(side, "browser")

    def allow_devices(self, allowed: bool) -> None:
        """The operator's lock over Zenoh devices: off, every device sample is refused (counted)
        and the browser takes back the feet devices drove."""
        if self._bridge is not None:
            self._bridge.devices_allowed = bool(allowed)
        if not allowed:
            for s in SIDE_NAME:
                if self._app.mailbox.owner(s) != "browser":
                    self._app.mailbox.claim(s, "browser")

    def offer_pointer(self, side: str, msg: PointerMessage) -> bool:
        """A validated pointer from the browser's gizmo for ``side``."""
        return self._app.mailbox.offer(side, msg, "browser")

    def refuse_pointer(self, side: str, source: str, raw: object, reason: str, kind: str | None = None) -> None:
        """Count (and record) a gizmo drag refused before it became a pointer."""
        self._app.mailbox.refuse(side, source, raw, reason, kind)
