"""The one module that reaches into viser (1.1) and the websockets server under it.

viser serves its page and its websocket from one ``websockets`` server and offers no hook
for either. :class:`ViserGuard` puts a :class:`~app.live.page_gate.PageGate` in front of them:

- viser's ``websockets.asyncio.server.Server`` (the one running on viser's event loop) is
  found once at start, and the process_request (viser's page server) that its connections'
  opening handshake calls is wrapped (websockets 16 keeps it on the server, 17 in a closure:
  the hook is on ``ServerConnection.handshake``, for the guarded servers only): every HTTP
  request and websocket handshake gets the gate's verdict first, and connections made
  before the guard was in place are closed;
- each accepted websocket's ``recv`` is wrapped: viser's message loop reads through it, so a
  message the gate refuses is dropped before viser decodes or dispatches it, and a page over
  its message budget is not read from until it refills (a page's messages are also capped at
  64 kB instead of viser's 50 MB);
- what the page offers is read from viser's own tables: its GUI handles by uuid (the
  server's and each browser's), its gizmos by name, its connections by client id; a widget
  value refused is put back on the page that changed it (a watch-only page's checkbox).

Every internal used is looked up when the guard is installed: a viser that moved one fails
at start with :class:`HookError` (the server never runs unguarded);
tests/test_security_hook.py says which.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import gc
import io
import math
import weakref
from collections.abc import Callable

import viser
import websockets.asyncio.server
from viser import _messages
from websockets.asyncio.server import ServerConnection
from websockets.datastructures import Headers
from websockets.http11 import Request, Response

from app.errors import AppError
from app.live.access import DRIVE
from app.live.page_gate import Connection, PageGate
from app.live.page_messages import MAX_BYTES, Offer, Page

_KINDS = (
    (viser.GuiButtonHandle, "button"),
    (viser.GuiCheckboxHandle, "checkbox"),
    (viser.GuiDropdownHandle, "dropdown"),
    (viser.GuiSliderHandle, "slider"),
    (viser.GuiNumberHandle, "number"),
)


class HookError(AppError):
    """viser changed where the page's access checks hook in: the server does not start."""


class SharingViserServer(viser.ViserServer):
    """A viser server that tells ``on_share(url)`` of the public share URL it opened (``serve
    --share``: that URL's origin then needs letting in)."""

    on_share: Callable[[str], None] | None = None

    def request_share_url(self, verbose: bool = True) -> str | None:
        url = super().request_share_url(verbose)
        if url is not None and self.on_share is not None:
            self.on_share(url)
        return url

    def stop(self) -> None:
        """viser's stop, then up to 5 s more for its server thread to end (viser gives it 1 s,
        which a loaded machine overruns: its port stayed bound, and its "Server stopped" line was
        printed into whatever the process printed next, a test's ``bench --json`` among them).
        Not longer: after a flood of messages on a loaded machine the thread was still alive
        after 30 s (the guard holds an over-budget page's messages back; measured 4 ms idle)."""
        super().stop()
        thread = getattr(getattr(self, "_websock_server", None), "_server_thread", None)
        if thread is not None:
            thread.join(timeout=5.0)


def quiet_viser_server(host: str, port: int) -> SharingViserServer:
    """A viser server without viser's banner (it prints the page's URL without its token)."""
    with contextlib.redirect_stdout(io.StringIO()):
        return SharingViserServer(host=host, port=port, verbose=False)


def _internal(obj: object, name: str):
    try:
        return getattr(obj, name)
    except AttributeError:
        raise HookError(
            f"viser {viser.__version__} has no {type(obj).__name__}.{name}: the page's access checks cannot be "
            "installed (this project pins viser 1.1; see app/live/viser_hook.py)"
        ) from None


def _websockets_server(server: viser.ViserServer) -> websockets.asyncio.server.Server:
    """The websockets server that runs on ``server``'s event loop."""
    loop = _internal(_internal(server, "_websock_server"), "_background_event_loop")
    servers = [o for o in gc.get_objects() if type(o) is websockets.asyncio.server.Server]  # (not a weak proxy)
    found = [o for o in servers if o.get_loop() is loop]
    if len(found) != 1:
        raise HookError(
            f"viser {viser.__version__}: found {len(found)} websockets servers serving its page, not one: the "
            "page's access checks cannot be installed (see app/live/viser_hook.py)"
        )
    return found[0]


# The guard of each guarded websockets server; every other server's handshakes go untouched.
_GUARDS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_HANDSHAKE = ServerConnection.handshake


async def _guarded_handshake(connection: ServerConnection, process_request=None, *args, **kwargs):
    """``ServerConnection.handshake`` with a guarded server's process_request behind its gate."""
    guard = _GUARDS.get(connection.server)
    if guard is not None:
        inner = process_request
        process_request = lambda c, request: guard._process_request(inner, c, request)  # noqa: E731
    return await _HANDSHAKE(connection, process_request, *args, **kwargs)


