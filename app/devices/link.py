"""A device's Zenoh link: its liveliness token, its pointer publishers, the robot's state.

A device is a Zenoh client that listens nowhere and connects to the server (or to a router
between them); it declares ``PREFIX/device/NAME``, publishes pointer messages on
``PREFIX/pointer/left|right`` with its name as the attachment, and may read
``PREFIX/state`` (only the newest message is kept).
"""

from __future__ import annotations

import json
import time

import zenoh

from app.live.zenoh_config import (
    DEFAULT_LISTEN,
    DEFAULT_PREFIX,
    DEVICE_NAME,
    ZenohError,
    ZenohUnreachable,
    check_prefix,
    open_session,
    zenoh_config,
)
from app.session.pointers import SIDE_NAME

DEFAULT_CONNECT = DEFAULT_LISTEN
# A lost link is tried again every 0.25 s, then 0.5, then every 1 s (Zenoh's default: 1 s
# doubling to 4 s, which kept a device away up to 4 s after its network came back)
RECONNECT = "{period_init_ms: 250, period_max_ms: 1000, period_increase_factor: 2}"


def _open_retrying(cfg, wait_s: float):
    """A client session, trying for ``wait_s`` while nothing answers (the server may be starting)."""
    deadline = time.monotonic() + wait_s
    while True:
        try:
            return open_session(cfg)
        except ZenohUnreachable as exc:
            if time.monotonic() > deadline:
                raise ZenohUnreachable(f"{exc} (tried for {wait_s:g} s)") from None
            time.sleep(0.2)


class DeviceLink:
    """One device's Zenoh session: a client (routers and peers route for clients; a peer
    behind a router is not reached by other peers without gossip) that listens nowhere.
    ``connect``: endpoints of the server or of a router; ``wait_s``: how long to try."""

    def __init__(
        self,
        name: str,
        connect: list[str] | None = None,
        prefix: str = DEFAULT_PREFIX,
        config_file: str | None = None,
        watch_state: bool = True,
        wait_s: float = 10.0,
    ) -> None:
        if not DEVICE_NAME.fullmatch(name or ""):
            raise ZenohError(f"bad device name {name!r}: 1-64 letters, digits, '_', '-' or '.'")
        self.name = name
        self.prefix = check_prefix(prefix)
        self.connect = connect or ([] if config_file else [DEFAULT_CONNECT])
        cfg = zenoh_config(connect=self.connect, config_file=config_file, default_listen=[], mode="client")
        if cfg.get_json("connect/retry") == "null":  # not set by the config file
            cfg.insert_json5("connect/retry", RECONNECT)
        self.session = _open_retrying(cfg, wait_s)
        self._attachment = name.encode()
        self.token = self.session.liveliness().declare_token(f"{self.prefix}/device/{name}")
        self.publishers = {
            side: self.session.declare_publisher(
                f"{self.prefix}/pointer/{side_name}", encoding=zenoh.Encoding.APPLICATION_JSON, express=True
            )
            for side, side_name in SIDE_NAME.items()
        }
        self._state_sub = (
            self.session.declare_subscriber(f"{self.prefix}/state", zenoh.handlers.RingChannel(1))
            if watch_state
            else None
        )
        self._state: dict | None = None
        self._state_at: float | None = None
        self.seq = 0

    def connected(self) -> bool:
        """Whether the server subscribes to this device's pointers (it is reachable)."""
        return all(p.matching_status.matching for p in self.publishers.values())

    def wait_for_server(self, timeout: float) -> bool:
        """Wait until the server is reachable (or ``timeout`` [s])."""
        deadline = time.monotonic() + timeout
        while not self.connected():
            if time.monotonic() > deadline:
                return False
            time.sleep(0.01)
        return True

    def send(self, side: str, position, yaw: float | None = None) -> None:
        """Publish one pointer message for ``side`` ("l" or "r")."""
        msg: dict = {"position": [round(float(v), 6) for v in position], "seq": self.seq, "stamp": time.time()}
        if yaw is not None:
            msg["yaw"] = round(float(yaw), 6)
        self.seq += 1
        self.publishers[side].put(json.dumps(msg), attachment=self._attachment)

    def state(self) -> dict | None:
        """The newest ``PREFIX/state`` message received (None before the first)."""
        if self._state_sub is not None:
            sample = self._state_sub.try_recv()
            if sample is not None:
                try:
                    self._state = json.loads(sample.payload.to_bytes())
                    self._state_at = time.monotonic()
                except ValueError:
                    pass
        return self._state

    def state_age(self) -> float | None:
        """Seconds since the newest state arrived (None before the first)."""
        self.state()
        return None if self._state_at is None else time.monotonic() - self._state_at

    def wait_for_state(self, timeout: float) -> dict | None:
        deadline = time.monotonic() + timeout
        while (s := self.state()) is None:
            if time.monotonic() > deadline:
                return None
            time.sleep(0.01)
        return s

    def close(self) -> None:
        if self.session is not None:
            self.session.close()  # undeclares the token: the server sees the device gone
            self.session = None

    def __enter__(self) -> DeviceLink:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
