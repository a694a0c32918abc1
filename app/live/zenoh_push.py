"""Pushes over Zenoh: ``PREFIX/push`` (JSON, :data:`app.session.pushes.PUSH_SCHEMA`) into
the mailbox, validated like a pointer sample.

A sample is refused, with a reason counted under a fixed kind (never text taken from the
sample), when it is a delete, over ``MAX_PAYLOAD_BYTES``, not a valid push
(:func:`~app.session.pushes.parse_push`), while the page's operator has locked the devices
out, while the robot has fallen or a replay drives it, or when its device sends more than
``PUSHES_PER_S`` a second (a flood of pushes is a broken device, not an operator). An
accepted push reaches the loop at its next tick (:meth:`PointerMailbox.offer_push`). The
callback only parses and queues: it never calls Zenoh or blocks.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import zenoh

from app.live.zenoh_config import device_of
from app.session.pushes import MAX_PAYLOAD_BYTES, InvalidPush, parse_push, push_reason_kind

PUSHES_PER_S = 5  # accepted per device in any second of wall clock
PUSH_SIDE = "push"  # the ``side`` a push's refusal is recorded under in ``/pointer/raw``


class PushIntake:
    """The ``PREFIX/push`` subscriber's callback (:meth:`on_sample`) for ``bridge``: its
    mailbox, device names, lock-out and live refusals are the pointers' own."""

    def __init__(self, bridge, clock: Callable[[], float] = time.monotonic) -> None:
        self.bridge = bridge
        self.clock = clock
        self.accepted = 0
        self._recent: dict[str, list[float]] = {}  # per device: the times of its last accepted pushes
        self._lock = threading.Lock()

    def on_sample(self, sample: zenoh.Sample) -> None:
        try:
            self._on_sample(sample)
        except Exception:  # one bad sample must not stop the subscriber
            logging.getLogger("biped.zenoh").exception("push sample handling failed")

    def _on_sample(self, sample: zenoh.Sample) -> None:
        b = self.bridge
        name = device_of(sample)
        source = f"device:{name}"
        if sample.kind != zenoh.SampleKind.PUT:
            return self._refuse(name, source, "a delete, not a push message", "push delete", "<delete>")
        n = len(sample.payload)
        if n > MAX_PAYLOAD_BYTES:  # before copying it out of Zenoh
            reason = f"push of {n} bytes, over {MAX_PAYLOAD_BYTES}"
            return self._refuse(name, source, reason, "push too large", f"<{n} bytes>")
        raw = sample.payload.to_bytes()
        if not b.devices_allowed:
            reason = "devices are locked out by the page's operator"
            return self._refuse(name, source, reason, "devices locked out", raw)
        refusal = b._live_refusal()
        if refusal is not None:
            return self._refuse(name, source, refusal[0], refusal[1], raw)
        try:
            push = parse_push(raw)
        except InvalidPush as exc:
            return self._refuse(name, source, f"push: {exc}", push_reason_kind(str(exc)), raw)
        now = self.clock()
        with self._lock:
            recent = [t for t in self._recent.get(source, []) if now - t < 1.0]
            flood = len(recent) >= PUSHES_PER_S
            if not flood:
                recent.append(now)
            self._recent[source] = recent
            if len(self._recent) > 256:  # many names: forget the quiet ones
                self._recent = {k: v for k, v in self._recent.items() if v and now - v[-1] < 1.0}
        if flood:
            return self._refuse(name, source, f"more than {PUSHES_PER_S} pushes a second", "push flood", raw)
        b.mailbox.offer_push(push, source)
        self.accepted += 1
        return None

    def _refuse(self, name: str, source: str, reason: str, kind: str, raw: bytes | str) -> None:
        b = self.bridge
        refuse = getattr(b.mailbox, "refuse", None)
        if refuse is not None:
            refuse(PUSH_SIDE, source, raw, reason, kind)
        else:
            b.rejects.add(source, reason, kind=kind)
