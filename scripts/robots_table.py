"""The robots side by side, measured on their models: the table of ``assets/robots/README.md``.

``python scripts/robots_table.py`` prints the table; ``--update`` writes it into the README
between the markers (``tests/test_robots_readme.py`` fails when the two differ);
``--stance NAME`` solves the robot's nominal stance for the targets of its description
(``[stance] com_height``, ``width``) and prints the ``[stance.joints]`` block to paste;
``--servos NAME`` prints, per joint, the inertia its servo drives and ``kv dt / I``;
``--stand`` releases each robot at its stance under its servos alone for 5 s and prints how
it stood; ``--scenarios [1,2,3,4]`` runs the paper's scenarios on each robot's shipped tracks
(``biped-teleop scenario N --robot NAME``, seed 0; scenario 4 seeds 0-2) and prints one row per
scenario, the robots side by side (the README's robot table).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import sys

os.environ.setdefault("MUJOCO_GL", "osmesa")  # scenario 1's snapshots render offscreen; before mujoco loads

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from app.robots import available_robots, build_mujoco, load_robot  # noqa: E402
from app.robots.measure import figures, free_inertia, stand  # noqa: E402
from app.robots.stance import solve_stance  # noqa: E402
from controller.robot import build_model  # noqa: E402

README = ROOT / "assets" / "robots" / "README.md"
BEGIN = "<!-- BEGIN robots_table.py output: do not edit by hand -->"
END = "<!-- END robots_table.py output -->"
ORDER = ("biped", "g1", "talos")


def _limits(lo: float, hi: float, unit: str) -> str:
    if lo == float("inf"):
        return "none in the file"
    return f"{lo:g} {unit}" if lo == hi else f"{lo:g}-{hi:g} {unit}"


def rows(name: str) -> list[str]:
    """One robot's column of the table."""
    desc = load_robot(name)
    spec, names = build_mujoco(desc)
    f = figures(desc, spec.compile(), names, build_model(desc.robot))
    held = ", ".join(f"{g} {len(j)}" for g, j in desc.groups.items() if g != "legs")
    legs = desc.servos[0]
    return [
        desc.title,
        f"{f['mass_mujoco_kg']:.2f} / {f['mass_pinocchio_kg']:.2f} kg",
        f"{f['height_m']:.3f} m",
        f"{f['com_height_stance_m']:.3f} m ({100 * f['com_height_stance_m'] / f['com_height_straight_m']:.0f} %)",
        f"{f['com_height_straight_m']:.3f} m",
        f"{f['knee_stance_rad']:.2f} rad",
        f"{f['ankle_pitch_stance_rad']:.2f} rad ({f['ankle_pitch_lower_rad']:.2f} .. {f['ankle_pitch_upper_rad']:.2f})",
        f"{f['sole_length_m']:.3f} x {f['sole_width_m']:.3f} m",
        f"{f['stance_width_m']:.3f} m",
        f"{f['leg_length_m']:.3f} m",
        f"{f['dof_total']} (legs 12, {held}, base 6)",
        _limits(f["leg_torque_min_Nm"], f["leg_torque_max_Nm"], "N m"),
        _limits(f["leg_velocity_min_rads"], f["leg_velocity_max_rads"], "rad/s"),
        f"{_limits(min(legs.kp), max(legs.kp), 'N m/rad')}, {_limits(min(legs.kv), max(legs.kv), 'N m s/rad')}",
    ]


LABELS = [
    "robot",
    "mass (MuJoCo / Pinocchio)",
    "height (straight legs, soles on the floor)",
    "COM height at the stance (of straight legs)",
    "COM height with straight legs",
    "knee at the stance",
    "ankle pitch at the stance (its range)",
    "sole (length x width)",
    "stance width (between sole centres)",
    "leg length (hip frame to sole, straight)",
    "velocity DoF",
    "leg torque limits",
    "leg velocity limits",
    "leg servos: kp, kv",
]


def markdown() -> str:
    names = [n for n in ORDER if n in available_robots()] + [n for n in available_robots() if n not in ORDER]
    cols = [rows(n) for n in names]
    out = ["| | " + " | ".join(f"`{n}`" for n in names) + " |", "|---|" + "---|" * len(names)]
    out += [f"| {label} | " + " | ".join(c[i] for c in cols) + " |" for i, label in enumerate(LABELS)]
    return "\n".join(out)


def stance_block(name: str) -> str:
    desc = load_robot(name)
    legs = solve_stance(desc, desc.stance.com_height, desc.stance.width)
    lines = [f"[stance.joints]  # [rad], solved for COM height {desc.stance.com_height} m, width {desc.stance.width} m"]
    lines += [f"{j} = {a:.6f}" for j, a in zip(desc.robot.leg_joints, legs, strict=True)]
    return "\n".join(lines)


