"""Print the robot's tables (links, joints, servos, sensors, key dimensions) as markdown.

The tables of ``assets/README.md`` are this script's output, pasted between the
``robot_table.py`` markers; ``tests/test_robot_model.py`` checks that they still match the
model. After changing ``scripts/build_robot.py`` or ``app/sim.py``'s sensor settings, run
``python scripts/robot_table.py --update`` (or paste the printed output by hand).
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from app.info import robot_info  # noqa: E402

README = ROOT / "assets" / "README.md"
BEGIN = "<!-- BEGIN robot_table.py output: do not edit by hand -->"
END = "<!-- END robot_table.py output -->"

AXES = {(1.0, 0.0, 0.0): "x", (0.0, 1.0, 0.0): "y", (0.0, 0.0, 1.0): "z"}


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def _num(x: float, fmt: str) -> str:
    """``fmt`` of ``x`` without a minus sign on a value that shows as zero."""
    text = fmt.format(x)
    return fmt.format(0.0) if float(text) == 0.0 else text


def _vec(v: list[float], fmt: str = "{:.3f}") -> str:
    return "(" + ", ".join(_num(x, fmt) for x in v) + ")"


def markdown(info: dict | None = None) -> str:
    """The tables as markdown text (no trailing newline)."""
    d = info if info is not None else robot_info(seed=0)
    legs, reach = d["leg_m"], d["reach"]
    fl, fr = d["feet"]["left"], d["feet"]["right"]
    out = ["### Key dimensions", ""]
    out += _table(
        ["quantity", "value"],
        [
            ["total mass", f"{d['mass_kg']:.2f} kg"],
            ["height (straight legs, soles on the ground)", f"{d['height_m']:.3f} m"],
            ["COM height, nominal posture (keyframe `nominal`)", f"{d['com_height_m']:.3f} m"],
            ["COM height with straight legs", f"{d['com_height_straight_legs_m']:.3f} m"],
            ["degrees of freedom", f"{d['dof']['legs']} legs + {d['dof']['held']} arms + 6 floating base"],
            [
                "sole (length x width x thickness)",
                f"{d['foot_size_m'][0]:.2f} x {d['foot_size_m'][1]:.2f} x {d['sole_thickness_m']:.2f} m",
            ],
            ["nominal sole centres (world)", f"left {_vec(fl)}, right {_vec(fr)} m"],
            ["stance width (between sole centres)", f"{d['stance_width_m']:.3f} m"],
            ["hip width (between hip joints)", f"{d['hip_width_m']:.3f} m"],
            ["hip height, nominal posture", f"{d['hip_height_m']:.3f} m"],
            ["thigh (hip to knee), shank (knee to ankle)", f"{legs['thigh']:.2f} m, {legs['shank']:.2f} m"],
            ["ankle axes above the sole", f"{legs['ankle_height']:.2f} m"],
            [
                f"hip-to-ankle distance for a {reach['step_m']:.2f} m step (pelvis over the support sole)",
                f"{reach['hip_to_ankle_m']:.3f} m = {100 * reach['fraction']:.0f} % of the {reach['leg_m']:.2f} m leg",
            ],
        ],
    )
    out += ["", "### Links", ""]
    rows = [
        [
            f"`{link['name']}`",
            f"`{link['joint']}`",
            f"{link['mass_kg']:.2f}",
            _vec(link["com_m"]),
            _vec(link["inertia_kgm2"], "{:.4g}"),
        ]
        for link in d["links"]
    ]
    rows.append(["**total**", "", f"**{d['mass_kg']:.2f}**", "", ""])
    out += _table(["body", "joint", "mass [kg]", "COM in body frame [m]", "principal inertia [kg m^2]"], rows)
    out += ["", "### Joints and servos", ""]
    rows = []
    for j in d["joints"]:
        lo, hi = j["range_rad"]
        s = j["servo"]
        axis = AXES.get(tuple(round(a, 6) for a in j["axis"]), _vec(j["axis"], "{:g}"))
        servo = "velocity (intvelocity + velocity)" if s["command"] == "velocity" else "position"
        tau = "-" if j["torque_limit_Nm"] is None else f"{j['torque_limit_Nm']:g}"
        rows.append(
            [
                f"`{j['name']}`",
                axis,
                f"{lo:+.2f} .. {hi:+.2f}",
                f"{math.degrees(lo):+.0f} .. {math.degrees(hi):+.0f}",
                tau,
                servo,
                f"{s['kp']:g}",
                f"{s['kv']:g}",
                _num(j["nominal_rad"], "{:+.4f}"),
            ]
        )
    out += _table(
        [
            "joint",
            "axis",
            "range [rad]",
            "range [deg]",
            "torque limit [N m]",
            "servo",
            "kp [N m/rad]",
            "kv [N m s/rad]",
            "nominal [rad]",
        ],
        rows,
    )
    j0 = d["joints"][0]
    out += [
        "",
        f"Every joint has damping {j0['damping']:g} N m s/rad and armature {j0['armature']:g} kg m^2. "
        "The torque limit caps the sum of a joint's actuators (`actuatorfrcrange`).",
    ]
    lc, imu, t, c = d["load_cells"], d["imu"], d["timing"], d["contact"]
    cell_xy = ", ".join(f"{n} {_vec(p[:2], '{:+.2f}')}" for n, p in lc["positions_in_sole_m"].items())
    out += ["", "### Sensors", ""]
    out += _table(
        ["sensor", "what it gives", "noise"],
        [
            ["joint encoders", f"{d['dof']['legs'] + d['dof']['held']} joint angles", "none (exact)"],
            [
                f"load cells, {lc['per_sole']} per sole",
                f"normal force [N], full scale {lc['full_scale_N']:g} N; at {cell_xy} m from the sole centre",
                f"Gaussian, sigma {lc['noise_sigma_N']:g} N ({100 * lc['noise_sigma_N'] / lc['full_scale_N']:g} % "
                "of full scale), clipped to full scale",
            ],
            [
                "IMU gyro",
                f"torso angular velocity, torso frame, at {_vec(imu['position_in_base_m'], '{:.2f}')} m",
                f"white, sigma {imu['gyro_noise_sigma_rad_s']:g} rad/s per axis",
            ],
            [
                "IMU attitude",
                "torso orientation quaternion (w, x, y, z), world frame",
                f"wandering rotation (Gauss-Markov), sigma {imu['attitude_noise_sigma_rad']:g} rad per axis, "
                f"correlation time {imu['attitude_noise_tau_s']:g} s",
            ],
        ],
    )
    out += [
        "",
        "The load cells are a rigid sole plate on four equal cells: they share the sole's normal force and",
        "moments by the plate's statics wherever the contact is, so their centre of pressure is that of the",
        "contact forces (on a block edge too).",
    ]
    out += ["", "### Simulation and contact", ""]
    out += _table(
        ["parameter", "value"],
        [
            ["physics step", f"{1000 * t['physics_dt_s']:g} ms, integrator `{t['integrator']}`"],
            ["control period (velocity command held)", f"{1000 * t['control_dt_s']:g} ms"],
            ["sole `solref` (geom class `sole`)", _vec(c["sole_solref"], "{:g}")],
            ["floor and block `solref`", _vec(c["floor_solref"], "{:g}")],
            ["`solref` in effect, sole on floor (MuJoCo averages the two)", _vec(c["sole_floor_solref"], "{:g}")],
            ["sole `solimp` (dmin, dmax, width)", _vec(c["sole_solimp"], "{:g}")],
            ["friction (sliding, torsional, rolling)", _vec(c["friction"], "{:g}")],
        ],
    )
    me = d["model_error"]
    out += [
        "",
        f"Controller model errors (seed {me['seed']}): every link mass off by up to {100 * me['mass_error']:g} %, "
        f"every link COM by up to {100 * me['com_error']:g} % of the link's size per axis; controller's total mass "
        f"{me['controller_mass_kg']:.3f} kg against {me['true_mass_kg']:.3f} kg.",
    ]
    return "\n".join(out)


def update_readme(text: str, path: pathlib.Path = README) -> None:
    doc = path.read_text()
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    path.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--update", action="store_true", help=f"rewrite the tables in {README.relative_to(ROOT)}")
    args = p.parse_args()
    text = markdown()
    if args.update:
        update_readme(text)
        print(f"updated {README}")
    else:
        print(text)


if __name__ == "__main__":
    main()
