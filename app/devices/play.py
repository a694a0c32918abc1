"""``biped-teleop device play TRACK.mcap``: a pointer track over Zenoh, in realtime or at the robot's pace.

A track is open loop: played on the wall clock, it goes on whatever the robot does. Across
a slow link, or to a server that runs slower than realtime, an operator would not: he
watches the robot (late, by the link's delay) and waits for it. ``follow`` plays the track
on the robot's simulation clock as the device sees it in ``PREFIX/state``, which does that.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from app.devices.link import DeviceLink
from app.errors import AppError
from app.session.pointers import RejectCounter
from app.session.sources import PointerSample
from app.tracks.format import read_track

EXTRAPOLATE_S = 0.1  # [s] how long --follow runs the robot's clock on between two states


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
    follow: bool = False,
) -> dict:
    """Publish ``samples`` (:func:`load_track`) at their times (scaled by ``1/speed``) through
    ``link``. ``relative`` shifts the track horizontally so that it starts under the robot's
    feet as ``PREFIX/state`` shows them; ``follow`` paces it by the robot's clock
    (:func:`_play_following`). Waits up to ``wait_s`` for the server first.
    Returns what was sent and how late."""
    if speed <= 0:
        raise AppError(f"--speed {speed} must be positive")
    if not link.wait_for_server(wait_s):
        raise AppError(
            f"no server subscribes to {link.prefix}/pointer/* through {', '.join(link.connect) or 'the config'} "
            f"after {wait_s:g} s: start biped-teleop serve first, or check --connect and --prefix"
        )
    offset = np.zeros(3)
    state = link.wait_for_state(wait_s) if relative or follow else None
    if (relative or follow) and state is None:
        option = "--relative" if relative else "--follow"
        raise AppError(f"no {link.prefix}/state after {wait_s:g} s: cannot play {option}")
    if relative:
        first = {s.side: np.array(s.position) for s in reversed(samples) if s.t <= samples[0].t + 1e-9}
        feet = np.array([state["feet"]["left"], state["feet"]["right"]])
        start = np.array(list(first.values())).mean(axis=0)
        offset[:2] = feet.mean(axis=0)[:2] - start[:2]
    if progress:
        progress(f"playing {len(samples)} samples, {samples[-1].t / speed:.1f} s, as device {link.name}")
    if follow:
        return {**_play_following(samples, link, offset, speed, wait_s), "offset": [round(float(v), 4) for v in offset]}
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


def _play_following(
    samples: list[PointerSample], link: DeviceLink, offset: np.ndarray, speed: float, wait_s: float
) -> dict:
    """Send each sample once the robot's simulation clock, as the device sees it in
    ``PREFIX/state``, has run its track time (scaled by ``1/speed``) since the start: a robot
    slower than realtime, or seen late, is waited for. Between two states that clock runs
    at the wall clock's pace for at most ``EXTRAPOLATE_S`` (states that a jittery link
    bunches up still give a steady stream). When it jumps (a stalled link delivers the
    states it held at once), the samples it leaves behind are not sent: only each side's
    newest due one, as an operator who looks back at the robot moves his hand to where it
    should be now. Stops with :class:`AppError` when no new state comes for ``wait_s`` or
    the robot's clock goes back (a reset)."""
    state = link.state()
    t_sim0, t_track0 = state["t"], samples[0].t
    last_t, last_new = t_sim0, time.monotonic()
    t_wall0, tau = last_new, t_track0
    i, sent, skipped = 0, 0, 0
    while i < len(samples):
        state, now = link.state(), time.monotonic()
        if state["t"] != last_t:
            last_t, last_new = state["t"], now
        elif now - last_new > wait_s:
            raise AppError(f"no new {link.prefix}/state for {wait_s:g} s: the server is paused or gone")
        if state["t"] < t_sim0:
            raise AppError("the robot's clock went back (a reset on the page): the track stops")
        robot = last_t + min(now - last_new, EXTRAPOLATE_S)
        tau = max(tau, t_track0 + (robot - t_sim0) * speed)
        due: dict[str, PointerSample] = {}
        while i < len(samples) and samples[i].t <= tau + 1e-9:
            skipped += samples[i].side in due
            due[samples[i].side] = samples[i]
            i += 1
        for s in due.values():
            link.send(s.side, np.array(s.position) + offset, s.yaw)
            sent += 1
        time.sleep(0.005)
    return {
        "samples": len(samples),
        "sent": sent,
        "skipped": skipped,
        "duration_s": round((samples[-1].t - t_track0) / speed, 3),
        "wall_s": round(time.monotonic() - t_wall0, 3),
        "follow": True,
    }
