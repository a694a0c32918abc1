"""Helpers of the Zenoh tests: a headless live server in a subprocess, a state watcher, free ports.

Run as a script it is the server: ``python tests/zenoh_harness.py [Zenoh options]`` starts the
live server of ``biped-teleop serve`` (viser on a free port, the live loop, the mailbox and
the Zenoh bridge), prints ``READY`` and runs until its stdin closes.
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import os
import pathlib
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable

ROOT = pathlib.Path(__file__).resolve().parent.parent
PYTHON = sys.executable
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONUNBUFFERED": "1"}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(cond: Callable[[], object], timeout: float, what: str, poll: float = 0.01):
    """``cond()``'s first truthy value within ``timeout`` s, else AssertionError naming ``what``."""
    deadline = time.monotonic() + timeout
    while True:
        v = cond()
        if v:
            return v
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(poll)


@functools.cache
def serve_takes_zenoh() -> bool:
    """Whether ``biped-teleop serve`` has the Zenoh options (the lead wires them)."""
    sys.path.insert(0, str(ROOT))
    from app.cli import build_parser

    try:
        with contextlib.redirect_stderr(io.StringIO()):
            args = build_parser().parse_args(["serve", "--zenoh-listen", "tcp/127.0.0.1:1"])
    except SystemExit:
        return False
    return not getattr(args, "no_zenoh", True)


def server_command(*zenoh_args: str) -> list[str]:
    """``biped-teleop serve --port 0 ZENOH_ARGS`` once serve takes them, else this harness."""
    if serve_takes_zenoh():
        return [PYTHON, "-m", "app.cli", "serve", "--port", "0", *zenoh_args]
    return [PYTHON, str(pathlib.Path(__file__)), *zenoh_args]


class Server:
    """``biped-teleop serve`` (or the harness) in a subprocess, Zenoh on a free loopback port."""

    def __init__(self, *extra: str, port: int | None = None, prefix: str = "biped") -> None:
        self.port = port or free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self.prefix = prefix
        args = ["--zenoh-listen", self.endpoint, "--zenoh-prefix", prefix, *extra]
        self.proc = subprocess.Popen(
            server_command(*args),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=ENV,
            cwd=ROOT,
        )
        self.lines: list[str] = []
        self._ready = threading.Event()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))
            if line.startswith("READY") or line.startswith("biped-teleop: open http"):
                self._ready.set()

    def wait_ready(self, timeout: float = 30.0) -> Server:
        deadline = time.monotonic() + timeout
        while not self._ready.wait(0.05):
            if self.proc.poll() is not None:
                raise AssertionError(f"server exited {self.proc.returncode}: {self.proc.stderr.read()[-2000:]}")
            if time.monotonic() > deadline:
                raise AssertionError("server not ready in time")
        return self

    def close(self) -> str:
        """Stop the server; its stderr."""
        if self.proc.poll() is None:
            try:
                self.proc.stdin.close()  # the harness stops when its stdin closes, serve on SIGTERM
                self.proc.terminate()
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        return self.proc.stderr.read()

    def __enter__(self) -> Server:
        return self.wait_ready()

    def __exit__(self, *exc) -> None:
        self.close()


class StateWatcher:
    """Collects ``PREFIX/state`` messages in the test process (a Zenoh peer connecting to ``endpoint``)."""

    def __init__(self, endpoint: str, prefix: str = "biped") -> None:
        import zenoh

        from app.live.zenoh_config import open_session, zenoh_config

        self.session = open_session(zenoh_config(connect=[endpoint], default_listen=[], mode="client"))
        self.states: list[tuple[float, dict]] = []  # (receive time, message)
        self._lock = threading.Lock()
        self.sub = self.session.declare_subscriber(f"{prefix}/state", self._on)
        self.zenoh = zenoh

    def _on(self, sample) -> None:
        msg = json.loads(sample.payload.to_bytes())
        with self._lock:
            self.states.append((time.monotonic(), msg))

    def latest(self) -> dict | None:
        with self._lock:
            return self.states[-1][1] if self.states else None

    def since(self, t0: float) -> list[dict]:
        with self._lock:
            return [m for t, m in self.states if t >= t0]

    def close(self) -> None:
        self.session.close()

    def __enter__(self) -> StateWatcher:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def modes_of(states: list[dict]) -> list[str]:
    """The sequence of distinct consecutive modes."""
    out: list[str] = []
    for m in states:
        if not out or out[-1] != m["mode"]:
            out.append(m["mode"])
    return out


def device(*args: str, **kw) -> subprocess.Popen:
    """``biped-teleop device ...`` in a subprocess."""
    return subprocess.Popen(
        [PYTHON, "-m", "app.cli", "device", *args], env=ENV, cwd=ROOT, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, **kw,
    )  # fmt: skip


# ---------------------------------------------------------------------------------------- the server
def main(argv: list[str]) -> int:
    """The lead's live server (``app.live.server.LiveServer``: viser on a free port, the live
    app, the Zenoh bridge) with the Zenoh options in ``argv``, as ``serve`` will run it."""
    import argparse

    sys.path.insert(0, str(ROOT))
    from app.errors import AppError
    from app.live.server import LiveServer, LiveSettings
    from app.live.zenoh_config import add_zenoh_arguments

    parser = argparse.ArgumentParser()
    add_zenoh_arguments(parser)
    args = parser.parse_args(argv)
    live = LiveServer(LiveSettings(), host="127.0.0.1", port=0, zenoh_args=args)
    try:
        live.start()
    except AppError as exc:
        print(f"biped-teleop: {exc}", file=sys.stderr)
        return 2
    print("READY", live.url, flush=True)
    signal.signal(signal.SIGTERM, lambda *_: os.close(0))  # like serve: SIGTERM stops it too
    try:
        sys.stdin.read()  # until the test closes our stdin
    except (OSError, ValueError):
        pass
    finally:
        live.stop()
    stats = live.app.loop.stats
    print(json.dumps({"ticks": stats.ticks, "behind": stats.behind_events}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))


class Payload:
    """A Zenoh payload or attachment for a sample built in a test (its bytes)."""

    def __init__(self, data: bytes) -> None:
        self.data = data

    def __len__(self) -> int:
        return len(self.data)

    def to_bytes(self) -> bytes:
        return self.data
