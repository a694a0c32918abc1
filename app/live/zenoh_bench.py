"""``biped-teleop bench``: latency from a Zenoh pointer sample's publication to the control tick
that applies it. A benchmark that prints figures, not a test."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time

import numpy as np

from app.errors import AppError
from app.live.zenoh_bridge import ZenohBridge
from app.live.zenoh_config import DEFAULT_PREFIX, open_session, zenoh_config
from app.session.pointers import RejectCounter

# ---------------------------------------------------------------------------------------- latency benchmark
_BENCH_PUBLISHER = r"""
import json, random, sys, time, zenoh
endpoint, prefix, n, hz = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
x0, y0 = float(sys.argv[5]), float(sys.argv[6])
c = zenoh.Config()
c.insert_json5("mode", '"client"'); c.insert_json5("listen/endpoints", "[]")
c.insert_json5("connect/endpoints", json.dumps([endpoint]))
c.insert_json5("scouting/multicast/enabled", "false"); c.insert_json5("scouting/gossip/enabled", "false")
s = zenoh.open(c)
pub = s.declare_publisher(prefix + "/pointer/left", express=True)
t_end = time.monotonic() + 10
while not pub.matching_status.matching and time.monotonic() < t_end:
    time.sleep(0.005)
rng = random.Random(1)
next_t = time.monotonic()
for i in range(n):
    next_t += rng.uniform(0.5, 1.5) / hz  # random phases against the control period
    while time.monotonic() < next_t:
        time.sleep(min(0.001, max(0.0, next_t - time.monotonic())))
    pos = [x0 + 1e-5 * (i + 1), y0, 0.0]
    pub.put(json.dumps({"position": pos, "seq": i, "stamp": time.clock_gettime(time.CLOCK_MONOTONIC)}),
            attachment=b"bench")
time.sleep(0.2)
s.close()
"""


def _free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def zenoh_latency_bench(samples: int = 1000, rate_hz: float = 100.0, prefix: str = DEFAULT_PREFIX) -> dict:
    """Latency from a pointer sample's publication (in another process, over loopback TCP)
    to the control tick that applies it, with the realtime loop running.

    ``received_ms``: publication to the mailbox (transport, intake, validation);
    ``applied_ms``: publication to the start of the tick whose controller reads the new
    pointer (the session polls pointers first thing in a tick); ``tick_done_ms``: to the end
    of that tick. A sample that a newer one replaces before a tick reads it is not applied
    (``samples_applied`` counts the others). Both clocks are CLOCK_MONOTONIC (one per machine). Goal: applied p99 under
    6 ms (one 5 ms control period plus transport). Takes about ``samples / rate_hz`` + 3 s.
    """
    from app.live.runner import LiveLoop
    from app.session.loop import Session, SessionConfig
    from app.session.sources import PointerMailbox

    def mono() -> float:
        return time.clock_gettime(time.CLOCK_MONOTONIC)

    stamps: dict[tuple, float] = {}
    received: list[float] = []

    class StampedMailbox(PointerMailbox):
        def offer(self, side, msg, source, auto_claim=False):
            if msg.stamp is not None:
                received.append((mono() - msg.stamp) * 1e3)
                stamps[tuple(msg.position.tolist())] = msg.stamp
            return super().offer(side, msg, source, auto_claim)

    rejects = RejectCounter()
    mailbox = mailbox_ = StampedMailbox(time.monotonic, rejects)
    session = Session(mailbox, SessionConfig())
    x0, y0 = (float(v) for v in session.sim.sole_position("l")[:2])
    applied: list[float] = []
    done: list[float] = []
    pending: list[tuple] = []

    class TimingSource:
        mailbox = mailbox_  # the live source, wrapped (the bridge refuses input while a replay drives)

        def poll(self, t):
            out = mailbox.poll(t)
            p = out.get("l")
            if p is not None:
                key = tuple(p.tolist())
                stamp = stamps.pop(key, None)
                if stamp is not None:
                    applied.append((mono() - stamp) * 1e3)
                    pending.append(stamp)
            return out

    session.source = TimingSource()

    def on_tick(s):
        mailbox.centre = 0.5 * (s.sim.sole_position("l")[:2] + s.sim.sole_position("r")[:2])

    def observer(s, out):
        while pending:
            done.append((mono() - pending.pop()) * 1e3)

    loop = LiveLoop(session, on_tick=on_tick)
    loop.observers.append(observer)
    port = _free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    bridge = ZenohBridge(open_session(zenoh_config([endpoint])), loop, mailbox, rejects, prefix)
    loop.start()
    bridge.start()
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _BENCH_PUBLISHER, endpoint, prefix, str(samples), str(rate_hz), str(x0), str(y0)],
            timeout=samples / rate_hz + 30,
            capture_output=True,
            text=True,
        )
        if proc.returncode != 0:
            raise AppError(f"the latency benchmark's publisher failed: {proc.stderr.strip()[-300:]}")
        deadline = time.monotonic() + 1.0
        while len(applied) < samples and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        bridge.close()
        loop.stop()

    def stats(ms: list[float]) -> dict:
        a = np.array(ms) if ms else np.array([math.nan])
        return {
            "median": round(float(np.median(a)), 3),
            "p99": round(float(np.percentile(a, 99)), 3),
            "max": round(float(a.max()), 3),
        }

    return {
        "zenoh_latency": {
            "samples_sent": samples,
            "samples_applied": len(applied),
            "rate_hz": rate_hz,
            "received_ms": stats(received),
            "applied_ms": stats(applied),
            "tick_done_ms": stats(done),
            "control_period_ms": round(session.controller.cfg.dt * 1e3, 3),
            "loop_lateness_ms_p99": round(float(np.percentile(list(loop.stats.lateness_ms) or [0.0], 99)), 3),
            "realtime_factor": round(loop.realtime_factor, 3),
            "load_average_1min": round(os.getloadavg()[0], 2),  # other processes on the machine
            "goal": "applied p99 < 6 ms",
            "met": bool(applied) and float(np.percentile(applied, 99)) < 6.0,
        }
    }


def format_latency(r: dict) -> str:
    z = r["zenoh_latency"]
    a, d, r = z["applied_ms"], z["tick_done_ms"], z["received_ms"]
    return (
        f"zenoh intake   publication -> mailbox: median {r['median']} ms, p99 {r['p99']} ms\n"
        f"zenoh latency  publication -> applying tick: median {a['median']} ms, p99 {a['p99']} ms, max {a['max']} ms"
        f" ({z['samples_applied']}/{z['samples_sent']} samples at {z['rate_hz']:g} Hz; goal p99 < 6 ms:"
        f" {'met' if z['met'] else 'NOT met'})\n"
        f"               -> end of that tick: median {d['median']} ms, p99 {d['p99']} ms"
        f" (loop lateness p99 {z['loop_lateness_ms_p99']} ms, load average {z['load_average_1min']})"
    )
