"""The ``sweep`` subcommand (``app/cli.py`` only wires it in); nothing heavy at import."""

from __future__ import annotations

import argparse
import dataclasses
import json


def add_sweep_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="a sweep spec (.toml), or a shipped one by name: ablation, pointer_box, pointer_limits")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default out/sweeps/NAME)")
    p.add_argument(
        "--address", default=None, metavar="tcp://HOST:PORT",
        help="an existing Dask scheduler (default: a local cluster on every core)",
    )  # fmt: skip
    p.add_argument("--workers", type=int, default=None, metavar="N", help="local cluster size (default: every core)")
    p.add_argument("--only", default="", metavar="A,B", help="only the configurations whose name has A or B in it")
    p.add_argument("--dry-run", action="store_true", help="say how many runs there are and how many are cached")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")


def sweep_command(args: argparse.Namespace) -> int:
    import sys

    from app.replay.sweep.sweep import run_sweep

    if args.workers is not None and args.workers < 1:
        print("biped-teleop: --workers takes at least 1", file=sys.stderr)
        return 2
    only = [w for w in args.only.split(",") if w]
    try:
        outcome = run_sweep(args.spec, args.out, args.address, args.workers, not args.json, args.dry_run, only)
    except KeyboardInterrupt:  # before any run started: nothing to keep
        print("interrupted before any run started", file=sys.stderr)
        return 130
    if outcome.interrupted:
        print(f"interrupted: {outcome.cached + outcome.ran} of {outcome.distinct} runs done and kept; "
              "the same command resumes", file=sys.stderr)  # fmt: skip
    if args.json:
        print(json.dumps(dataclasses.asdict(outcome) | {"out": str(outcome.out)}))
    else:
        for f in outcome.files:
            print(f)
        if outcome.errors:
            print(f"{outcome.errors} runs failed: their rows say why (column error)")
    if outcome.interrupted:
        return 130
    return 1 if outcome.errors else 0