def servo_lines(name: str) -> str:
    desc = load_robot(name)
    spec, names = build_mujoco(desc)
    m = spec.compile()
    inertia = free_inertia(m, names)
    lines = [f"{'joint':32s} {'I [kg m^2]':>11s} {'kv':>8s} {'kv dt / I':>9s} {'effort / kv [rad/s]':>20s}"]
    for j, i in inertia.items():
        servo, k = desc.servo_of(j)
        kv = servo.kv[k]
        lines.append(f"{j:32s} {i:11.4f} {kv:8.1f} {kv * m.opt.timestep / i:9.2f} {desc.limits[j].effort / kv:20.2f}")
    return "\n".join(lines)


def stand_lines() -> str:
    head = ["robot", "COM drift", "COM inside the support polygon by", "worst base tilt", "worst sole tilt"]
    lines = ["| " + " | ".join([*head, "other contacts"]) + " |", "|---|---|---|---|---|---|"]
    for name in ORDER:
        spec, names = build_mujoco(load_robot(name))
        s = stand(spec.compile(), names, 5.0)
        lines.append(
            f"| `{name}` | {1000 * s.com_drift:.1f} mm | {1000 * s.com_margin:.0f} mm | {s.tilt:.4f} rad "
            f"| {s.sole_tilt:.4f} rad | {len(s.foreign)} |"
        )
    return "\n".join(lines)


def _s1(m: dict) -> str:
    d = m["default"]
    contacts = f"{d['swing_obstacle_contacts']} swing-obstacle contacts"
    steps = f"{d['steps']} step{'s' if d['steps'] != 1 else ''}"
    if d["crossed"]:
        return f"crosses ({steps}, {contacts})"
    return f"falls after {steps} ({contacts})" if d["fell"] else f"does not cross ({steps})"


def _s2(m: dict) -> str:
    t = m["time_to_lift_s"]
    cells = [f"{t[k]:g} s" if t[k] is not None else "never lifts" for k in ("com_shifter", "preview_240")]
    return " / ".join(cells)


def _s3(m: dict) -> str:
    cells = []
    for timing in ("1.2s", "1.7s", "2.2s"):
        d = m[timing]["default"]
        if d["fell"] or not d["reached_SR"]:
            cells.append("falls" if d["fell"] else "no SR")
        elif d["e_DTR_to_e_TS_s"] is None:
            cells.append("first lift aborted, no switch")
        else:
            cells.append(f"{d['e_DTR_to_e_TS_s']:g}")
    return " / ".join(cells) + (" s" if any(c[0].isdigit() for c in cells) else "")


def _s4(m: dict) -> str:
    cells = []
    for axis in ("swing_x", "swing_y"):
        rms, fell = m[axis]["zmp_error_rms_m"], m[axis]["fell"]
        on, off = (f"{1000 * rms[k]:.0f}" for k in ("body_rotator_on", "body_rotator_off"))
        falls = [w for w, k in (("on", "body_rotator_on"), ("off", "body_rotator_off")) if fell[k]]
        cells.append(f"{on} / {off}" + (f" ({' and '.join(falls)} falls)" if falls else ""))
    return ", ".join(cells) + " mm"


SCENARIO_ROWS = {
    1: ("scenario 1: obstacle course (default configuration)", _s1),
    2: ("scenario 2: time to lift, COM shifter / preview N = 240", _s2),
    3: ("scenario 3: e_DTR at 1.2 / 1.7 / 2.2 s: from e_DTR to e_TS", _s3),
    4: ("scenario 4: ZMP error RMS along x, y, rotator on / off", _s4),
}


def scenario_lines(numbers: list[int]) -> str:
    """One row per scenario in ``numbers``, a column per robot, from the scenarios' metrics."""
    import tempfile

    from app.paper.scenarios import run_scenario

    names = [n for n in ("biped", "talos", "g1") if n in available_robots()]  # the README's order
    lines = ["| | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    with tempfile.TemporaryDirectory() as tmp:
        for n in numbers:
            label, cell = SCENARIO_ROWS[n]
            cells = [cell(run_scenario(n, pathlib.Path(tmp) / name, robot=name)) for name in names]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--update", action="store_true", help="write the table into assets/robots/README.md")
    ap.add_argument("--stance", metavar="NAME", help="solve and print the stance of robot NAME")
    ap.add_argument("--servos", metavar="NAME", help="print the servos' inertias and kv dt / I of robot NAME")
    ap.add_argument("--stand", action="store_true", help="stand each robot 5 s under its servos and print how")
    ap.add_argument(
        "--scenarios", nargs="?", const="1,2,3,4", metavar="N,N", help="run the paper's scenarios on each robot"
    )
    args = ap.parse_args()
    if args.scenarios:
        print(scenario_lines([int(n) for n in args.scenarios.split(",")]))
        return
    if args.stand:
        print(stand_lines())
        return
    if args.stance or args.servos:
        print(stance_block(args.stance) if args.stance else servo_lines(args.servos))
        return
    table = markdown()
    if not args.update:
        print(table)
        return
    text = README.read_text()
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    README.write_text(f"{head}{BEGIN}\n{table}\n{END}{tail}")
    print(f"updated {README}")


if __name__ == "__main__":
    main()
