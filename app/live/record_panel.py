"""The page's "Record and replay" panel: Record / Stop, a recordings list, play, speed,
restart and take over. Callbacks only ask the :class:`~app.live.page_api.PageApi`."""

from __future__ import annotations

import pathlib
from collections.abc import Callable
from dataclasses import dataclass

import viser

from app.live.page_api import PageApi, PageRefused
from app.live.settings import SPEEDS
from app.paths import resolve_track


@dataclass
class RecordHandles:
    record: viser.GuiButtonHandle
    record_status: viser.GuiMarkdownHandle
    files: viser.GuiDropdownHandle
    play: viser.GuiButtonHandle
    speed: viser.GuiSliderHandle
    take_over: viser.GuiButtonHandle
    replay_status: viser.GuiMarkdownHandle


def _size(n: int) -> str:
    return f"{n / 1e6:.1f} MB" if n >= 1e5 else f"{n / 1e3:.0f} kB"


def notify_refused(client: viser.ClientHandle | None, title: str, exc: PageRefused) -> None:
    if client is not None:
        client.add_notification(title, str(exc), color="red", auto_close_seconds=8.0)


class RecordPanel:
    def __init__(self, gui: viser.GuiApi, page: PageApi, guard: Callable) -> None:
        """``guard(fn)`` wraps a callback so that only the operator's browser acts."""
        self.page = page
        self.choices = page.recordings()
        with gui.add_folder("Record and replay"):
            h = RecordHandles(
                record=gui.add_button("Record (restarts the robot)", icon=viser.Icon.PLAYER_RECORD),
                record_status=gui.add_markdown("Not recording."),
                files=gui.add_dropdown("Recording", tuple(self.choices) or ("(none)",)),
                play=gui.add_button("Replay from the start", icon=viser.Icon.PLAYER_PLAY),
                speed=gui.add_slider("Replay speed", min=SPEEDS[0], max=SPEEDS[1], step=0.25, initial_value=1.0),
                take_over=gui.add_button("Take over: drive from here", icon=viser.Icon.HAND_GRAB, disabled=True),
                replay_status=gui.add_markdown("Live: the browser and the devices drive."),
            )
        self.h = h
        self._replayed: str | None = None  # the replay the list last followed
        self._saved = 0  # the files saved when the list last followed one
        h.record.on_click(guard(lambda _e: page.toggle_record()))
        h.play.on_click(guard(lambda e: self._play(e.client)))
        h.speed.on_update(guard(lambda e: self._set_speed(e.client)))
        h.take_over.on_click(guard(lambda _e: page.take_over()))

    def _select(self, path: pathlib.Path) -> None:
        name = next((n for n, p in self.choices.items() if p.resolve() == path.resolve()), None)
        if name is not None and self.h.files.value != name:
            self.h.files.value = name

    def _play(self, client: viser.ClientHandle | None) -> None:
        if not self.choices:
            return  # the list says "(none)"
        try:
            self.page.start_replay(self.h.files.value)
            self.page.set_speed(self.h.speed.value)
        except PageRefused as exc:
            notify_refused(client, "Cannot replay", exc)

    def _set_speed(self, client: viser.ClientHandle | None) -> None:
        try:
            self.page.set_speed(self.h.speed.value)
        except PageRefused as exc:
            notify_refused(client, "Replay speed", exc)

    def write(self) -> None:
        """Refresh the texts and the list (the UI thread, a few times a second)."""
        h, st = self.h, self.page.recording()
        files = st["files"]
        if st.get("error"):
            h.record_status.content = f"**Recording failed:** {st['error']}"
        elif st["recording"]:
            h.record_status.content = f"Recording **{st['name']}**: {_size(st['bytes'])}"
        elif st["armed"]:
            h.record_status.content = "Recording starts with the next session start."
        else:
            h.record_status.content = f"Saved {files[-1].name}." if files else "Not recording."
        recording = st["recording"] or st["armed"]
        idle = "Record (restarts the robot)" if st["restarts"] else "Record from the replay's start"
        h.record.label = "Stop recording" if recording else idle
        h.record.icon = viser.Icon.PLAYER_STOP if recording else viser.Icon.PLAYER_RECORD
        choices = self.page.recordings()
        if choices.keys() != self.choices.keys():
            self.choices = choices
            h.files.options = tuple(choices) or ("(none)",)
        # The list follows what happens: a replay that starts, a file just saved.
        replay = self.page.replay
        replayed = replay["path"] if replay else None
        if replayed is not None and replayed != self._replayed:
            self._select(resolve_track(replayed))
        self._replayed = replayed
        if not recording and len(files) != self._saved:
            self._saved = len(files)
            self._select(files[-1])
        h.take_over.disabled = replay is None
        h.replay_status.content = (
            "Live: the browser and the devices drive."
            if replay is None
            else f"Replaying **{pathlib.Path(replay['path']).name}** at x{self.page.speed:g}: "
            "press Take over to drive from here."
        )
