"""The page's one door into the live app: what its widgets may read and ask.

The widgets (:mod:`app.live.ui`, :mod:`app.live.gizmos`, :mod:`app.live.record_panel`) see
the app only through :class:`PageApi`. Its asks take only values the page offers and check
them again here, whoever calls: a recording by its listed name (re-listed at the ask, so a
file that vanished is refused; never a path, and never a file outside the recordings
folders), a replay speed inside its range (refused, not clamped), settings among their
choices, a foot by its side. A refused ask raises :class:`PageRefused` (one line for the
browser's notification) and is counted with the page's other refusals.

A push (:meth:`PageApi.push`) is asked by direction in the robot's heading frame and size
(impulse, duration) inside :data:`PUSH_IMPULSE_NS` and :data:`PUSH_DURATION_S`, whose every
combination is a valid push message (:func:`~app.session.pushes.parse_push`); it is refused
while the robot has fallen or a replay drives it, and beyond :data:`PAGE_PUSHES_PER_S`.
"""

from __future__ import annotations

import math
import pathlib
import threading
import time
from collections.abc import Callable

import numpy as np

from app.errors import AppError, TrackError
from app.live.live_app import LiveApp
from app.live.runner import Snapshot
from app.live.settings import LiveSettings
from app.paths import shipped_tracks
from app.session.pointers import SIDE_NAME, PointerMessage
from app.session.pushes import MAX_FORCE_N, InvalidPush, parse_push

# A push from the page, in the robot's heading frame (x forward, y left).
PUSH_DIRECTIONS: dict[str, tuple[float, float]] = {
    "forward": (1.0, 0.0), "back": (-1.0, 0.0), "left": (0.0, 1.0), "right": (0.0, -1.0),
}  # fmt: skip
PUSH_DURATION_S = (0.05, 2.0)  # [s] (a push message allows (0, 2])
PUSH_IMPULSE_NS = (1.0, MAX_FORCE_N * PUSH_DURATION_S[0])  # [N s]: any impulse over any duration is <= 2000 N
PAGE_PUSHES_PER_S = 5  # accepted from the page in any second of wall clock (as from one Zenoh device)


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
        self.pushes_accepted = 0
        self._push_times: list[float] = []  # wall clock of the page's pushes in the last second
        self._push_lock = threading.Lock()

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

    # ------------------------------------------------------------------ pushes
    def refuse_push(self, reason: str, text: str) -> PageRefused:
        """Count a push the page may not give (a watcher's click, say); the refusal to raise or show."""
        return self._refuse(reason, text)

    def heading(self) -> float:
        """The robot's heading [rad]: the mean of its soles' headings (0 before the first tick)."""
        snap = self.snapshot
        if snap is None:
            return 0.0
        yaw = snap.feet_yaw
        return math.atan2(math.sin(yaw["l"]) + math.sin(yaw["r"]), math.cos(yaw["l"]) + math.cos(yaw["r"]))

    def push(self, direction: str, impulse: float, duration: float) -> tuple[float, float, float]:
        """Push the robot's base ``direction`` (one of :data:`PUSH_DIRECTIONS`, in its heading
        frame) with ``impulse`` [N s] spread over ``duration`` [s]: a horizontal force of
        ``impulse / duration`` [N] from the loop's next tick. Returns the force (world frame)."""
        if direction not in PUSH_DIRECTIONS:
            raise self._refuse("not offered", f"no push direction {str(direction)[:20]!r}")
        for name, v, (lo, hi), unit in (("impulse", impulse, PUSH_IMPULSE_NS, "N s"),
                                        ("duration", duration, PUSH_DURATION_S, "s")):  # fmt: skip
            if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:  # (NaN too)
                raise self._refuse("out of range", f"a push {name} is {lo:g} to {hi:g} {unit}, not {str(v)[:20]}")
        snap = self.snapshot
        if snap is not None and snap.fell:
            raise self._refuse("fallen", "the robot has fallen: press Reset")
        if self._app.replay is not None:
            raise self._refuse("replaying", "a replay drives the robot: take over first")
        now = time.monotonic()
        with self._push_lock:
            self._push_times = [t for t in self._push_times if now - t < 1.0]
            if len(self._push_times) >= PAGE_PUSHES_PER_S:
                raise self._refuse("push flood", f"more than {PAGE_PUSHES_PER_S} pushes a second")
            self._push_times.append(now)
        h, (fwd, left) = self.heading(), PUSH_DIRECTIONS[direction]
        size = float(impulse) / float(duration)
        force = [size * (fwd * math.cos(h) - left * math.sin(h)), size * (fwd * math.sin(h) + left * math.cos(h)), 0.0]
        try:
            push = parse_push({"force": force, "duration": float(duration)})
        except InvalidPush as exc:  # (the ranges above make every push valid)
            raise self._refuse("out of range", str(exc)) from None
        self._app.mailbox.offer_push(push, "browser")
        self.pushes_accepted += 1
        return push.force
