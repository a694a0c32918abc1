"""The Zenoh side of the live server: pointer streams in, the robot's state out.

One Zenoh session per server (:mod:`app.live.zenoh_config`: a loopback peer by default).
Key expressions under ``PREFIX`` (``biped``):

- ``PREFIX/pointer/left``, ``PREFIX/pointer/right``: pointer messages in (JSON, see
  :data:`app.session.pointers.POINTER_SCHEMA`); the sender's device name may come as the
  sample's attachment (UTF-8, ``[A-Za-z0-9_.-]``, at most 64 bytes).
- ``PREFIX/push``: pushes in (JSON, :data:`app.session.pushes.PUSH_SCHEMA`; :mod:`app.live.zenoh_push`).
- ``PREFIX/state``: the robot's state out, JSON at ``state_hz`` (50 Hz), see :data:`app.live.zenoh_state.STATE_SCHEMA`.
- ``PREFIX/device/NAME``: a liveliness token per device; :meth:`ZenohBridge.devices` lists them.

Nothing that arrives is trusted. The intake thread reads, of the samples of one device for
one foot that wait together in the ring (a burst after a stall), only the newest; validates
it (:func:`~app.session.pointers.parse_pointer`) and hands it to the
:class:`~app.session.sources.PointerMailbox` (order, workspace, owner). A refused sample
is counted by a fixed reason kind (never by text taken from the sample) and logged at most
once per kind per second. No callback calls Zenoh or blocks; the state is published from
the bridge's own thread.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import math
import threading
import time
from collections.abc import Callable

import numpy as np
import zenoh

from app.live.zenoh_config import DEFAULT_PREFIX, DEVICE_NAME, check_prefix, device_of, open_session, zenoh_config
from app.live.zenoh_devices import MAX_DEVICES, DeviceRegistry
from app.live.zenoh_push import PushIntake
from app.live.zenoh_state import state_message
from app.session.pointers import (
    MAX_PAYLOAD_BYTES,
    SIDE_NAME,
    InvalidPointer,
    RejectCounter,
    parse_pointer,
    reason_kind,
)

log = logging.getLogger("biped.zenoh")
STATE_HZ = 50.0
RING_SIZE = 1024  # pointer samples kept between two drains (100 ms of a 10 kHz flood; then the oldest go)
INTAKE_POLL_S = 0.0005  # the intake thread's sleep between drains under a flood [s]
INTAKE_MIN_GAP_S = 0.0005  # samples closer than this count as a flood [s]
FLOOD_HOLD_S = 0.05  # the intake polls until the ring has been empty this long [s]
INTAKE_BUDGET_S = 0.0003  # at most this long per drain [s]
RETAKE_MOVE = 0.02  # [m] a device the operator took a foot back from retakes it when it moves this far


SUPERSEDED = (
    "superseded by a newer sample of this device for this foot that arrived with it (a burst after a stall): "
    "only the newest applies"
)


class ZenohBridge:
    """Pointer samples from Zenoh into ``mailbox``; ``loop``'s state out to ``PREFIX/state``.

    Build it with :meth:`from_args` (it opens the session, so a bad endpoint or a port in
    use fails there), then :meth:`start`, :meth:`devices`, :meth:`close`. A bridge built
    with ``session=None`` (``--no-zenoh``) does nothing.
    """

    def __init__(
        self,
        session: zenoh.Session | None,
        loop,
        mailbox,
        rejects: RejectCounter,
        prefix: str = DEFAULT_PREFIX,
        state_hz: float = STATE_HZ,
        clock: Callable[[], float] = time.monotonic,
        wall_clock: Callable[[], float] = time.time,
    ) -> None:
        self.session = session
        self.loop = loop
        self.mailbox = mailbox
        self.rejects = rejects
        self.prefix = check_prefix(prefix)
        self.state_hz = state_hz
        self.clock = clock
        self.wall_clock = wall_clock  # Unix time: the arrival of a stamped sample
        self.states_published = 0
        self.devices_allowed = True  # False: every device sample is refused (the page's control lock)
        self.samples_seen = 0
        self.registry = DeviceRegistry(clock)
        self.pushes = PushIntake(self, clock)
        self._driver: dict[str, str] = {}  # per side: the device whose sample it last accepted
        self._last_offer: dict[tuple[str, str], float] = {}  # (side, source): time of its last offer
        self._displaced: dict[str, tuple[str, np.ndarray]] = {}  # per side: (source, position) taken back
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._ring = None
        self._sides: dict[str, str] = {}
        self._entities: list = []
        self._publisher = None
        self._started = False

    @classmethod
    def from_args(cls, args: argparse.Namespace, loop, mailbox, rejects: RejectCounter) -> ZenohBridge:
        """A bridge as the options of :func:`add_zenoh_arguments` ask, its session open."""
        if rejects.log is None:  # log each reason at most once a second
            rejects.log, rejects.clock = log.warning, time.monotonic
        prefix = check_prefix(getattr(args, "zenoh_prefix", DEFAULT_PREFIX))
        if getattr(args, "no_zenoh", False):
            return cls(None, loop, mailbox, rejects, prefix)
        cfg = zenoh_config(
            getattr(args, "zenoh_listen", None),
            getattr(args, "zenoh_connect", None),
            getattr(args, "zenoh_config", None),
        )
        return cls(open_session(cfg), loop, mailbox, rejects, prefix)

    @property
    def enabled(self) -> bool:
        return self.session is not None

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> ZenohBridge:
        if self.session is None or self._started:
            return self
        self._started = True
        s, p = self.session, self.prefix
        self._sides = {f"{p}/pointer/{name}": side for side, name in SIDE_NAME.items()}
        self._ring = s.declare_subscriber(f"{p}/pointer/*", zenoh.handlers.RingChannel(RING_SIZE))
        self._entities.append(s.liveliness().declare_subscriber(f"{p}/device/**", self._on_liveliness, history=True))
        self._entities.append(s.declare_subscriber(f"{p}/push", self.pushes.on_sample))
        self._publisher = s.declare_publisher(f"{p}/state", encoding=zenoh.Encoding.APPLICATION_JSON, express=True)
        self._entities.append(self._publisher)
        self._threads = [
            threading.Thread(target=self._intake_loop, name="biped-zenoh-pointers", daemon=True),
            threading.Thread(target=self._publish_loop, name="biped-zenoh-state", daemon=True),
        ]
        for t in self._threads:
            t.start()
        log.info("Zenoh: pointers on %s/pointer/{left,right}, pushes on %s/push, state on %s/state", p, p, p)
        return self

    def close(self) -> None:
        self._stop.set()
        if self.session is not None and self._ring is not None:
            with contextlib.suppress(zenoh.ZError):  # wake the intake thread's recv() (local delivery)
                self.session.put(f"{self.prefix}/pointer/left", b"", allowed_destination=zenoh.Locality.SESSION_LOCAL)
        for t in self._threads:
            t.join(2.0)
        stuck = any(t.is_alive() for t in self._threads)
        self._threads = []
        if self.session is not None:
            # never undeclare the ring while a thread may still read it (pyo3: "Already borrowed",
            # then an abort); closing the session wakes such a recv() with an error instead
            if not stuck:
                for e in [*self._entities, self._ring]:
                    if e is not None:
                        with contextlib.suppress(zenoh.ZError):
                            e.undeclare()
            self._entities.clear()
            self._ring = None
            self.session.close()
            self.session = None

    # ------------------------------------------------------------------ pointer intake (own thread)
    def _intake_loop(self) -> None:
        """Take pointer samples off the ring. At a device's pace (gaps over
        ``INTAKE_MIN_GAP_S``) block in ``recv()`` (which releases the GIL) and handle each
        sample as it comes. Under a flood, poll instead: sleep ``INTAKE_POLL_S``, drain what
        waits (at most ``INTAKE_BUDGET_S``), until the ring has stayed empty for
        ``FLOOD_HOLD_S``. This thread then takes the GIL about 2000 times a second whatever
        arrives: a callback per sample takes it 10 000 times a second under a flood and
        starves the control loop (its ticks then ran up to 40 ms late on this machine)."""
        last_wake = -math.inf
        polling_until = -math.inf
        try:
            while not self._stop.is_set():
                if time.perf_counter() < polling_until:
                    time.sleep(INTAKE_POLL_S)
                    if self._drain(None):
                        polling_until = time.perf_counter() + FLOOD_HOLD_S
                    continue
                sample = self._ring.recv()
                if self._stop.is_set():
                    return
                now = time.perf_counter()
                self._drain(sample)
                if now - last_wake < INTAKE_MIN_GAP_S:
                    polling_until = now + FLOOD_HOLD_S
                last_wake = now
        except zenoh.ZError:  # the session closed under recv()
            return

    def _drain(self, first: zenoh.Sample | None) -> int:
        """Take ``first`` and what waits in the ring (for at most ``INTAKE_BUDGET_S``), then
        handle them (:meth:`_handle_batch`)."""
        batch = [] if first is None else [first]
        t_end = time.perf_counter() + INTAKE_BUDGET_S
        while len(batch) < RING_SIZE and time.perf_counter() < t_end and (sample := self._ring.try_recv()) is not None:
            batch.append(sample)
        if batch:
            self._handle_batch(batch, t_end + INTAKE_BUDGET_S)
        return len(batch)

    def _handle_batch(self, batch: list[zenoh.Sample], t_end: float) -> None:
        """Of the samples of one device for one foot in ``batch``, read the newest (the last
        to arrive: one link keeps its order; the mailbox then judges ``seq``/``stamp``
        against the newest applied) and count the older ones as ``superseded``, unread:
        after a stall, the burst costs one sample's work and the foot goes straight to the
        newest target. A newest sample that is refused before the mailbox (invalid, say)
        gives way to the one before it, while time is left before ``t_end``."""
        streams: dict[tuple[str, str], list[zenoh.Sample]] = {}
        for sample in batch:
            side = self._sides.get(str(sample.key_expr))
            name = device_of(sample)
            if side is None:
                self._handle(self._unknown_key, sample, name)
            else:
                streams.setdefault((side, name), []).append(sample)
        for (side, name), samples in streams.items():
            reached = False
            for i, sample in enumerate(reversed(samples)):
                if not reached and (i == 0 or time.perf_counter() < t_end):
                    reached = bool(self._handle(self._on_pointer, side, sample, name))
                else:
                    self._handle(self._supersede, side, sample, name)

    def _handle(self, fn: Callable, *args):
        if self._stop.is_set():  # closing (the wake-up sample of close() among them)
            return None
        try:
            return fn(*args)
        except Exception:  # one bad sample must not stop the intake
            log.exception("pointer sample handling failed")
            return None

    def _unknown_key(self, sample: zenoh.Sample, name: str) -> None:
        key = str(sample.key_expr)[:80]
        self._refuse(name, f"device:{name}", f"unknown key {key}", "unknown key", key.rsplit("/", 1)[-1])

    def _supersede(self, side: str, sample: zenoh.Sample, name: str) -> None:
        self.samples_seen += 1
        n = len(sample.payload)
        raw = sample.payload.to_bytes() if n <= MAX_PAYLOAD_BYTES else f"<{n} bytes>"
        self._refuse(name, f"device:{name}", SUPERSEDED, "superseded", side, raw)

    def _on_pointer(self, side: str, sample: zenoh.Sample, name: str | None = None) -> bool:
        """Validate one sample and offer it to the mailbox; whether it got that far."""
        self.samples_seen += 1
        name = device_of(sample) if name is None else name
        source = f"device:{name}"
        if sample.kind != zenoh.SampleKind.PUT:
            self._refuse(name, source, "a delete, not a pointer message", "delete", side, "<delete>")
            return False
        n = len(sample.payload)
        if n > MAX_PAYLOAD_BYTES:  # before copying it out of Zenoh
            self._refuse(
                name, source, f"message of {n} bytes, over {MAX_PAYLOAD_BYTES}", "too large", side, f"<{n} bytes>"
            )
            return False
        raw = sample.payload.to_bytes()
        if not self.devices_allowed:
            self._refuse(name, source, "devices are locked out by the page's operator", "devices locked out", side, raw)
            return False
        refusal = self._live_refusal()
        if refusal is not None:
            self._refuse(name, source, refusal[0], refusal[1], side, raw)
            return False
        try:
            msg = parse_pointer(raw)
        except InvalidPointer as exc:
            self._refuse(name, source, str(exc), reason_kind(str(exc)), side, raw)
            return False
        if msg.stamp is not None:
            self.registry.stamp(name, msg.stamp, self.wall_clock())
        now = self.clock()
        accepted = self.mailbox.offer(side, msg, source, auto_claim=self._may_take(side, source, msg, now))
        if accepted:
            self._driver[side] = source
        self.registry.sample(name, side, accepted)
        return True

    def _may_take(self, side: str, source: str, msg, now: float) -> bool:
        """Whether ``source`` may take ``side`` from an idle owner (``auto_claim``).

        A device takes a foot whose owner has gone quiet, except right after the operator
        took that foot back from it (``mailbox.claim``) while it was streaming: then it
        takes it again only once it moves its pointer by ``RETAKE_MOVE`` or pauses for the
        stale time (a new stream). Without this, the device's next sample (the owner's last
        feed being the device's own) would undo the take-back at once.
        """
        last = self._last_offer.get((side, source))
        self._last_offer[(side, source)] = now
        if len(self._last_offer) > 4 * MAX_DEVICES:  # many names (a flood of attachments): forget the quiet ones
            quiet = now - self.mailbox.stale_s
            self._last_offer = {k: t for k, t in self._last_offer.items() if t >= quiet}
        owner = self.mailbox.owner(side)
        displaced = self._displaced.get(side)
        if owner == source:
            if displaced is not None and displaced[0] == source:
                del self._displaced[side]
            return True
        streaming = last is not None and now - last <= self.mailbox.stale_s
        if self._driver.get(side) == source and streaming and (displaced is None or displaced[0] != source):
            self._displaced[side] = displaced = (source, msg.position.copy())
        if displaced is None or displaced[0] != source:
            return True
        if not streaming or float(np.abs(msg.position - displaced[1]).max()) > RETAKE_MOVE:
            del self._displaced[side]
            return True
        return False

    def _live_refusal(self) -> tuple[str, str] | None:
        """(reason, kind) when the robot takes no pointer input now, as for the browser: it
        has fallen (until Reset), or a replay drives the feet (the session's source is not
        the mailbox)."""
        snap = getattr(self.loop, "snapshot", None)
        if snap is not None and snap.fell:
            return "the robot has fallen: press Reset", "fallen"
        session = getattr(self.loop, "session", None)
        source = getattr(session, "source", self.mailbox)
        if source is not self.mailbox and getattr(source, "mailbox", None) is not self.mailbox:
            return "a replay drives the feet: take over on the page", "replaying"
        return None

    def _refuse(self, name: str, source: str, reason: str, kind: str, side: str, raw: bytes | str) -> None:
        """Count a refused sample (through the mailbox, which passes it on to a recorder)."""
        refuse = getattr(self.mailbox, "refuse", None)
        if refuse is not None:
            refuse(side, source, raw, reason, kind)
        else:
            self.rejects.add(source, reason, kind=kind)
        self.registry.sample(name, side, accepted=False)

    def _on_liveliness(self, sample: zenoh.Sample) -> None:
        try:
            key = str(sample.key_expr)
            name = key[len(self.prefix) + len("/device/") :]
            if not DEVICE_NAME.fullmatch(name):
                return
            present = sample.kind == zenoh.SampleKind.PUT
            self.registry.token(name, present=present)
            restart = getattr(self.mailbox, "restart_order", None)
            if present and restart is not None:  # a new token: the device (re)started, its seq may start over
                restart(f"device:{name}")
            log.info("Zenoh device %s %s", name, "connected" if present else "gone")
        except Exception:
            log.exception("liveliness handling failed")

    # ------------------------------------------------------------------ what the page shows
    def devices(self) -> dict[str, dict]:
        """:meth:`DeviceRegistry.listing` of the devices seen, with the mailbox's owners, and
        each one's refused (or clamped) samples by reason (``rejected``)."""
        owners = {SIDE_NAME[s]: self.mailbox.owner(s) for s in SIDE_NAME}
        listing = self.registry.listing(owners, self.mailbox.stale_s)
        for name, entry in listing.items():
            entry["rejected"] = self.rejects.of_source(f"device:{name}")
        return listing

    # ------------------------------------------------------------------ state out (own thread)
    def state_message(self, seq: int = 0) -> dict | None:
        """The state message of ``loop``'s latest snapshot (None before the first)."""
        snap = self.loop.snapshot
        if snap is None:
            return None
        metrics = getattr(getattr(self.loop, "session", None), "metrics", None)
        landings = getattr(metrics, "landing_error_m", None) or [None]
        return state_message(snap, self.mailbox.status(), self.rejects.by_reason(), self.devices(), seq, landings[-1])

    def _publish_loop(self) -> None:
        period = 1.0 / self.state_hz
        next_t = time.monotonic()
        while not self._stop.is_set():
            try:
                msg = self.state_message(self.states_published)
                if msg is not None:
                    self._publisher.put(json.dumps(msg, separators=(",", ":")).encode())
                    self.states_published += 1
            except Exception:
                if self._stop.is_set():
                    return
                log.exception("state publication failed")
            next_t += period
            now = time.monotonic()
            if next_t < now - period:  # fell behind (a stalled machine): no burst to catch up
                next_t = now
            self._stop.wait(max(0.0, next_t - now))
