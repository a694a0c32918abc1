"""Push the biped, then step as an operator would to the footprint the page shows (issue 18).

    python scripts/catching_step_trials.py forward 400            # standing, 40 N s forward
    python scripts/catching_step_trials.py right,forward 350 --single --carry 0.3
    python scripts/catching_step_trials.py forward 400 --trace    # the mode, COM, ZMP, capture point every 50 ms
    python scripts/catching_step_trials.py forward 360 --single --fixed --set landing_speed=none

A push of FORCE [N] for 0.1 s at 1.5 s (``--single``: the right foot lifted 7 cm at 1.0 s,
pushed at 2.5 s). The operator sees the catching step of the live page's snapshot
(:func:`app.session.capture.measure_capture` through ``LiveLoop``), reacts ``--reaction``
[s] later, carries that foot to the footprint (following it as it moves; ``--fixed``: to the
first one shown) in ``--carry`` [s] and lowers it. Each trial is printed with and without the step.
"""

from __future__ import annotations

import argparse

import numpy as np

from app.live.runner import LiveLoop
from app.replay.settings import apply_settings
from app.session.loop import Session, SessionConfig
from app.session.pushes import Push
from controller import ControllerConfig

DIRECTIONS = {"forward": (1, 0), "back": (-1, 0), "left": (0, 1), "right": (0, -1)}


class Operator:
    """A pointer source the trial moves between ticks, and the push."""

    def __init__(self, push: Push) -> None:
        self.targets = {"l": np.array([0.0, 0.16, 0.0]), "r": np.array([0.0, -0.16, 0.0])}
        self.push: list[Push] = [push]

    def poll(self, t: float) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self.targets.items()}

    def poll_yaw(self, t: float) -> dict[str, float | None]:
        return {}

    def poll_pushes(self, t: float) -> list[Push]:
        due, self.push = [p for p in self.push if p.t <= t + 1e-9], [p for p in self.push if p.t > t + 1e-9]
        return due


def _r(v, n: int = 3) -> list[float]:
    return np.round(np.asarray(v, dtype=float), n).tolist()


def print_trace(s: Session, sn, o, side: str, op: Operator) -> None:
    """One line: the mode, the true COM, ZMP and capture point, the stepping sole (true and
    estimated), its target, v_Sd, a_Gd, the soles' loads, the pointer, v_Gd, the COM rate and
    the push latch, the estimated COM, r_ref and the left sole (estimated and true)."""
    c, ctl = sn.capture, s.controller
    print(
        f"t={s.time:.3f} {o.mode.value:2} com={_r(sn.com[:2])} zmp={_r(sn.zmp)} cp={_r(c.point)} "
        f"margin={c.margin:+.3f} {side}={_r(sn.feet[side])} est={_r(ctl.estimate.sole_xyz[side])} "
        f"ref={_r(o.swing_ref)}{'*' if o.clamped else ''} v_sd={_r(o.v_sd, 2)} a_gd={_r(o.a_gd, 2)} "
        f"N={round(sum(s.reading.cells_left))},{round(sum(s.reading.cells_right))} ptr={_r(op.targets[side])} "
        f"v_gd={_r(ctl.v_gd, 2)} rate={_r(ctl.com_follow.rate.value, 2)} pushed={ctl.com_follow.pushed} "
        f"est_com={_r(o.com)} r_ref={_r(o.zmp_ref)} est_l={_r(ctl.estimate.sole_xyz['l'])} true_l={_r(sn.feet['l'])}"
    )


def trial(force: float, direction: str, seed: int, single: bool, step: bool, reaction: float, carry: float,
          trace: bool = False, follow: bool = True, settings: tuple[str, ...] = ()) -> dict:  # fmt: skip
    cfg = apply_settings(SessionConfig.seeded(ControllerConfig.default(), seed, "flat", "biped"), settings)
    ux, uy = DIRECTIONS[direction]
    t_push = 2.5 if single else 1.5
    goal = np.zeros(3)
    op = Operator(Push((force * ux, force * uy, 0.0), 0.1, t_push))
    s = Session(op, cfg)
    loop = LiveLoop(s)
    last: list = [None]
    s.listeners.append(lambda ss, out: last.__setitem__(0, out))
    seen = plan = landed = None
    while s.time < t_push + 4.5 and not s.metrics.fell:
        if single and plan is None and s.time >= 1.0:
            op.targets["r"] = np.array([0.0, -0.16, 0.07 * min(1.0, (s.time - 1.0) / 0.25)])
        loop._tick(0.0)
        c = loop.snapshot.capture
        if landed is None and plan is not None and last[0].event in ("e_SDL", "e_SDR"):
            landed = (round(s.time, 3), round(c.margin, 3))  # the capture point against both soles
        if step and seen is None and c.step is not None and s.time >= t_push:
            seen = (s.time, c.step)
        if seen is not None and plan is None and s.time >= seen[0] + reaction:
            plan = (s.time, seen[1].side, op.targets[seen[1].side].copy())
        if plan is not None:
            t0, side, a = plan
            if c.step is not None and c.step.side == side and (follow or s.time <= t0):  # the footprint shown
                goal = np.array([*c.step.position, 0.0])
            f = min(1.0, (s.time - t0) / carry)
            p = a + (goal - a) * f
            z = (a[2] if single else 0.05 * min(1.0, 4 * f)) if f < 1.0 else -0.03
            op.targets[side] = np.array([p[0], p[1], z])
        if trace and round(s.time * 1000) % 25 == 0 and s.time > t_push - 0.05:
            print_trace(s, loop.snapshot, last[0], (plan or (0, "r" if ux else ("l" if uy > 0 else "r")))[1], op)
    return {"fell": s.metrics.fell, "t": round(s.time, 2), "steps": s.metrics.steps,
            "footprint_seen_at": None if seen is None else round(seen[0], 3),
            "landed_at": None if landed is None else landed[0],
            "margin_at_landing": None if landed is None else landed[1]}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("directions", help="forward,back,left,right")
    ap.add_argument("forces", help="push forces [N] for 0.1 s, comma-separated")
    ap.add_argument("--single", action="store_true", help="pushed in single support")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--reaction", type=float, default=0.15)
    ap.add_argument("--carry", type=float, default=0.5)
    ap.add_argument("--trace", action="store_true")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="as replay --set")
    ap.add_argument("--fixed", action="store_true", help="step to the first footprint shown, not following it")
    a = ap.parse_args()
    for d in a.directions.split(","):
        for f in (float(x) for x in a.forces.split(",")):
            for step in (False, True):
                r = trial(f, d, a.seed, a.single, step, a.reaction, a.carry, a.trace, not a.fixed, tuple(a.set))
                print(d, f"{f * 0.1:g} N s", "step" if step else "no step", r, flush=True)


if __name__ == "__main__":
    main()
