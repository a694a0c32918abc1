"""A viewer that receives the page's scene but does not render it: for load and leak checks.

It speaks viser's own websocket protocol (subprotocol ``viser-v<version>``) and sends one
camera message, after which the server counts it as a connected client, like a browser.
A software-rendered browser would take most of a small machine; this takes almost nothing.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass

import msgspec
import viser
import websockets
from viser import _messages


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


async def watch(url: str, seconds: float, min_bytes: int = 0, timeout: float = 30.0) -> ViewerStats:
    """Connect to ``ws://host:port``, announce a camera and receive for ``seconds``, and
    until at least ``min_bytes`` have arrived (at most ``timeout`` s)."""
    stats = ViewerStats()
    t0 = time.monotonic()
    async with websockets.connect(
        url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None, open_timeout=timeout
    ) as ws:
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
