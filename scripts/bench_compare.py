"""Speed of two or more revisions, measured the only way that compares them: alternated runs
of the working tree's ``app.bench.run_bench`` (copied into each revision, so every revision is
measured the same way), each in a fresh process pinned to one core. Unpinned, a run's median
moves by 20-50 % between processes on a 2-core machine.

    python scripts/bench_compare.py d6abb33 .    # "." is the working tree
    python scripts/bench_compare.py d6abb33 . --reps 5 --seconds 10

Prints, per revision, the medians over its runs of the control step [us], the physics step
[us] (mj_step alone), the control step in physics steps and the headless replay as a
fraction of the physics-only bound, each run's pair of ratios, and the control step's ratio
to the first revision's. A benchmark, not a test.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CODE = (
    "import json, sys; from app.bench import run_bench; "
    "print(json.dumps(run_bench(float(sys.argv[1]), rounds=1, parts=False)))"
)


def checkout(rev: str, into: Path) -> Path:
    """The tree of ``rev`` (``git archive``), or the working tree for "."; either way with the
    working tree's ``app/bench.py``."""
    if rev == ".":
        return ROOT
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True, capture_output=True).stdout
    tree = into / rev.replace("/", "_")
    tree.mkdir()
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(tree, filter="data")
    shutil.copy(ROOT / "app" / "bench.py", tree / "app" / "bench.py")
    return tree


def bench(tree: Path, seconds: float, cpu: int) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    out = subprocess.run(
        [sys.executable, "-c", CODE, str(seconds)],
        env=env,
        cwd=tempfile.gettempdir(),  # not the working tree: the revision's own packages only
        capture_output=True,
        text=True,
        check=True,
        preexec_fn=lambda: os.sched_setaffinity(0, {cpu}),
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("revs", nargs="+", help='git revisions; "." is the working tree')
    ap.add_argument("--reps", type=int, default=4, help="alternated runs per revision")
    ap.add_argument("--seconds", type=float, default=6.0, help="simulated seconds per run")
    ap.add_argument("--cpu", type=int, default=max(os.sched_getaffinity(0)), help="the core to pin to")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        trees = {rev: checkout(rev, Path(tmp)) for rev in args.revs}
        runs: dict[str, list[dict]] = {rev: [] for rev in args.revs}
        for _ in range(args.reps):
            for rev, tree in trees.items():
                runs[rev].append(bench(tree, args.seconds, args.cpu))
    print(f"{args.reps} alternated runs of {args.seconds:g} s per revision, pinned to CPU {args.cpu}; medians")
    print(f"{'revision':>12}  control [us]  physics [us]  control/physics  replay/bound  vs first  (each run)")
    first = None
    for rev, rs in runs.items():
        control = statistics.median(r["control_step_us"]["median"] for r in rs)
        physics = statistics.median(r["physics_step_us"]["median"] for r in rs)
        steps = statistics.median(r["ratios"]["control_step_in_physics_steps"] for r in rs)
        replay = statistics.median(r["ratios"]["replay_fraction_of_physics_bound"] for r in rs)
        each = ", ".join(
            f"{r['ratios']['control_step_in_physics_steps']:.2f}/{r['ratios']['replay_fraction_of_physics_bound']:.0%}"
            for r in rs
        )
        first = first or control
        row = f"{rev:>12}  {control:12.1f}  {physics:12.1f}  {steps:15.2f}  {replay:12.1%}  x{control / first:.3f}"
        print(f"{row}  ({each})")


if __name__ == "__main__":
    main()
