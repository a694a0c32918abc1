"""A TCP proxy on loopback that makes a link lag, jitter, stall and drop (the tests' netem).

This machine's kernel has no netem, so the network tests put this proxy between a Zenoh
device and the server: the device connects to :attr:`NetProxy.endpoint`, the proxy to the
server's port. Each direction is delayed on its own, chunk by chunk as the bytes arrive:

- ``delay_s`` plus a jitter drawn uniformly from ``[-jitter_s, +jitter_s]`` (seeded), never
  overtaking the chunk before it (a TCP stream keeps its order: late chunks bunch up);
- :meth:`stall` holds everything in both directions for a while, then releases what waited
  at once (the burst TCP delivers after a stall);
- :meth:`drop` closes every connection (and refuses new ones for ``down_s``): the client's
  Zenoh session then reconnects by itself.

Test code only: it binds 127.0.0.1 and forwards to 127.0.0.1, runs on an asyncio loop in
a daemon thread of its own, and stops by itself after ``lifetime_s`` (or :meth:`close`).
"""

from __future__ import annotations

import asyncio
import collections
import contextlib
import random
import threading
import time
from dataclasses import dataclass

HOST = "127.0.0.1"
CHUNK = 65536
MAX_QUEUED = 16 * 1024 * 1024  # bytes held per direction before the proxy gives up on the connection


@dataclass
class ProxyStats:
    connections: int = 0  # accepted and forwarded
    refused: int = 0  # accepted while down, closed at once
    dropped: int = 0  # closed by drop()
    chunks: int = 0
    largest_burst: int = 0  # most chunks written back to back (after a stall)


