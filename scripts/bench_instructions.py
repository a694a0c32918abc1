"""Instructions per tick and per control step of two or more revisions, counted by Valgrind
(``valgrind --tool=callgrind``): a count, not a time, so it is the same on a loaded machine
and comparable run to run where ``scripts/bench_compare.py``'s times move by more than a
small speed-up. Each revision's tree (``git archive``, "." the working tree) replays
``lift_hold_right`` for 0.5 s, then ``--ticks`` ticks are counted: once whole (each tick
inside ``itertools.starmap``, the only C function Valgrind is told to count in), once only
the control step. About a minute per count; Valgrind must be installed (``apt-get install
valgrind``). Instructions are not time (Python's run slower per instruction than MuJoCo's),
but fewer of them, with the same results, is a speed-up.

    python scripts/bench_instructions.py 6619cba .
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_compare import checkout

TRACK = Path(__file__).resolve().parent.parent / "recordings" / "lift_hold_right.mcap"
CODE = """
import itertools, sys
from app.replay.replay import session_from_track
s = session_from_track(sys.argv[1])
s.run_until(0.5, stop_after_fall=0.0)
n, what = int(sys.argv[2]), sys.argv[3]
if what == "tick":
    list(itertools.starmap(s.tick, itertools.repeat((), n)))
else:
    step = s.controller.step
    s.controller.step = lambda r: next(itertools.starmap(step, ((r,),)))
    for _ in range(n):
        s.tick()
print(s.sim.state_sha256())
"""


def count(tree: Path, ticks: int, what: str) -> tuple[int, str]:
    """Instructions in ``ticks`` ticks (``what``: "tick" or "step") and the final state hash."""
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [
            "valgrind",
            "--tool=callgrind",
            "--collect-atstart=no",
            "--toggle-collect=starmap_next",
            f"--callgrind-out-file={tmp}/out",
            sys.executable,
            "-c",
            CODE,
            str(TRACK),
            str(ticks),
            what,
        ]
        r = subprocess.run(cmd, env=env, cwd=tmp, capture_output=True, text=True, check=True)
    collected = re.search(r"Collected : (\d+)", r.stderr)
    if collected is None:
        raise SystemExit(f"no count from valgrind:\n{r.stderr[-2000:]}")
    return int(collected.group(1)), r.stdout.strip().splitlines()[-1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("revs", nargs="+", help='git revisions; "." is the working tree')
    ap.add_argument("--ticks", type=int, default=200, help="ticks counted")
    args = ap.parse_args()
    if shutil.which("valgrind") is None:
        raise SystemExit("valgrind is not installed (apt-get install valgrind)")
    print(f"instructions per tick and per control step over {args.ticks} ticks of {TRACK.name}")
    print(f"{'revision':>12}  {'per tick':>10}  {'per step':>10}  tick vs first  step vs first  final state")
    first = None
    with tempfile.TemporaryDirectory() as tmp:
        for rev in args.revs:
            tree = checkout(rev, Path(tmp))
            (tick, digest), (step, _) = count(tree, args.ticks, "tick"), count(tree, args.ticks, "step")
            tick, step = tick / args.ticks, step / args.ticks
            first = first or (tick, step)
            ratios = f"{tick / first[0]:13.3f}  {step / first[1]:13.3f}"
            print(f"{rev:>12}  {tick:10.0f}  {step:10.0f}  {ratios}  {digest[:12]}")


if __name__ == "__main__":
    main()
