"""What the Zenoh bridge knows of each device name: its liveliness token, its samples."""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from app.session.pointers import SIDE_NAME

MAX_DEVICES = 64  # names tracked at most (a flood of names must not grow memory)
GONE_KEEP_S = 30.0  # a device whose token went away stays listed (alive: false) this long


@dataclass
class DeviceInfo:
    """What the bridge knows of one device name."""

    token: bool = False  # its liveliness token is declared
    gone_at: float | None = None
    last_sample: float | None = None
    sides: set[str] = field(default_factory=set)  # sides it has sent accepted samples for
    accepted: int = 0
    refused: int = 0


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
        sample counts. A device that went away stays listed (alive false) for 30 s."""
        now = self.clock()
        out = {}
        with self._lock:
            self._forget_gone()
            for name, info in self._devices.items():
                age = None if info.last_sample is None else round(now - info.last_sample, 3)
                out[name] = {
                    "alive": info.token,
                    "sides": sorted(info.sides),
                    "drives": sorted(side for side, owner in owners.items() if owner == f"device:{name}"),
                    "last_sample_age_s": age,
                    "stale": age is None or age > stale_s,
                    "accepted": info.accepted,
                    "refused": info.refused,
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
            if not info.token and (info.gone_at or -math.inf) < old and (info.last_sample or -math.inf) < old:
                del self._devices[name]
