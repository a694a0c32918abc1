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

    info = robot_info(args.robot, seed=args.seed)
    print(json.dumps(info) if args.json else format_info(info))
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    from app.replay.cli import replay_command

    return replay_command(args)


def cmd_plot(args: argparse.Namespace) -> int:
    from app.replay.cli import plot_command

    return plot_command(args)


def cmd_sweep(args: argparse.Namespace) -> int:
    from app.replay.sweep.cli import sweep_command

    return sweep_command(args)


def cmd_push_limits(args: argparse.Namespace) -> int:
    from app.push_limits import DIRECTIONS, GENERATORS, PHASES, format_push_limits, push_limits

    def pick(value: str | None, choices, what: str) -> tuple[str, ...]:
        if value is None:
            return tuple(choices)
        picked = tuple(v.strip() for v in value.split(","))
        unknown = [v for v in picked if v not in choices]
        if unknown:
            raise AppError(f"push-limits: unknown {what} {', '.join(unknown)}; choose from {', '.join(choices)}")
        return picked

    progress = None if args.json else (lambda line: print(line, file=sys.stderr, flush=True))
    result = push_limits(
        args.robot,
        args.seed,
        args.duration,
        args.max_force,
        args.resolution,
        pick(args.generators, GENERATORS, "generator"),
        pick(args.phases, PHASES, "phase"),
        pick(args.directions, DIRECTIONS, "direction"),
        progress,
    )
    print(json.dumps(result) if args.json else format_push_limits(result))
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from app.bench import bench_robots, format_bench, format_bench_robots, run_bench, run_bench_robots
    from app.live.zenoh_bench import format_latency, zenoh_latency_bench

    robots = bench_robots(args.robot)
    if len(robots) == 1:
        result = run_bench(seconds=args.seconds, robot=robots[0], rounds=args.rounds)
        text = format_bench(result)
    else:
        result = run_bench_robots(robots, seconds=args.seconds, rounds=args.rounds)
        text = format_bench_robots(result)
    if not args.no_latency:
        result.update(zenoh_latency_bench())
        text += "\n" + format_latency(result)
    if args.live is not None:
        from app.live.bench import format_live, live_bench

        result.update(live_bench(seconds=args.live))
        text += "\n" + format_live(result)
    print(json.dumps(result) if args.json else text)
    return 0


def cmd_scenario(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "osmesa")  # snapshots render offscreen; before mujoco loads
    from app.paper.scenarios import run_scenario

    metrics = run_scenario(args.n, args.out, args.robot)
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
    p.add_argument("--terrain", default="flat", help="flat, scenario1 or stairs")
    p.add_argument("--config", choices=("default", "paper"), default="default", help="controller configuration")
    p.add_argument("--seed", type=int, default=0, help="seed of sensor noise and model errors")
    p.add_argument("--no-model-errors", action="store_true", help="give the controller the exact model")
    p.add_argument("--share", action="store_true", help="allow a page to open a public viser share URL")
    p.add_argument("--plain-light", action="store_true", help="no environment map nor shadows: for a browser "
                   "without a GPU (software WebGL then shows the page in about 1.5 s, not 15)")  # fmt: skip
    p.add_argument(
        "--token",
        default=None,
        help="the page's token (default: $BIPED_TELEOP_TOKEN, else a random one; the printed URL carries it)",
    )
    p.add_argument("--no-token", action="store_true", help="no token: any page of this machine's own origin drives "
                   "(only with a loopback --host)")  # fmt: skip
    p.add_argument(
        "--allow-origin",
        metavar="ORIGIN",
        action="append",
        default=[],
        help="also accept pages from ORIGIN (repeatable), e.g. https://robot.lab.example behind a reverse proxy",
    )
    p.add_argument(
        "--record",
        nargs="?",
        const="recordings",
        default=None,
        metavar="DIR",
        help="record the session from its start, one MCAP file per session (default DIR: recordings)",
    )
    p.add_argument("--replay", default=None, metavar="FILE", help="start by replaying a recording or pointer track")
    from app.replay.cli import add_robot_arg

    add_robot_arg(p, "the robot to drive (default biped; a --replay file brings its own)")
    p.add_argument("--verbose", action="store_true", help="log more")
    from app.live.zenoh_config import add_zenoh_arguments

    add_zenoh_arguments(p)
    p.set_defaults(func=cmd_serve)


# ---------------------------------------------------------------------------------------- devices (Zenoh)
def _device_link(args: argparse.Namespace):
    from app.devices.link import DeviceLink

    return DeviceLink(args.name, args.connect, args.prefix, args.zenoh_config, wait_s=args.wait)


def cmd_device_play(args: argparse.Namespace) -> int:
    from app.devices.play import load_track, play_track

    samples = load_track(args.track, args.until)  # a bad track fails before any network
    try:
        with _device_link(args) as link:
            summary = play_track(
                samples, link, speed=args.speed, relative=args.relative, wait_s=args.wait,
                progress=None if args.json else print, follow=args.follow,
            )  # fmt: skip
    except KeyboardInterrupt:
        return 130
    print(json.dumps(summary) if args.json else f"played: {summary}")
    return 0


