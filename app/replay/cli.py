"""The ``replay`` and ``plot`` subcommands (``app/cli.py`` only wires them in).

Imports nothing heavy at module level: ``biped-teleop --help`` builds every parser.
"""

from __future__ import annotations

import argparse
import json


def add_replay_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("track", help="a recording (recordings/session-*.mcap) or a pointer track (.mcap)")
    p.add_argument("--headless", action="store_true", help="no UI (the only mode here; the browser: serve --replay)")
    p.add_argument(
        "--verify",
        action="store_true",
        help="compare with the recorded /state tick by tick; with other versions than the recording's, its "
        "behaviour (exit 0: bit-exact, 3: behaviour matches, 1: diverged)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="re-simulate under another setting, e.g. body_rotator=false, com_generator=preview_240, "
        "reach_clamp=false, seed=3 (repeatable; an unknown key lists the valid ones)",
    )
    p.add_argument("--out", default=None, metavar="OUT.mcap", help="write the re-simulated run as a recording")
    p.add_argument(
        "--config",
        choices=("default", "paper"),
        default=None,
        help="controller preset instead of the recorded one (a plain track: default)",
    )
    p.add_argument("--terrain", default=None, help="terrain (default: the file's own, else flat)")
    p.add_argument("--seed", type=int, default=None, help="seed of sensor noise and model errors (as --set seed=N)")
    p.add_argument("--no-model-errors", action="store_true", help="give the controller the exact model")
    add_robot_arg(p, "the robot (default: the file's own; a file for another robot is refused)")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")


def add_robot_arg(p: argparse.ArgumentParser, help_text: str, default: str | None = None) -> None:
    """``--robot NAME``: one of the shipped descriptions (``assets/robots/NAME.toml``)."""
    from app.robots import available_robots

    p.add_argument("--robot", choices=available_robots(), default=default, help=help_text)


def replay_command(args: argparse.Namespace) -> int:
    from app.paths import resolve_track
    from app.replay.replay import print_progress
    from app.replay.verify import EXIT_CODES, format_summary, replay_file
    from controller import ControllerConfig

    settings = list(getattr(args, "set", []) or [])
    if getattr(args, "terrain", None):
        settings.insert(0, f"terrain={args.terrain}")
    if getattr(args, "seed", None) is not None:
        settings.insert(0, f"seed={args.seed}")
    if getattr(args, "no_model_errors", False):
        settings.append("model_errors=off")
    preset = getattr(args, "config", None)
    controller = None
    if preset is not None:
        controller = ControllerConfig.paper() if preset == "paper" else ControllerConfig.default()
    robot = getattr(args, "robot", None)
    summary = replay_file(
        resolve_track(args.track, robot),
        settings=settings,
        controller=controller,
        verify=getattr(args, "verify", False),
        out=getattr(args, "out", None),
        progress=None if args.json else print_progress,
        robot=robot,
    )
    print(json.dumps(summary) if args.json else format_summary(summary))
    return EXIT_CODES[summary["verdict"]] if "verdict" in summary else 0


def add_plot_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="+", metavar="FILE", help="one recording, or two to overlay (A then B)")
    p.add_argument("--out", default="out/plots", help="folder for the PNG figures")
    p.add_argument("--label", action="append", default=[], help="legend label of each file (default: file names)")
    add_robot_arg(p, "the robot of a plain track (default: the file's own)")
    p.add_argument("--json", action="store_true", help="print the written files as JSON")


def plot_command(args: argparse.Namespace) -> int:
    from app.errors import UnknownChoiceError
    from app.figures.recordings import plot_recordings

    if len(args.files) > 2:
        raise UnknownChoiceError(f"plot takes one or two recordings, got {len(args.files)}")
    from app.paths import resolve_track

    files = [resolve_track(f, args.robot) for f in args.files]
    written = plot_recordings(files, args.out, labels=args.label or None, robot=args.robot)
    if args.json:
        print(json.dumps({"figures": [str(p) for p in written]}))
    else:
        for path in written:
            print(path)
    return 0
