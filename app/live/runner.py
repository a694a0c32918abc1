"""The realtime loop: one thread owns the :class:`Session` and paces its ticks to the wall clock.

Everything else (the viser UI, the Zenoh bridge, a replay feed) runs on its own threads and
never touches the simulation: producers write pointer targets into a mailbox and hand
commands (pause, reset, new settings) to :meth:`LiveLoop.submit`, which the loop applies
between ticks; consumers read the latest :class:`Snapshot` and the plot history. The
controller only ever sees simulation time; the wall clock here decides *when* to tick.
"""

from __future__ import annotations

import collections
import logging
import math
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from app.robots.sizes import robot_dimensions, size_scale
from app.session.capture import Capture, measure_capture
from app.session.loop import Session
from app.session.metrics import convex_hull
from controller.controller import Controller
from controller.output import ControlOutput

log = logging.getLogger("biped.live")

HISTORY_S = 10.0  # the plots' window [s]
Command = Callable[["LiveLoop"], None]
Observer = Callable[[Session, ControlOutput], None]


@dataclass(frozen=True)
class Snapshot:
    """What a viewer needs of one control tick; plain copies, safe to read from any thread."""

    t: float
    mode: str
    status: str
    event: str | None
    fell: bool
    fall_reason: str
    paused: bool
    zmp: np.ndarray  # measured (load cells) (x, y) [m]
    zmp_ref: np.ndarray
    com: np.ndarray  # estimated (x, y, z) [m]
    feet: dict[str, np.ndarray]  # true sole centres, "l"/"r" [m]
    targets: dict[str, np.ndarray | None]  # pointers as the controller applied them
    swing_ref: np.ndarray  # clamped swing target (sole centre) [m]
    feet_yaw: dict[str, float]  # true sole headings about z [rad]
    target_yaw: dict[str, float | None]  # headings asked with the pointers (None: none) [rad]
    swing_yaw_ref: float  # heading of the swing sole's reference R_S_ref [rad]
    swing_ground: float  # level of the ground under the swing target, as the controller knows it [m]
    support: np.ndarray  # support polygon (true, loaded soles), CCW (k, 2)
    body_pos: np.ndarray  # (nbody, 3), world
    body_quat: np.ndarray  # (nbody, 4), wxyz
    joints: dict[str, float]
    realtime_factor: float
    steps: int
    capture: Capture | None = None  # the capture point (true) and, outside the support polygon, a catching step
    push_force: tuple[float, float, float] = (0.0, 0.0, 0.0)  # on the base body now [N]
    swing_wait: str = ""  # what the lifted foot waits for above the ground: "target", "heading" or ""


def swing_wait(ctl: Controller) -> str:
    """What the lifted foot waits for before it lands: ``"target"`` (a late step, held up
    until over its target: ``Deviations.late_step_tol``), ``"heading"`` (the descent waits
    for the sole's heading: ``landing_yaw_tol``) or ``""`` (nothing; not in single support)."""
    if not ctl.mode.single:
        return ""
    return "target" if ctl.swing.late else "heading" if ctl.swing.heading_hold else ""


@dataclass
class LoopStats:
    """Pacing figures: lateness of each tick against its wall-clock slot, and catch-ups given up."""

    lateness_ms: collections.deque = field(default_factory=lambda: collections.deque(maxlen=20000))
    behind_events: int = 0
    dropped_periods: int = 0
    ticks: int = 0


