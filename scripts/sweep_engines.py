"""Ray against Dask distributed for `biped-teleop sweep`: the numbers of docs/sweeps.md.

    python scripts/sweep_engines.py [--rounds 2] [--python-ray /path/to/venv-with-ray/bin/python]

Each engine, in a fresh process, alternated over ``--rounds``: import time, start-up of a
local cluster of two single-threaded worker processes (until both run a task), per-task cost
of 1000 no-op tasks (throughput) and of 100 one-at-a-time no-op round trips (latency), and a
real replay (``lift_hold_right``, the same on both): 2 to warm the workers, then 8, against
the sum of the replays' own wall times (the overhead per task on two workers), and shut-down.
Ray is not a dependency: give ``--python-ray`` an interpreter that has it and this project
(``uv pip install ray -e .`` in a scratch venv); without one only Dask is measured.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

TRACK = "lift_hold_right"


def noop(x):
    return x


def real_replay(seed: int) -> tuple[str, float]:
    t0 = time.perf_counter()
    from app.paths import resolve_track
    from app.replay.verify import replay_file

    s = replay_file(resolve_track(TRACK), settings=[f"seed={seed}"])
    return s["final_state_sha256"], time.perf_counter() - t0


def measure(engine: str) -> dict:
    t0 = time.perf_counter()
    if engine == "dask":
        from dask.distributed import Client, LocalCluster

        imported = time.perf_counter() - t0
        t0 = time.perf_counter()
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        client.wait_for_workers(2)

        def many(fn, args):
            return client.gather(client.map(fn, args, pure=False))

        def one(fn, arg):
            return client.submit(fn, arg, pure=False).result()

        def stop():
            client.close()
            cluster.close()
    else:
        import ray

        imported = time.perf_counter() - t0
        t0 = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        remote = {fn: ray.remote(num_cpus=1)(fn) for fn in (noop, real_replay)}

        def many(fn, args):
            return ray.get([remote[fn].remote(a) for a in args])

        def one(fn, arg):
            return ray.get(remote[fn].remote(arg))

        stop = ray.shutdown
    many(noop, range(2))
    started = time.perf_counter() - t0
    t0 = time.perf_counter()
    many(noop, range(1000))
    throughput = (time.perf_counter() - t0) / 1000
    latency = []
    for i in range(100):
        t = time.perf_counter()
        one(noop, i)
        latency.append(time.perf_counter() - t)
    many(real_replay, [100, 101])
    t0 = time.perf_counter()
    replays = many(real_replay, range(8))
    wall = time.perf_counter() - t0
    inside = sum(r[1] for r in replays)
    t0 = time.perf_counter()
    stop()
    return {
        "engine": engine,
        "import_s": round(imported, 2),
        "start_two_workers_s": round(started, 2),
        "noop_per_task_ms": round(1000 * throughput, 2),
        "noop_round_trip_median_ms": round(1000 * statistics.median(latency), 2),
        "replay_s": round(inside / 8, 2),
        "replay_overhead_per_task_ms": round(1000 * (wall - inside / 2) / 4, 1),
        "stop_s": round(time.perf_counter() - t0, 2),
        "final_state": replays[0][0][:12],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--python-ray", default=None, help="a Python with ray and this project installed")
    ap.add_argument("--child", choices=("dask", "ray"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(measure(args.child)))
        return
    engines = [("dask", sys.executable)] + ([("ray", args.python_ray)] if args.python_ray else [])
    for _ in range(args.rounds):
        for engine, python in engines:
            out = subprocess.run([python, __file__, "--child", engine], capture_output=True, text=True, check=True)
            print(out.stdout.strip().splitlines()[-1], flush=True)


if __name__ == "__main__":
    main()
