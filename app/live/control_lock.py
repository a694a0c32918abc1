"""One operator at a time: the first browser that may drive drives, the others watch.

Each browser gets a line saying who drives and, when its link may drive, a button to take or
release control and the watch-only link to hand out; the operator's disconnect hands control
to the oldest remaining browser that may drive. A browser opened with the watch-only link
(``may_drive`` says no) is never the operator, whatever happens. GUI callbacks that change the
robot go through :meth:`ControlLock.operator_only`.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import viser

WATCH_ONLY_TEXT = "**Watch-only link:** you see everything; this link never drives."
WATCH_LINK_FOLDER = "Watch-only link"  # a folder of each page that may drive, closed at first


@dataclass
class ClientPanel:
    """Each browser's own control-lock line, its button and the watch-only link it may hand out
    (the last two only for a browser that may drive)."""

    text: viser.GuiMarkdownHandle
    button: viser.GuiButtonHandle | None = None
    link: viser.GuiMarkdownHandle | None = None


class ControlLock:
    def __init__(
        self,
        server: viser.ViserServer,
        may_drive: Callable[[int], bool] = lambda _cid: True,
        watch_link: Callable[[int], str] = lambda _cid: "/watch",
    ) -> None:
        self.server, self.may_drive, self.watch_link = server, may_drive, watch_link
        self.operator: int | None = None  # client id of the browser that drives
        self.panels: dict[int, ClientPanel] = {}
        self._lock = threading.Lock()
        self._refresh_lock = threading.Lock()
        self.on_change: list = []  # called with no argument when the operator changes or leaves
        server.on_client_connect(self._on_connect)
        server.on_client_disconnect(self._on_disconnect)

    def is_operator(self, client_id: int | None) -> bool:
        with self._lock:
            return client_id is not None and client_id == self.operator

    def operator_only(self, fn, on_refused=None):
        """Wrap a GUI callback so that only the operator's browser acts; a watcher is told
        (and ``on_refused()`` puts back what its click changed)."""

        def wrapped(event) -> None:
            if event.client is None or self.is_operator(event.client_id):
                fn(event)
                return
            event.client.add_notification(
                "Watching", "Another browser drives: take control first.", auto_close_seconds=3
            )
            if on_refused is not None:
                on_refused()

        return wrapped

    def _drivers(self) -> list[int]:
        return [cid for cid, p in self.panels.items() if p.button is not None]

    def _on_connect(self, client: viser.ClientHandle) -> None:
        if client.client_id not in self.server.get_clients():
            return  # gone already (see below): no widgets for a closed connection
        if self.may_drive(client.client_id):
            panel = ClientPanel(client.gui.add_markdown("", order=-3), client.gui.add_button("Take control", order=-2))
            with client.gui.add_folder(WATCH_LINK_FOLDER, order=-1, expand_by_default=False):
                panel.link = client.gui.add_markdown(
                    f"Hand it to whoever should watch: they see everything and never drive.\n\n"
                    f"`{self.watch_link(client.client_id)}`"
                )
            panel.button.on_click(lambda _e, c=client: self._take_or_release(c))
        else:
            panel = ClientPanel(client.gui.add_markdown(WATCH_ONLY_TEXT, order=-3))
        with self._lock:
            # viser runs connect and disconnect callbacks on its thread pool, so a browser that
            # leaves at once may have been seen off already: it must not get a panel, nor control.
            # viser forgets a client before it calls the disconnect callbacks, so a client still
            # listed here has its disconnect callback, which takes this lock, still to come.
            if client.client_id not in self.server.get_clients():
                return
            self.panels[client.client_id] = panel
            if self.operator is None and panel.button is not None:
                self.operator = client.client_id
        self._refresh()

    def _on_disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            self.panels.pop(client.client_id, None)
            left = self.operator == client.client_id
            if left:
                drivers = self._drivers()
                self.operator = min(drivers) if drivers else None
        if left:
            for fn in self.on_change:
                fn()
        self._refresh()

    def _take_or_release(self, client: viser.ClientHandle) -> None:
        with self._lock:
            if client.client_id not in self._drivers():
                return  # (a watch-only browser has no button; its messages never get here)
            if self.operator == client.client_id:
                others = [c for c in self._drivers() if c != client.client_id]
                self.operator = min(others) if others else client.client_id
            elif self.operator is None or self.operator not in self.panels:
                self.operator = client.client_id
            else:
                client.add_notification("Control is taken", "Another browser drives; you get control when it "
                                        "releases it or leaves.", auto_close_seconds=4)  # fmt: skip
        self._refresh()

    def _refresh(self) -> None:
        with self._refresh_lock:  # one at a time: two at once (a connect, a disconnect) could leave stale text
            with self._lock:
                items, operator, drivers = list(self.panels.items()), self.operator, len(self._drivers())
            connected = self.server.get_clients()
            for cid, panel in items:
                if cid not in connected or panel.button is None:
                    continue  # leaving (its disconnect callback comes), or watch-only (its line never changes)
                if cid == operator:
                    text = "**You are driving.** The other browsers watch."
                    label, disabled = "Release control", drivers == 1
                else:
                    text = "**Watching:** another browser drives. You get control when it leaves."
                    label, disabled = "Take control", operator is not None
                # (viser sends a property only when it changed: a refresh of every panel at each
                # connect or disconnect costs a message only where the text or button changes.)
                panel.text.content = text
                panel.button.label, panel.button.disabled = label, disabled
