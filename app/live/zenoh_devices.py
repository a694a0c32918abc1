"""What the Zenoh bridge knows of each device name: its liveliness token, its samples, its clock.

**Latency from ``stamp``.** A sample's delay is its arrival time on this machine's wall clock
minus its ``stamp``: the link's latency, plus however far the device's clock is off. It
is a latency only where the device's clock is *sane*, that is, kept in time with this
machine's (NTP, or the same machine): judged from the smallest delay over the last
``CLOCK_WINDOW_S`` of samples (the fastest delivery, which a stall or a burst does not
raise), which must lie between ``-CLOCK_AHEAD_S`` (no sample arrives before it was sent,
give or take the clocks' agreement) and ``CLOCK_BEHIND_S`` (some sample got through
within a second: a clock behind, or one counting from boot, gives seconds to days).
Otherwise the listing shows that smallest delay as the clock's offset and no latency.
"""

from __future__ import annotations

import collections
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from app.session.ordering import FUTURE_S
from app.session.pointers import SIDE_NAME

MAX_DEVICES = 64  # names tracked at most (a flood of names must not grow memory)
GONE_KEEP_S = 30.0  # a device whose token went away stays listed (alive: false) this long
CLOCK_WINDOW_S = 5.0  # [s] the clock is judged on the samples of this long
CLOCK_AHEAD_S = 0.05  # [s] a clock ahead of this machine's by more is not sane
CLOCK_BEHIND_S = 1.0  # [s] a smallest delay larger than this: the clock is behind (or not Unix time)


class DelayWindow:
    """The smallest delay over the last ``window_s`` of samples (a monotonic queue: O(1))."""

    def __init__(self, window_s: float = CLOCK_WINDOW_S) -> None:
        self.window_s = window_s
        self._q: collections.deque[tuple[float, float]] = collections.deque()  # (arrival, delay), delays rising
        self.last: float | None = None  # the newest sample's delay [s]

    def add(self, now: float, delay: float) -> None:
        self.last = delay
        q = self._q
        while q and q[-1][1] >= delay:
            q.pop()
        q.append((now, delay))
        while q[0][0] < now - self.window_s:
            q.popleft()

    @property
    def smallest(self) -> float | None:
        return self._q[0][1] if self._q else None


def clock_sane(smallest_delay: float | None) -> bool | None:
    """Whether a device's clock agrees with this machine's (None: no stamps to judge)."""
    if smallest_delay is None:
        return None
    return -CLOCK_AHEAD_S <= smallest_delay <= CLOCK_BEHIND_S


@dataclass
class DeviceInfo:
    """What the bridge knows of one device name."""

    token: bool = False  # its liveliness token is declared
    gone_at: float | None = None
    last_sample: float | None = None
    sides: set[str] = field(default_factory=set)  # sides it has sent accepted samples for
    accepted: int = 0
    refused: int = 0
    delays: DelayWindow = field(default_factory=DelayWindow)  # arrival - stamp [s]


