"""Raw pointer messages in a recording (``/pointer/raw``): their record, and at most
``RAW_PER_SOURCE_PER_S`` a second per source (a flood is counted, not recorded)."""

from __future__ import annotations

import json
import threading
from typing import Any

from app.recorder.state import RAW_MAX_CHARS
from app.session.pointers import SIDE_NAME

RAW_PER_SOURCE_PER_S = 500  # raw messages recorded a second per source; a flood beyond is counted in /log
RAW_SOURCES_MAX = 256  # sources tracked (names come from the network)


class RawLimit:
    """Per-source one-second windows of wall-clock time; safe from any thread.

    :meth:`admit` says whether a message of ``source`` at ``now`` [s] is recorded, and which
    sources' windows it closed with messages left out (``(source, count)``), to be said in
    the log; :meth:`close` returns what the open windows left out."""

    def __init__(self, per_s: int = RAW_PER_SOURCE_PER_S, sources_max: int = RAW_SOURCES_MAX) -> None:
        self.per_s, self.sources_max = per_s, sources_max
        self.dropped = 0  # messages left out in all
        self._lock = threading.Lock()
        self._windows: dict[str, list] = {}  # per source: its second's start [s], recorded, left out

    def admit(self, source: str, now: float) -> tuple[bool, list[tuple[str, int]]]:
        closed: list[tuple[str, int]] = []
        with self._lock:
            window = self._windows.get(source)
            if window is None or now - window[0] >= 1.0:  # a new second for this source
                if window is not None and window[2]:
                    closed.append((source, window[2]))
                if len(self._windows) >= self.sources_max:  # too many names: start over, saying what was left out
                    closed += [(name, w[2]) for name, w in self._windows.items() if w[2] and name != source]
                    self._windows.clear()
                window = self._windows[source] = [now, 0, 0]
            if window[1] >= self.per_s:
                window[2] += 1
                self.dropped += 1
                return False, closed
            window[1] += 1
        return True, closed

    def close(self) -> list[tuple[str, int]]:
        with self._lock:
            left_out = [(source, n) for source, (_start, _recorded, n) in self._windows.items() if n]
            self._windows.clear()
        return left_out

    def text(self, source: str, n: int) -> str:
        return f"{n} more raw pointer messages from {source} not recorded (at most {self.per_s} a second)"


def raw_record(side: str, source: str, message: Any, accepted: bool, reason: Any, wall_s: float) -> dict:
    """The ``/pointer/raw`` message of what ``source`` sent for ``side``: the text as sent
    (bytes decoded, anything else as JSON or its repr), cut at ``RAW_MAX_CHARS``."""
    if isinstance(message, bytes):
        text = message[: RAW_MAX_CHARS * 4].decode("utf-8", errors="replace")
    elif isinstance(message, str):
        text = message
    else:
        try:
            text = json.dumps(message)
        except (TypeError, ValueError):
            text = repr(message)
    return {
        "side": SIDE_NAME.get(side, side),
        "source": str(source),
        "accepted": bool(accepted),
        "reason": None if reason is None else str(reason),
        "raw": text[:RAW_MAX_CHARS],
        "wall_s": round(wall_s, 6),
    }