class LiveLoop:
    """Runs ``session`` in realtime on its own thread.

    ``max_catch_up`` periods: a loop that fell behind runs at most that many ticks back to
    back to catch up; beyond, it gives up the debt (simulation time then lags the wall
    clock, which the realtime factor shows) rather than run physics faster than realtime.
    The default, 20 periods (100 ms), makes up a stall of another thread (viser encoding a
    new page's scene, a garbage collection) within about 10 ms: a tick costs 0.3-0.5 ms.
    """

    def __init__(
        self,
        session: Session,
        clock: Callable[[], float] = time.perf_counter,
        max_catch_up: int = 20,
        on_tick: Callable[[Session], None] | None = None,
    ) -> None:
        self.session = session
        self.period = session.controller.cfg.dt
        self.clock = clock
        self.max_catch_up = max_catch_up
        self.on_tick = on_tick  # runs on the loop thread before each tick (e.g. the mailbox's centre)
        self.observers: list[Observer] = []
        self.paused = False
        self.speed = 1.0  # simulated seconds per wall second (a replay may play faster or slower)
        self.stats = LoopStats()
        self.history: collections.deque = collections.deque(maxlen=round(HISTORY_S / self.period))
        self.snapshot: Snapshot | None = None
        self.realtime_factor = 0.0
        self._commands: queue.SimpleQueue[Command] = queue.SimpleQueue()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._rtf_window: collections.deque = collections.deque(maxlen=200)
        self._last_warning = -math.inf
        self._stance: tuple[Session, float, float] | None = None  # (session, half width [m], size scale)
        self._publish(None)

    # ------------------------------------------------------------------ control from other threads
    def submit(self, command: Command) -> None:
        """Run ``command(loop)`` on the loop thread, between two ticks."""
        self._commands.put(command)

    def start(self) -> LiveLoop:
        self._thread = threading.Thread(target=self._run, name="biped-loop", daemon=True)
        self._thread.start()
        return self

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    # ------------------------------------------------------------------ used by commands (loop thread)
    def replace_session(self, session: Session) -> None:
        """Swap in a new session (reset, new settings); observers carry over."""
        self.session = session
        self.history.clear()
        self._rtf_window.clear()
        self._publish(None)

    # ------------------------------------------------------------------ the loop
    def _apply_commands(self) -> None:
        while True:
            try:
                command = self._commands.get_nowait()
            except queue.Empty:
                return
            try:
                command(self)
            except Exception:  # a bad command must not stop the robot's loop
                log.exception("a command failed")

    def _run(self) -> None:
        next_slot = self.clock()
        while not self._stop.is_set():
            self._apply_commands()
            now = self.clock()
            if self.paused:
                self._publish_paused()
                time.sleep(0.02)
                next_slot = self.clock()
                continue
            if now < next_slot:
                time.sleep(min(next_slot - now, 0.002))
                continue
            late = now - next_slot
            self.stats.lateness_ms.append(late * 1e3)
            if late > self.max_catch_up * self.period / self.speed:
                dropped = int(late * self.speed / self.period)
                self.stats.behind_events += 1
                self.stats.dropped_periods += dropped
                if now - self._last_warning > 5.0:
                    self._last_warning = now
                    log.warning("the loop fell %.0f ms behind the wall clock: running slower than realtime", late * 1e3)
                next_slot = now
            self._tick(now)
            next_slot += self.period / self.speed

    def _tick(self, now: float) -> None:
        s = self.session
        if self.on_tick is not None:
            self.on_tick(s)
        out = s.tick()
        self.stats.ticks += 1
        for fn in self.observers:
            try:
                fn(s, out)
            except Exception:
                log.exception("an observer failed; it is removed")
                self.observers.remove(fn)
        self._rtf_window.append((now, s.time))
        (w0, t0), (w1, t1) = self._rtf_window[0], self._rtf_window[-1]
        self.realtime_factor = (t1 - t0) / (w1 - w0) if w1 > w0 else 0.0
        self._publish(out)

    def _publish_paused(self) -> None:
        snap = self.snapshot
        if snap is not None and not snap.paused:
            self.snapshot = Snapshot(**{**snap.__dict__, "paused": True, "realtime_factor": 0.0})

    def _publish(self, out: ControlOutput | None) -> None:
        s = self.session
        sim, ctl, d = s.sim, s.controller, s.sim.data
        feet = {side: sim.sole_position(side) for side in ("l", "r")}
        loaded = [side for side in ("l", "r") if sim.mean_wrench(side)[0] > 20.0] or ["l", "r"]
        support = convex_hull(sim.cell_xy(tuple(loaded)))
        swing = ctl.mode.other if ctl.mode.single else None  # in single support the lifted foot steps
        if self._stance is None or self._stance[0] is not s:
            self._stance = (s, robot_dimensions(s.cfg.robot).stance_width / 2, size_scale(s.cfg.robot))
        q = d.qpos[sim.q_adr]
        e = getattr(ctl, "estimate", None)
        com = e.com.copy() if e is not None else sim.com()
        zmp = out.zmp.copy() if out is not None else 0.5 * (feet["l"][:2] + feet["r"][:2])
        zmp_ref = out.zmp_ref.copy() if out is not None else zmp
        ground = ctl.workspace.ground_target  # under the swing target (None: unknown)
        self.snapshot = Snapshot(
            t=s.time,
            mode=ctl.mode.value,
            status=out.status if out is not None else "standing",
            event=out.event if out is not None else None,
            fell=s.metrics.fell or ctl.fell,
            fall_reason=s.metrics.fall_reason or ctl.fall_reason,
            paused=self.paused,
            zmp=zmp,
            zmp_ref=zmp_ref,
            com=com,
            feet=feet,
            targets={k: None if v is None else v.copy() for k, v in ctl.pointer.items()},
            swing_ref=out.swing_ref.copy() if out is not None else feet["r"],
            feet_yaw={side: sim.heading(sim.sole_site[side]) for side in ("l", "r")},
            target_yaw=dict(ctl.pointer_yaw),
            swing_yaw_ref=out.yaw_s_ref if out is not None else 0.0,
            swing_ground=min(feet["l"][2], feet["r"][2]) if ground is None else ground,
            support=support,
            body_pos=d.xpos.copy(),
            body_quat=d.xquat.copy(),
            joints=dict(zip(sim.names.joints, q.tolist(), strict=True)),
            realtime_factor=self.realtime_factor,
            steps=s.metrics.steps,
            capture=measure_capture(sim, support, self._stance[1], self._stance[2], swing),
            push_force=s.push_force,
            swing_wait=swing_wait(ctl),
        )
        if out is not None:
            self.history.append((s.time, *zmp.tolist(), *zmp_ref.tolist(), *com[:2].tolist()))
