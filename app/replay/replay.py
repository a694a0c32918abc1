"""Headless replay of a pointer track as fast as the machine allows, with its summary."""

from __future__ import annotations

import pathlib
import sys
import time
from collections.abc import Callable

from app.replay.loading import load_recording
from app.session.loop import Session, SessionConfig
from app.session.pointers import RejectCounter

SETTLE_S = 0.5  # simulated after the last pointer sample, so the last step can finish


def session_from_track(
    track: str | pathlib.Path, cfg: SessionConfig | None = None, rejects: RejectCounter | None = None
) -> Session:
    """A session driven by an MCAP pointer track (or recording: its pointers, on ``cfg``);
    ``session.source.duration`` is its length. The track's robot and, without one in
    ``cfg``, terrain (its ``track`` metadata) are used; a ``cfg`` for another robot than the
    track's is refused."""
    cfg, source, _ = load_recording(track, cfg=cfg, rejects=rejects)
    return Session(source, cfg)


def replay(
    track: str | pathlib.Path,
    cfg: SessionConfig | None = None,
    progress: Callable[[float, float], None] | None = None,
    on_session: Callable[[Session], None] | None = None,
) -> dict:
    """Run simulation and controller on ``track``; return the summary dictionary."""
    rejects = RejectCounter()
    session = session_from_track(track, cfg, rejects)
    if on_session is not None:
        on_session(session)
    duration = session.source.duration + SETTLE_S
    t0 = time.perf_counter()
    session.run_until(duration, stop_after_fall=SETTLE_S, progress=progress)
    wall = time.perf_counter() - t0
    out = {"track": str(track), "duration_s": round(session.time, 4)}
    out.update(session.metrics.summary())
    out["rejected_messages"] = rejects.total
    out["realtime_factor"] = round(session.time / wall, 2) if wall > 0 else None
    out["final_state_sha256"] = session.sim.state_sha256()
    return out


def print_progress(t: float, total: float) -> None:
    width = 30
    k = int(width * min(1.0, t / total)) if total > 0 else width
    sys.stderr.write(f"\r[{'#' * k}{'.' * (width - k)}] {t:5.1f}/{total:.1f} s simulated")
    sys.stderr.flush()
    if t >= total - 1.0:
        sys.stderr.write("\n")
