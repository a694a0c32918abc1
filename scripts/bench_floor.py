"""The floor under the control step (issue 20): what the calls no controller on Pinocchio can
avoid cost, measured in a real replay, side by side with the whole step and the physics step.

    python scripts/bench_floor.py [--robot biped] [--seconds 6]

Before each control step of ``bench``'s track, right after the tick's physics (the caches
as a replay leaves them), it times the step's unavoidable calls alone: the sensors' arrays
into q, Pinocchio's centroidal map, frame placements, COM and the three frame Jacobians, and
the 6 x 6 solve of the constraint (12)-(13). Then it times the real step (on warmer caches,
so the difference is, if anything, too small). The physics step is timed on the same
commands in the same process. Figures are medians [us] and in physics steps.
"""

from __future__ import annotations

import argparse
import statistics
import time

import pinocchio as pin

from app.bench import BENCH_TRACK, _physics_pass
from app.paths import shipped_tracks
from app.replay.replay import session_from_track
from controller.jacobians import LWA, POSITION
from controller.linalg import solve


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="biped")
    ap.add_argument("--seconds", type=float, default=6.0)
    a = ap.parse_args()
    s = session_from_track(shipped_tracks(a.robot) / BENCH_TRACK)
    ctl = s.controller
    robot = ctl.robot
    m, d, frame = robot.model, robot.data, robot.frame
    legs = slice(int(robot.leg_v[0]), int(robot.leg_v[-1]) + 1)
    real = ctl.step
    floor_us: list[float] = []
    step_us: list[float] = []
    commands = []

    def step(reading):
        t0 = time.perf_counter()
        q = robot.q_from_sensors(reading.q, reading.imu_quat)
        pin.computeCentroidalMap(m, d, q)
        pin.updateFramePlacements(m, d)
        pin.centerOfMass(m, d, POSITION, False)
        pin.getFrameJacobian(m, d, frame["r_sole"], LWA)
        pin.getFrameJacobian(m, d, frame["torso"], LWA)
        jc = pin.getFrameJacobian(m, d, frame["l_sole"], LWA)
        solve(jc[:, :6], jc[:, legs])
        t1 = time.perf_counter()
        out = real(reading)
        step_us.append((time.perf_counter() - t1) * 1e6)
        floor_us.append((t1 - t0) * 1e6)
        commands.append(out.u)
        return out

    ctl.step = step
    s.run_until(a.seconds, stop_after_fall=0.0)
    _, ticks, _ = _physics_pass(s, commands)
    physics = statistics.median(ticks) / s.sim.cfg.substeps * 1e6
    floor, whole = statistics.median(floor_us), statistics.median(step_us)
    print(f"robot {a.robot}, track {BENCH_TRACK}, {len(step_us)} control steps")
    print(f"physics step            {physics:6.1f} us")
    print(f"unavoidable calls alone {floor:6.1f} us = {floor / physics:5.2f} physics steps")
    print(f"the whole control step  {whole:6.1f} us = {whole / physics:5.2f} physics steps")
    print(f"everything else         {whole - floor:6.1f} us = {(whole - floor) / physics:5.2f} physics steps")


if __name__ == "__main__":
    main()
