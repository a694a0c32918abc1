"""Pages that do not render: for load and leak checks, and for checks as an attacker would.

They speak viser's own websocket protocol (subprotocol ``viser-v<version>``, the page's
token in the URL's query) and send one camera message, after which the server counts them
as connected clients, like a browser. A software-rendered browser would take most of a
small machine; these take almost nothing. :class:`PageClient` also reads the scene it
receives (8 bytes size, 8 bytes compressed size, a zstd-compressed msgpack of messages,
then binary buffers) to find the page's widgets by label, and sends what a page may, or
anything else.
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import time
from dataclasses import dataclass, field

import msgspec
import viser
import websockets
import zstandard
from viser import _messages

SUBPROTOCOL = f"viser-v{viser.__version__}"


@dataclass
class ViewerStats:
    messages: int = 0
    bytes: int = 0
    seconds: float = 0.0


def _camera_message() -> bytes:
    msg = _messages.ViewerCameraMessage(
        wxyz=(1.0, 0.0, 0.0, 0.0),
        position=(1.5, -1.5, 1.0),
        fov=1.0,
        near=0.01,
        far=100.0,
        image_height=720,
        image_width=1280,
        look_at=(0.0, 0.0, 0.5),
        up_direction=(0.0, 0.0, 1.0),
    )
    return msgspec.msgpack.encode(msg.as_serializable_dict())


def decode_frame(data: bytes) -> list[dict]:
    """The messages of one frame the server sent."""
    size, compressed = int.from_bytes(data[:8], "little"), int.from_bytes(data[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(data[16 : 16 + compressed], max_output_size=size)
    return msgspec.msgpack.decode(inner)["messages"]


def connect(url: str, origin: str | None = None, timeout: float = 30.0):
    """A websocket to a page's server (``ws://HOST:PORT/?token=...``), as a page opens it."""
    return websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None, open_timeout=timeout, origin=origin)


async def watch(url: str, seconds: float, min_bytes: int = 0, timeout: float = 30.0) -> ViewerStats:
    """Connect to ``url``, announce a camera and receive for ``seconds``, and until at least
    ``min_bytes`` have arrived (at most ``timeout`` s)."""
    stats = ViewerStats()
    t0 = time.monotonic()
    async with connect(url, timeout=timeout) as ws:
        await ws.send(_camera_message())
        while (now := time.monotonic()) - t0 < timeout and (now - t0 < seconds or stats.bytes < min_bytes):
            wait = max(t0 + seconds - now, 0.05)
            try:
                data = await asyncio.wait_for(ws.recv(), timeout=wait)
            except TimeoutError:
                continue
            stats.messages += 1
            stats.bytes += len(data)
    stats.seconds = time.monotonic() - t0
    return stats


async def watch_many(url: str, n: int, seconds: float) -> list[ViewerStats]:
    return list(await asyncio.gather(*(watch(url, seconds) for _ in range(n))))


async def cycles(url: str, n: int, stay_s: float = 0.1, scene_bytes: int = 100_000) -> list[ViewerStats]:
    """``n`` times, one viewer after another: connect, receive the scene (``scene_bytes``)
    and ``stay_s`` of updates, disconnect."""
    return [await watch(url, stay_s, scene_bytes) for _ in range(n)]


