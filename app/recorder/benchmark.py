"""What recording costs the realtime loop: the observer's time per tick, the loop's lateness
with and without it, and the file size per simulated minute.

``python -m app.recorder.benchmark [SECONDS]`` runs a shipped track in the realtime
:class:`~app.live.runner.LiveLoop` twice (without, then with a :class:`Recorder`).
"""

from __future__ import annotations

import json
import pathlib
import sys
import tempfile
import time

import numpy as np

from app.live.runner import LiveLoop
from app.paths import RECORDINGS
from app.recorder.recorder import Recorder
from app.replay.replay import session_from_track


def _run(seconds: float, folder: pathlib.Path | None) -> dict:
    session = session_from_track(RECORDINGS / "walk_forward_6.mcap")
    loop = LiveLoop(session)
    cost: list[float] = []
    rec = None
    if folder is not None:
        rec = Recorder(session, folder / "bench.mcap")

        def timed(s, out) -> None:
            t0 = time.perf_counter()
            rec(s, out)
            cost.append(time.perf_counter() - t0)

        loop.observers.append(timed)
    cpu0 = time.process_time()
    loop.start()
    time.sleep(seconds)
    loop.stop()
    cpu = time.process_time() - cpu0
    late = np.array(loop.stats.lateness_ms)
    out = {
        "ticks": loop.stats.ticks,
        "lateness_median_ms": round(float(np.median(late)), 3),
        "lateness_p99_ms": round(float(np.percentile(late, 99)), 3),
        "cpu_per_tick_us": round(cpu / max(1, loop.stats.ticks) * 1e6, 1),
    }
    if rec is not None:
        rec.close()
        c = np.array(cost) * 1e6
        out.update(
            observer_median_us=round(float(np.median(c)), 1),
            observer_mean_us=round(float(c.mean()), 1),
            observer_p99_us=round(float(np.percentile(c, 99)), 1),
            bytes=rec.bytes_written,
            mb_per_simulated_minute=round(rec.bytes_written / session.time * 60 / 1e6, 2),
        )
    return out


def measure(seconds: float = 5.0) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        return {"without": _run(seconds, None), "with": _run(seconds, pathlib.Path(tmp))}


if __name__ == "__main__":
    print(json.dumps(measure(float(sys.argv[1]) if len(sys.argv) > 1 else 5.0), indent=2))