class ViserGuard:
    """``gate`` in front of ``server``: requests, handshakes and every incoming message."""

    def __init__(self, server: viser.ViserServer, gate: PageGate) -> None:
        self.server, self.gate = server, gate
        self._ws = _websockets_server(server)
        self._live = _internal(server._websock_server, "_live_connections")  # client id -> connection
        self._gui = _internal(server.gui, "_gui_input_handle_from_uuid")
        self._gizmos = _internal(server.scene, "_handle_from_transform_controls_name")
        self._states: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # connection -> Connection
        gate.page = Page(self._widget, lambda: set(self._gizmos), share=gate.share)
        if isinstance(server, SharingViserServer):
            server.on_share = gate.allow_share
        before = list(self._ws.connections)
        _GUARDS[self._ws] = self
        ServerConnection.handshake = _guarded_handshake
        for connection in before:  # made while nothing checked them
            self._ws.get_loop().call_soon_threadsafe(connection.transport.abort)

    # ------------------------------------------------------------------ what a page's client may do
    def connection(self, client_id: int | None) -> Connection | None:
        """The gate's record of a connected browser (None once it has gone)."""
        websocket = self._live.get(client_id)
        return None if websocket is None else self._states.get(websocket)

    def may_drive(self, client_id: int | None) -> bool:
        """Whether this browser's link may ever drive (a watch-only link never does)."""
        conn = self.connection(client_id)
        return conn is not None and conn.role == DRIVE

    def watch_link(self, client_id: int | None) -> str:
        return self.gate.watch_link(self.connection(client_id))

    # ------------------------------------------------------------------ the hooks
    def _process_request(self, inner, connection, request: Request) -> Response | None:
        if request.headers.get("Upgrade", "").lower() == "websocket":
            conn = self.gate.websocket(request.path, request.headers)
            if conn is None:
                return _response(403, {"Content-Type": "text/plain"}, b"refused: open the URL serve printed")
            self._guard(connection, conn)
            return None if inner is None else inner(connection, request)
        answer = self.gate.http(request.path, request.headers)
        if not answer.serve:
            return _response(answer.status, answer.headers, answer.body)
        response = None if inner is None else inner(connection, dataclasses.replace(request, path=answer.path))
        if response is not None:
            for name, value in answer.headers.items():
                response.headers[name] = value
        return response

    def _guard(self, connection, conn: Connection) -> None:
        self._states[connection] = conn
        connection.protocol.max_message_size = MAX_BYTES
        recv = connection.recv

        async def guarded_recv(decode: bool | None = None):
            while True:
                data = await recv(decode)
                if conn.client_id is None:
                    conn.client_id = next((cid for cid, c in self._live.items() if c is connection), None)
                refusal = self.gate.refuse(conn, data)
                if refusal is None:
                    return data
                if refusal.widget is not None:
                    self._put_back(conn, refusal.widget)
                # over its budget: read nothing until it refills (websockets then stops reading the
                # socket, and the rest waits on the sender's side); else let the loop run others
                await asyncio.sleep(self.gate.backoff(conn))

        connection.recv = guarded_recv

    def _handle(self, client_id: int | None, uuid: str):
        """The GUI handle ``uuid`` of the server's page or of that browser's own widgets."""
        handle = self._gui.get(uuid)
        if handle is None and client_id is not None and (client := self.server.get_clients().get(client_id)):
            handle = _internal(client.gui, "_gui_input_handle_from_uuid").get(uuid)
        return handle

    def _put_back(self, conn: Connection, uuid: str) -> None:
        """The page changed a widget's value on its side and was refused: show it the real one."""
        handle, client = self._handle(conn.client_id, uuid), self.server.get_clients().get(conn.client_id)
        if handle is not None and client is not None and not isinstance(handle, viser.GuiButtonHandle):
            update = _messages.GuiUpdateMessage(uuid, {"value": handle.value})
            _internal(client, "_websock_connection").queue_message(update)

    def _widget(self, client_id: int | None, uuid: str) -> Offer | None:
        handle = self._handle(client_id, uuid)
        if handle is None:
            return None
        enabled = bool(handle.visible) and not bool(getattr(handle, "disabled", False))
        kind = next((k for cls, k in _KINDS if isinstance(handle, cls)), type(handle).__name__)
        if kind == "dropdown":
            return Offer(kind, enabled, options=tuple(handle.options))
        if kind in ("slider", "number"):
            low = handle.min if handle.min is not None else -math.inf
            high = handle.max if handle.max is not None else math.inf
            return Offer(kind, enabled, low=low, high=high)
        return Offer(kind, enabled)


def _response(status: int, headers: dict[str, str], body: bytes) -> Response:
    reason = "Forbidden" if status == 403 else "OK"
    return Response(status, reason, Headers({**headers, "Content-Length": str(len(body))}), body)
