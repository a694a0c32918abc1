"""``biped-teleop device play TRACK.mcap``: a pointer track over Zenoh, in realtime."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from app.devices.link import DeviceLink
from app.errors import AppError
from app.session.pointers import RejectCounter
from app.session.sources import PointerSample
from app.tracks.format import read_track


def load_track(path: str, until: float | None = None) -> list[PointerSample]:
    """The samples of the track at ``path`` up to ``until`` [s]; :class:`AppError` if none."""
    samples = read_track(path, RejectCounter())
    if until is not None:
        samples = [s for s in samples if s.t <= until]
    if not samples:
        raise AppError(f"track {path} has no pointer samples to play")
    return samples


def play_track(
    samples: list[PointerSample],
    link: DeviceLink,
    speed: float = 1.0,
    relative: bool = False,
    wait_s: float = 10.0,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Publish ``samples`` (:func:`load_track`) at their times (scaled by ``1/speed``) through
    ``link``. ``relative`` shifts the track horizontally so that it starts under the robot's
    feet as ``PREFIX/state`` shows them. Waits up to ``wait_s`` for the server first.
    Returns what was sent and how late."""
    if speed <= 0:
        raise AppError(f"--speed {speed} must be positive")
    if not link.wait_for_server(wait_s):
        raise AppError(
            f"no server subscribes to {link.prefix}/pointer/* through {', '.join(link.connect) or 'the config'} "
            f"after {wait_s:g} s: start biped-teleop serve first, or check --connect and --prefix"
        )
    offset = np.zeros(3)
    if relative:
        state = link.wait_for_state(wait_s)
        if state is None:
            raise AppError(f"no {link.prefix}/state after {wait_s:g} s: cannot play --relative")
        first = {s.side: np.array(s.position) for s in reversed(samples) if s.t <= samples[0].t + 1e-9}
        feet = np.array([state["feet"]["left"], state["feet"]["right"]])
        start = np.array(list(first.values())).mean(axis=0)
        offset[:2] = feet.mean(axis=0)[:2] - start[:2]
    if progress:
        progress(f"playing {len(samples)} samples, {samples[-1].t / speed:.1f} s, as device {link.name}")
    t0 = time.monotonic() - samples[0].t / speed
    late_max = 0.0
    for s in samples:
        due = t0 + s.t / speed
        while (now := time.monotonic()) < due:
            time.sleep(min(due - now, 0.005))
        late_max = max(late_max, now - due)
        link.send(s.side, np.array(s.position) + offset, s.yaw)
    return {
        "samples": len(samples),
        "duration_s": round(samples[-1].t / speed, 3),
        "late_max_ms": round(late_max * 1e3, 2),
        "offset": [round(float(v), 4) for v in offset],
    }