@dataclass
class PageClient:
    """A page without a browser on an open websocket ``ws``: it keeps reading what the server
    sends (the widgets by label in :attr:`widgets`) and sends messages of its choosing."""

    ws: object
    widgets: dict[str, dict] = field(default_factory=dict)  # label -> the widget's uuid and properties
    gizmos: set[str] = field(default_factory=set)
    updates: collections.Counter = field(default_factory=collections.Counter)  # uuid -> updates received
    lighting: dict[str, dict] = field(default_factory=dict)  # the environment map and lights messages, by type
    scene_sent: bool = False  # viser has sent the scene a page gets as it connects
    frames: int = 0
    _reader: asyncio.Task | None = None

    async def start(self) -> PageClient:
        await self.ws.send(_camera_message())
        self._reader = asyncio.create_task(self._read())
        return self

    async def _read(self) -> None:
        props: dict[str, dict] = {}  # uuid -> the widget's properties, as created and updated
        async for data in self.ws:
            self.frames += 1
            for m in decode_frame(data):
                if m["type"] == "GuiUpdateMessage" and m.get("uuid") in props:
                    props[m["uuid"]].update(m.get("updates", {}))
                    self.updates[m["uuid"]] += 1
                elif m["type"].startswith("Gui") and isinstance(m.get("props"), dict) and "uuid" in m:
                    props[m["uuid"]] = {"value": m.get("value"), **m["props"]}
                elif m["type"] == "TransformControlsMessage":
                    self.gizmos.add(m["name"])
                elif m["type"] in ("EnvironmentMapMessage", "EnableLightsMessage"):
                    self.lighting[m["type"]] = m
                elif m["type"] == "ReplayDoneMessage":
                    self.scene_sent = True
            self.widgets = {p["label"]: {"uuid": u, **p} for u, p in props.items() if isinstance(p.get("label"), str)}

    async def wait_for_widget(self, label: str, timeout: float = 30.0) -> str:
        """The uuid of the widget labelled ``label``, once the page has it."""
        deadline = time.monotonic() + timeout
        while label not in self.widgets:
            if time.monotonic() > deadline:
                raise TimeoutError(f"no widget {label!r} on the page (it has {sorted(self.widgets)})")
            await asyncio.sleep(0.02)
        return self.widgets[label]["uuid"]

    async def send(self, message: dict) -> None:
        await self.ws.send(msgspec.msgpack.encode(message))

    async def set_value(self, label: str, value: object) -> None:
        """What a page sends for a click (``True`` on a button) or a choice."""
        await self.send({"type": "GuiUpdateMessage", "uuid": await self.wait_for_widget(label),
                         "updates": {"value": value}})  # fmt: skip

    async def drag(self, gizmo: str, position, wxyz=(1.0, 0.0, 0.0, 0.0)) -> None:
        """One update of a gizmo drag, as the page sends it."""
        for kind in ("TransformControlsDragStartMessage", "TransformControlsUpdateMessage"):
            msg = {"type": kind, "name": gizmo, "owner": ""}
            if kind == "TransformControlsUpdateMessage":
                msg.update(position=[float(v) for v in position], wxyz=[float(v) for v in wxyz])
            await self.send(msg)

    async def close(self) -> None:
        if self._reader is not None:
            self._reader.cancel()
        await self.ws.close()


def drag_message(gizmo: str, position) -> bytes:
    """One gizmo update, encoded (for a flood)."""
    return msgspec.msgpack.encode({"type": "TransformControlsUpdateMessage", "name": gizmo, "owner": "",
                                   "position": [float(v) for v in position], "wxyz": [1.0, 0.0, 0.0, 0.0]})  # fmt: skip


async def flood(url: str, rate: float, seconds: float, message: bytes) -> dict:
    """For ``seconds``, send ``message`` ``rate`` times a second from one page that may drive
    (reading what the server sends meanwhile), as fast as the server lets it; then drop the
    connection. How many it tried, how many it got into the socket, over how long."""
    ws = await connect(url)
    page = await PageClient(ws).start()
    await asyncio.sleep(0.5)  # connected, the scene arriving
    sent, t0 = 0, time.monotonic()

    async def pump() -> None:
        nonlocal sent
        while True:
            due = int((time.monotonic() - t0) * rate)
            while sent < due:
                await ws.send(message)
                sent += 1
            await asyncio.sleep(0.001)

    with contextlib.suppress(TimeoutError):
        await asyncio.wait_for(pump(), seconds)
    elapsed = time.monotonic() - t0
    page._reader.cancel()
    ws.transport.abort()  # (a close would wait behind what the server has not read)
    return {"tried": round(rate * seconds), "sent": sent, "seconds": elapsed}
