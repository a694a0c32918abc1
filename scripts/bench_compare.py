"""Control-step cost of two or more revisions, measured the only way that compares them:
alternated runs of ``app.bench.run_bench``, each in a fresh process pinned to one core.
Unpinned, a run's median moves by 20-50 % between processes on a 2-core machine.

    python scripts/bench_compare.py d700ece HEAD .    # "." is the working tree
    python scripts/bench_compare.py d700ece . --reps 5 --seconds 10

Prints each revision's per-run medians [us], their median, and its ratio to the first.
A benchmark, not a test: run it on an otherwise idle machine."""

from __future__ import annotations

import argparse
import io
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CODE = "import json, sys; from app.bench import run_bench; print(json.dumps(run_bench(float(sys.argv[1]))))"


def checkout(rev: str, into: Path) -> Path:
    """The tree of ``rev`` (``git archive``), or the working tree for "."."""
    if rev == ".":
        return ROOT
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True, capture_output=True).stdout
    tree = into / rev.replace("/", "_")
    tree.mkdir()
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(tree, filter="data")
    return tree


def control_step_median(tree: Path, seconds: float, cpu: int) -> float:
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
    return json.loads(out.stdout.strip().splitlines()[-1])["control_step_us"]["median"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("revs", nargs="+", help='git revisions; "." is the working tree')
    ap.add_argument("--reps", type=int, default=4, help="alternated runs per revision")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--cpu", type=int, default=max(os.sched_getaffinity(0)), help="the core to pin to")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        trees = {rev: checkout(rev, Path(tmp)) for rev in args.revs}
        runs: dict[str, list[float]] = {rev: [] for rev in args.revs}
        for _ in range(args.reps):
            for rev, tree in trees.items():
                runs[rev].append(control_step_median(tree, args.seconds, args.cpu))
    first = statistics.median(runs[args.revs[0]])
    print(f"control step median [us], {args.reps} alternated runs of {args.seconds:g} s, pinned to CPU {args.cpu}")
    for rev, meds in runs.items():
        m = statistics.median(meds)
        print(f"{rev:>12}  {m:7.1f}  x{m / first:.3f}   runs: {', '.join(f'{v:.1f}' for v in meds)}")


if __name__ == "__main__":
    main()
