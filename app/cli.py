"""``biped-teleop``: the project's command line."""

from __future__ import annotations

import argparse
import json
import os
import sys

from app.errors import AppError
from controller.errors import ControllerError


def cmd_info(args: argparse.Namespace) -> int:
    from app.info import format_info, robot_info

    info = robot_info(seed=args.seed)
    print(json.dumps(info) if args.json else format_info(info))
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    from app.recording.cli import replay_command

    return replay_command(args)


def cmd_plot(args: argparse.Namespace) -> int:
    from app.recording.cli import plot_command

    return plot_command(args)


def cmd_bench(args: argparse.Namespace) -> int:
    from app.bench import format_bench, run_bench

    result = run_bench(seconds=args.seconds)
    print(json.dumps(result) if args.json else format_bench(result))
    return 0


def cmd_scenario(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "osmesa")  # snapshots render offscreen; before mujoco loads
    from app.paper.scenarios import run_scenario

    metrics = run_scenario(args.n, args.out)
    if args.json:
        print(json.dumps(metrics))
    else:
        print(json.dumps(metrics, indent=2))
        print(f"figures and metrics in {args.out}")
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    import logging

    from app.live.server import serve

    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING, format="%(name)s: %(message)s")
    return serve(args)


def _add_serve_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default: this machine only)")
    p.add_argument("--port", type=int, default=8080, help="web port (0: any free port)")
    p.add_argument("--terrain", default="flat", help="flat or scenario1")
    p.add_argument("--config", choices=("default", "paper"), default="default", help="controller configuration")
    p.add_argument("--seed", type=int, default=0, help="seed of sensor noise and model errors")
    p.add_argument("--no-model-errors", action="store_true", help="give the controller the exact model")
    p.add_argument("--share", action="store_true", help="allow a page to open a public viser share URL")
    p.add_argument(
        "--record",
        nargs="?",
        const="recordings",
        default=None,
        metavar="DIR",
        help="record the session from its start, one MCAP file per session (default DIR: recordings)",
    )
    p.add_argument("--replay", default=None, metavar="FILE", help="start by replaying a recording or pointer track")
    p.add_argument("--verbose", action="store_true", help="log more")
    p.set_defaults(func=cmd_serve, no_zenoh=True)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="biped-teleop", description="Step-by-step teleoperation of a simulated biped."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("info", help="the robot: mass, height, feet, model errors")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_info)
    p = sub.add_parser("replay", help="re-simulate a recording or pointer track (MCAP) headless and summarise")
    from app.recording.cli import add_plot_args, add_replay_args

    add_replay_args(p)
    p.set_defaults(func=cmd_replay)
    p = sub.add_parser("plot", help="paper-style figures of one recording, or two overlaid (A/B)")
    add_plot_args(p)
    p.set_defaults(func=cmd_plot)
    for name in ("serve", "run"):
        p = sub.add_parser(
            name,
            help="the browser app: drive the robot's feet with two gizmos" + (" (= serve)" if name == "run" else ""),
        )
        _add_serve_args(p)
    p = sub.add_parser("scenario", help="reproduce one of the paper's four scenarios: figures and metrics")
    p.add_argument("n", type=int, choices=(1, 2, 3, 4))
    p.add_argument("--out", default="out", help="folder for the PNG figures and metrics JSON")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_scenario)
    p = sub.add_parser("bench", help="time a control step, a physics step and a headless replay")
    p.add_argument("--seconds", type=float, default=6.0, help="simulated seconds to time")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (AppError, ControllerError) as exc:
        print(f"biped-teleop: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
