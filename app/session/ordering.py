"""The order of a pointer stream: the newest sample applies, an older one is refused.

A producer (a Zenoh device) may number its samples (``seq``) and stamp them with its clock
(``stamp`` [s]). Per producer and foot, :class:`StreamOrder` keeps the ``seq`` and
``stamp`` of the newest sample applied and judges each new one:

- by ``seq`` when both carry one, else by ``stamp`` when both do (a stream with neither,
  like the browser's gizmos, is not ordered): an equal one is a ``duplicate``, a lower one
  ``out of order`` (a late sample: a newer one was applied before it arrived);
- a ``stamp`` more than ``FUTURE_S`` ahead of this machine's wall clock is ``stamp in the
  future``: no clock kept in time is that far ahead, and a stamp from the future, once
  applied, would make every honest sample after it look old.

A producer that restarts its counter (a new process) or sets its clock back would then be
refused for good. So a stream refused as old for ``RESTART_S`` and ``RESTART_N`` samples in
a row (a late straggler is one sample; a restarted counter is a stream) starts its order
again from the next sample, and :meth:`StreamOrder.forget` does that at once (the bridge
calls it when a device declares a new liveliness token).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from app.session.pointers import PointerMessage

FUTURE_S = 0.5  # [s] a stamp this far ahead of this machine's wall clock is refused
RESTART_S = 0.5  # [s] a stream refused as old this long ...
RESTART_N = 10  # ... and this many samples in a row starts its order again
MAX_STREAMS = 512  # (side, source) pairs remembered; beyond, the longest quiet is forgotten


@dataclass(frozen=True)
class Refusal:
    """Why a sample is refused: ``kind`` is the fixed counter key, ``reason`` the message."""

    kind: str
    reason: str


@dataclass
class _Newest:
    """The newest sample applied of one stream, and the run of old ones refused since."""

    seq: int | None
    stamp: float | None
    at: float  # when it was applied (the caller's clock) [s]
    refused_since: float | None = None
    refused_n: int = 0


class StreamOrder:
    """Per (side, source): the newest applied sample's ``seq`` and ``stamp``. Not locked:
    the caller (:class:`~app.session.sources.PointerMailbox`) holds its own lock."""

    def __init__(self, wall_clock: Callable[[], float] = time.time) -> None:
        self.wall_clock = wall_clock  # Unix time [s], for stamps from the future
        self._newest: dict[tuple[str, str], _Newest] = {}

    def check(self, side: str, source: str, msg: PointerMessage, now: float) -> Refusal | None:
        """Why ``msg`` from ``source`` for ``side`` is refused (None: it is the newest)."""
        if msg.stamp is not None and (ahead := msg.stamp - self.wall_clock()) > FUTURE_S:
            return Refusal(
                "stamp in the future",
                f"stamp {ahead:.3g} s ahead of this machine's clock: synchronise the device's clock (NTP) "
                "or send no stamp",
            )
        last = self._newest.get((side, source))
        if last is None:
            return None
        if msg.seq is not None and last.seq is not None:
            new, old, what = msg.seq, last.seq, "seq"
        elif msg.stamp is not None and last.stamp is not None:
            new, old, what = msg.stamp, last.stamp, "stamp"
        else:
            return None
        if new > old:
            return None
        if last.refused_since is None:
            last.refused_since, last.refused_n = now, 0
        last.refused_n += 1
        if now - last.refused_since >= RESTART_S and last.refused_n >= RESTART_N:
            return None  # the producer restarted its counter or set its clock back: its order starts again
        if new == old:
            return Refusal("duplicate", f"{what} {new} again: the sample with that {what} was applied already")
        return Refusal("out of order", f"{what} {new} arrived after {old}, the newest applied: too late, refused")

    def applied(self, side: str, source: str, msg: PointerMessage, now: float) -> None:
        """``msg`` became ``side``'s target: the newest of its stream from now on."""
        self._newest[(side, source)] = _Newest(msg.seq, msg.stamp, now)
        if len(self._newest) > MAX_STREAMS:
            quiet = min(self._newest, key=lambda k: self._newest[k].at)
            del self._newest[quiet]

    def forget(self, source: str) -> None:
        """``source`` starts again (a device reconnected or restarted): any ``seq`` goes."""
        for key in [k for k in self._newest if k[1] == source]:
            del self._newest[key]