def cmd_device_keyboard(args: argparse.Namespace) -> int:
    from app.devices.keyboard import run_keyboard

    try:
        with _device_link(args) as link:
            return run_keyboard(link, wait_s=args.wait)
    except KeyboardInterrupt:
        return 130


def cmd_device_spacemouse(args: argparse.Namespace) -> int:
    from app.devices.spacemouse import open_spacemouse, run_spacemouse

    psm = open_spacemouse()  # says what is missing before any network
    try:
        with _device_link(args) as link:
            return run_spacemouse(link, psm, wait_s=args.wait)
    except KeyboardInterrupt:
        return 130


def add_device_parser(sub) -> None:
    """``biped-teleop device play|keyboard|spacemouse``: pointer devices over Zenoh."""
    dev = sub.add_parser("device", help="a pointer device over Zenoh: play a track, keyboard, SpaceMouse")
    dsub = dev.add_subparsers(dest="device", required=True)

    def common(p: argparse.ArgumentParser, name: str) -> None:
        p.add_argument(
            "--connect", metavar="ENDPOINT", action="append", default=None,
            help="the server's (or a router's) Zenoh endpoint, repeatable (default tcp/127.0.0.1:7447)",
        )  # fmt: skip
        p.add_argument("--name", default=name, help=f"device name, its liveliness token PREFIX/device/NAME ({name})")
        p.add_argument("--prefix", default="biped", help="key prefix (default biped)")
        p.add_argument("--zenoh-config", metavar="FILE.json5", default=None, help="a Zenoh config (TLS, user...)")
        p.add_argument("--wait", type=float, default=10.0, help="seconds to wait for the server (default 10)")

    p = dsub.add_parser("play", help="play a pointer track (MCAP) over Zenoh in realtime")
    p.add_argument("track", help="an .mcap file with /pointer/left and /pointer/right (see recordings/)")
    p.add_argument("--until", type=float, default=None, help="stop at this track time [s]")
    p.add_argument("--speed", type=float, default=1.0, help="playback speed (1 = realtime)")
    p.add_argument("--relative", action="store_true", help="start the track under the robot's feet, where it is")
    p.add_argument(
        "--follow", action="store_true", help="pace the track by the robot's clock: wait for a slow or delayed robot"
    )
    p.add_argument("--json", action="store_true", help="print one JSON summary line")
    common(p, "play")
    p.set_defaults(func=cmd_device_play)
    p = dsub.add_parser("keyboard", help="drive the pointers from this terminal")
    common(p, "keyboard")
    p.set_defaults(func=cmd_device_keyboard)
    p = dsub.add_parser("spacemouse", help="drive the pointers with a 3Dconnexion SpaceMouse (needs pyspacemouse)")
    common(p, "spacemouse")
    p.set_defaults(func=cmd_device_spacemouse)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="biped-teleop", description="Step-by-step teleoperation of a simulated biped."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    from app.replay.cli import add_plot_args, add_replay_args, add_robot_arg

    p = sub.add_parser("info", help="the robot: mass, height, feet, model errors")
    add_robot_arg(p, "the robot (default biped)", "biped")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_info)
    p = sub.add_parser("replay", help="re-simulate a recording or pointer track (MCAP) headless and summarise")
    add_replay_args(p)
    p.set_defaults(func=cmd_replay)
    p = sub.add_parser("sweep", help="many replays (tracks x configurations x seeds) on a Dask cluster, cached")
    from app.replay.sweep.cli import add_sweep_args

    add_sweep_args(p)
    p.set_defaults(func=cmd_sweep)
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
    add_robot_arg(p, "the robot (default biped): its tracks, scaled to its size", "biped")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_scenario)
    p = sub.add_parser(
        "push-limits", help="the largest push withstood, per direction, phase and COM generator (a table)"
    )
    add_robot_arg(p, "the robot (default biped)", "biped")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--duration", type=float, default=0.1, help="the push's duration [s] (default 0.1)")
    p.add_argument("--max-force", type=float, default=1000.0, help="the bisection's upper force [N] (default 1000)")
    p.add_argument("--resolution", type=float, default=5.0, help="bisect to this force [N] (default 5)")
    p.add_argument("--generators", help="shifter,preview (default both)")
    p.add_argument("--phases", help="double,single (default both)")
    p.add_argument("--directions", help="forward,back,left,right (default all)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_push_limits)
    p = sub.add_parser("bench", help="time a control step, a physics step and a headless replay")
    p.add_argument("--seconds", type=float, default=6.0, help="simulated seconds to time")
    p.add_argument(
        "--robot",
        default="biped",
        metavar="NAMES",
        help="the robot (default biped), or several side by side: biped,g1 or all (the ratios of each "
        "and each control step over the first's)",
    )
    p.add_argument("--rounds", type=int, default=3, help="alternated rounds (default 3)")
    p.add_argument("--no-latency", action="store_true", help="leave out the Zenoh latency bench")
    p.add_argument(
        "--live",
        type=float,
        nargs="?",
        const=60.0,
        default=None,
        metavar="S",
        help="also time a real serve with 5 non-rendering viewers for S seconds (default 60)",
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_bench)
    add_device_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (AppError, ControllerError) as exc:
        print(f"biped-teleop: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `biped-teleop info | head`: the reader left; say nothing more
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