class DeviceRegistry:
    """At most ``MAX_DEVICES`` names (beyond, the ones gone for ``GONE_KEEP_S`` are
    forgotten, then new names are not tracked); safe from any thread."""

    def __init__(self, clock: Callable[[], float]) -> None:
        self.clock = clock
        self._lock = threading.Lock()
        self._devices: dict[str, DeviceInfo] = {}

    def sample(self, name: str, side: str | None, accepted: bool) -> None:
        """A sample of ``name`` for ``side`` ("l"/"r"; None: no pointer key) was accepted or refused."""
        now = self.clock()
        with self._lock:
            info = self._device(name)
            if info is None:
                return
            info.last_sample = now
            if accepted:
                info.accepted += 1
                info.sides.add(SIDE_NAME[side])
            else:
                info.refused += 1

    def stamp(self, name: str, stamp: float, wall_now: float) -> None:
        """A sample of ``name`` stamped ``stamp`` arrived at ``wall_now`` (both Unix time [s]).
        A stamp from the future (refused by the mailbox) does not count."""
        delay = wall_now - stamp
        if delay < -FUTURE_S:
            return
        with self._lock:
            info = self._device(name)
            if info is not None:
                info.delays.add(wall_now, delay)

    def token(self, name: str, present: bool) -> None:
        """``name``'s liveliness token was declared (``present``) or went away."""
        now = self.clock()
        with self._lock:
            info = self._device(name)
            if info is None:
                return
            if present:
                info.token, info.gone_at = True, None
            else:
                info.token, info.gone_at = False, now

    def listing(self, owners: dict[str, str | None], stale_s: float) -> dict[str, dict]:
        """Devices by name: ``alive`` (its liveliness token is there), ``sides`` it has sent
        for, ``drives`` (the sides it owns now; ``owners``: side name -> source),
        ``last_sample_age_s``, ``stale`` (no sample for ``stale_s``), ``accepted``/``refused``
        sample counts, ``latency_s`` (its newest sample's, where its clock is sane, else
        None), ``clock_offset_s`` (the smallest delay of the last 5 s; None without
        stamps) and ``clock_sane``. A device that went away stays listed (alive false) for 30 s."""
        now = self.clock()
        out = {}
        with self._lock:
            self._forget_gone()
            for name, info in self._devices.items():
                age = None if info.last_sample is None else round(now - info.last_sample, 3)
                smallest = info.delays.smallest
                sane = clock_sane(smallest)
                out[name] = {
                    "alive": info.token,
                    "sides": sorted(info.sides),
                    "drives": sorted(side for side, owner in owners.items() if owner == f"device:{name}"),
                    "last_sample_age_s": age,
                    "stale": age is None or age > stale_s,
                    "accepted": info.accepted,
                    "refused": info.refused,
                    "latency_s": round(info.delays.last, 4) if sane else None,
                    "clock_offset_s": None if smallest is None else round(smallest, 4),
                    "clock_sane": sane,
                }
        return out

    def _device(self, name: str) -> DeviceInfo | None:
        """The record of ``name`` (created if there is room); call with the lock held."""
        info = self._devices.get(name)
        if info is None:
            if len(self._devices) >= MAX_DEVICES:
                self._forget_gone()
                if len(self._devices) >= MAX_DEVICES:
                    return None
            info = self._devices[name] = DeviceInfo()
        return info

    def _forget_gone(self) -> None:
        old = self.clock() - GONE_KEEP_S
        for name, info in list(self._devices.items()):
            gone_at = -math.inf if info.gone_at is None else info.gone_at
            last = -math.inf if info.last_sample is None else info.last_sample
            if not info.token and gone_at < old and last < old:
                del self._devices[name]


def device_lines(devices: dict[str, dict]) -> list[str]:
    """The page's device list (markdown), one line per device of :meth:`DeviceRegistry.listing`
    (with ``rejected`` by reason): its link's latency, its last sample's age, stale or gone."""
    if not devices:
        return ["- devices: none connected"]
    lines = []
    for name, d in sorted(devices.items()):
        age = d["last_sample_age_s"]
        parts = []
        if not d["alive"]:
            parts.append("gone")
        if age is None:
            parts.append("no sample yet")
        elif d["stale"]:
            parts.append(f"**stale**: last sample {age:.1f} s ago")
        else:
            parts.append(f"last sample {age * 1e3:.0f} ms ago")
        if d["latency_s"] is not None:
            parts.append(f"latency {d['latency_s'] * 1e3:.0f} ms")
        elif d["clock_sane"] is False:
            parts.append(f"clock not in sync (stamps {d['clock_offset_s']:+.2f} s off): no latency")
        rejected = sorted((d.get("rejected") or {}).items(), key=lambda kv: -kv[1])[:2]
        if rejected:
            parts.append("refused: " + ", ".join(f"{kind} {n}" for kind, n in rejected))
        lines.append(f"- device **{name}**: " + " · ".join(parts))
    return lines