class NetProxy:
    """``127.0.0.1:port`` -> ``127.0.0.1:upstream_port``, with a delay, jitter, stalls and drops."""

    def __init__(
        self, upstream_port: int, delay_s: float = 0.0, jitter_s: float = 0.0, seed: int = 0, lifetime_s: float = 120.0
    ) -> None:
        self.upstream_port = upstream_port
        self.delay_s, self.jitter_s = delay_s, jitter_s
        self.lifetime_s = lifetime_s
        self.stats = ProxyStats()
        self._rng = random.Random(seed)
        self._stall_until = 0.0  # loop time
        self._down_until = 0.0
        self._conns: set[tuple[asyncio.StreamWriter, asyncio.StreamWriter]] = set()
        self._handlers: set[asyncio.Task] = set()
        self._loop = asyncio.new_event_loop()
        self._ready = threading.Event()
        self._done: asyncio.Event | None = None
        self.port = 0
        self._thread = threading.Thread(target=self._run, name="netproxy", daemon=True)
        self._thread.start()
        if not self._ready.wait(10):
            raise RuntimeError("the proxy did not start")

    @property
    def endpoint(self) -> str:
        return f"tcp/{HOST}:{self.port}"

    # ------------------------------------------------------------------ control (any thread)
    def _call(self, fn, *args) -> float:
        """Run ``fn(*args)`` on the proxy's loop; the time.monotonic() at which it ran (the
        loop's clock too), once it has."""
        ran: list[float] = []
        done = threading.Event()

        def run() -> None:
            fn(*args)
            ran.append(time.monotonic())
            done.set()

        self._loop.call_soon_threadsafe(run)
        if not done.wait(10):
            raise RuntimeError("the proxy's loop does not answer")
        return ran[0]

    def set_link(self, delay_s: float, jitter_s: float = 0.0) -> float:
        """Each way from now on (chunks already in flight keep theirs); when it took effect."""
        return self._call(self._set_link, delay_s, jitter_s)

    def _set_link(self, delay_s: float, jitter_s: float) -> None:
        self.delay_s, self.jitter_s = delay_s, jitter_s

    def stall(self, duration_s: float) -> float:
        """Hold every byte, both ways, for ``duration_s``, then release what waited at once;
        returns when the stall began (time.monotonic())."""
        return self._call(self._stall, duration_s)

    def _stall(self, duration_s: float) -> None:
        self._stall_until = self._loop.time() + duration_s

    def drop(self, down_s: float = 0.0) -> float:
        """Close every connection now, and refuse new ones for ``down_s``; when it did."""
        return self._call(self._drop, down_s)

    def _drop(self, down_s: float) -> None:
        self._down_until = self._loop.time() + down_s
        for a, b in list(self._conns):
            self.stats.dropped += 1
            a.transport.abort()
            b.transport.abort()
        self._conns.clear()

    def close(self) -> None:
        if self._thread.is_alive() and self._done is not None:
            self._loop.call_soon_threadsafe(self._done.set)
            self._thread.join(10)

    def __enter__(self) -> NetProxy:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ the loop (its thread)
    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_until_complete(self._main())
        finally:
            self._loop.close()

    async def _main(self) -> None:
        self._done = asyncio.Event()
        server = await asyncio.start_server(self._accept, HOST, 0)
        self.port = server.sockets[0].getsockname()[1]
        self._ready.set()
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(self._done.wait(), self.lifetime_s)  # stops by itself
        server.close()
        self._drop(0.0)
        await server.wait_closed()
        await asyncio.gather(*self._handlers, return_exceptions=True)

    async def _accept(self, c_reader: asyncio.StreamReader, c_writer: asyncio.StreamWriter) -> None:
        task = asyncio.current_task()
        self._handlers.add(task)
        task.add_done_callback(self._handlers.discard)
        if self._loop.time() < self._down_until:
            self.stats.refused += 1
            c_writer.transport.abort()
            return
        try:
            s_reader, s_writer = await asyncio.open_connection(HOST, self.upstream_port)
        except OSError:
            c_writer.transport.abort()
            return
        self.stats.connections += 1
        pair = (c_writer, s_writer)
        self._conns.add(pair)
        try:  # each way ends on its own: what a closing device sent still arrives, late
            await asyncio.gather(self._pipe(c_reader, s_writer), self._pipe(s_reader, c_writer))
        finally:
            self._conns.discard(pair)
            c_writer.transport.abort()
            s_writer.transport.abort()

    def _due(self, last_due: float) -> float:
        d = max(0.0, self.delay_s + self._rng.uniform(-self.jitter_s, self.jitter_s))
        return max(self._loop.time() + d, last_due)  # never overtakes the chunk before

    async def _pipe(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        """Forward ``reader`` to ``writer``, each chunk at its due time (or at the stall's end)."""
        queue: collections.deque[tuple[float, bytes]] = collections.deque()
        arrived = asyncio.Event()
        held, ended = 0, False

        async def read() -> None:
            nonlocal held, ended
            last_due = 0.0
            try:
                while data := await reader.read(CHUNK):
                    last_due = self._due(last_due)
                    queue.append((last_due, data))
                    held += len(data)
                    if held > MAX_QUEUED:
                        raise OSError("the proxy holds too much: the other end does not read")
                    arrived.set()
            finally:
                ended = True
                arrived.set()

        async def write() -> None:
            nonlocal held
            while (queue or not ended) and not writer.transport.is_closing():  # closing: dropped
                if not queue:
                    arrived.clear()
                    await arrived.wait()
                    continue
                while (wait := max(queue[0][0], self._stall_until) - self._loop.time()) > 0:
                    await asyncio.sleep(wait)
                burst, now = 0, self._loop.time()
                while not writer.transport.is_closing() and queue and queue[0][0] <= now and self._stall_until <= now:
                    _, data = queue.popleft()
                    writer.write(data)
                    held -= len(data)
                    burst += 1
                self.stats.chunks += burst
                self.stats.largest_burst = max(self.stats.largest_burst, burst)
                await writer.drain()
            writer.close()  # the other end sees this one's close

        tasks = [asyncio.ensure_future(read()), asyncio.ensure_future(write())]
        try:
            await asyncio.gather(*tasks)
        except OSError:  # a reset, or too much held: this way ends, the connection with it
            writer.transport.abort()
        finally:
            for t in tasks:
                t.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
