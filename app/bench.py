"""``biped-teleop bench``: where the time goes. A benchmark that prints figures, not a test.

Machines differ, so what it reports are ratios measured side by side in one run, on one
track (``lift_hold_right``: double support, a transfer and a long single support), in
``rounds`` alternated rounds of four passes each:

- *timed*: the headless replay with the control step (``Controller.step``), the simulation
  step and the whole tick timed call by call; it also records the commands ``u``;
- *replay*: the same replay untouched (``Session.run_until``, as ``replay`` runs it);
- *physics only*: the recorded commands played into a fresh simulation with nothing but
  ``mj_step`` (five per tick): the same trajectory (its final state hash is checked against
  the replay's), so its speed is the bound that physics alone allows;
- *parts*: the replay with the parts of a step timed (every part wrapped, so the sum is a
  little above an untouched step): where a control step and a tick spend their time.

The control step is quoted in physics steps (its median over the median ``mj_step`` of the
same robot) and the replay as a fraction of the physics-only bound (medians of the rounds).
A robot that falls on the track is timed up to its fall. ``--robot biped,g1`` (or ``all``)
runs the rounds of several robots in turn and quotes each robot's control step over the
first's, so that those ratios too are measured side by side.
"""

from __future__ import annotations

import pathlib
import platform
import time
from collections.abc import Callable
from contextlib import contextmanager
from typing import Any

import mujoco
import numpy as np

import controller.controller as controller_module
from app.errors import AppError
from app.paths import shipped_tracks
from app.replay.replay import session_from_track
from app.session.loop import Session
from app.sim.simulation import Simulation

CONTROL_PARTS = {  # label: what it times
    "model": "Pinocchio: kinematics, frame Jacobians, centroidal map, constrained task rows (Kinematics)",
    "pdik": "prioritized IK and its Chan-Dubey weights (pdik_weighted, ChanDubey.inv_sqrt_weights)",
    "references_and_modes": "references, reach and workspace rules, ground map, mode machine (_refs, next_mode)",
    "estimator": "state estimation from the sensors, without its Pinocchio calls (Estimator.update)",
    "rest": "the rest of Controller.step: P controllers, COM shifter, body rotator, weights, output",
}
TICK_PARTS = {
    "physics": "mj_step, five per tick",
    "sole_wrench": "the soles' contact wrenches after each physics step (the load cells' input)",
    "sensors": "load cells, IMU, encoders (Simulation.sensors)",
    "controller": "Controller.step",
    "metrics": "support polygon, measured ZMP, falls, landings (Session._support, Session._measure)",
    "rest": "pointer samples and the rest of Session.tick",
}


BENCH_TRACK = "lift_hold_right.mcap"  # each robot's own (app.paths.shipped_tracks)


def _stats(us: list[float]) -> dict[str, float]:
    a = np.array(us)
    return {"median": round(float(np.median(a)), 1), "p99": round(float(np.percentile(a, 99)), 1)}


_MISSING = object()


@contextmanager
def _timing(patches: list[tuple[Any, str, Callable]], spent: dict[str, list[float]], keys: list[str]):
    """Replace ``getattr(obj, name)`` by a wrapper that appends each call's duration [s] to
    ``spent[key]``; restored on exit."""
    saved = []
    for (obj, name, fn), key in zip(patches, keys, strict=True):
        bucket = spent.setdefault(key, [])

        def timed(*args, _fn=fn, _bucket=bucket, **kwargs):
            t0 = time.perf_counter()
            out = _fn(*args, **kwargs)
            _bucket.append(time.perf_counter() - t0)
            return out

        saved.append((obj, name, vars(obj).get(name, _MISSING)))
        setattr(obj, name, timed)
    try:
        yield
    finally:
        for obj, name, old in reversed(saved):
            if old is _MISSING:
                delattr(obj, name)
            else:
                setattr(obj, name, old)


def _timed_pass(track, seconds: float) -> tuple[dict[str, list[float]], list[np.ndarray], str, float | None]:
    """Control step, simulation step and tick, call by call; the commands; the final hash;
    the fall time [s] (None: no fall)."""
    s = session_from_track(track)
    spent: dict[str, list[float]] = {}
    commands: list[np.ndarray] = []
    s.listeners.append(lambda _s, out: commands.append(out.u))
    patches = [(s, "tick", s.tick), (s.controller, "step", s.controller.step), (s.sim, "step", s.sim.step)]
    with _timing(patches, spent, ["tick", "control", "sim_step"]):
        s.run_until(seconds, stop_after_fall=0.0)
    return spent, commands, s.sim.state_sha256(), s.metrics.fall_time_s


def _replay_pass(track, seconds: float) -> float:
    """Wall time [s] of the untouched headless replay."""
    s = session_from_track(track)
    t0 = time.perf_counter()
    s.run_until(seconds, stop_after_fall=0.0)
    return time.perf_counter() - t0


def _physics_pass(session: Session, commands: list[np.ndarray]) -> tuple[float, list[float], str]:
    """Wall time [s] of ``commands`` played with ``mj_step`` alone, per-tick times, final hash."""
    sim = Simulation(session.sim.cfg, session.sim.robot)
    m, d, n = sim.model, sim.data, sim.cfg.substeps
    pos, vel, step = sim.pos_act, sim.vel_act, mujoco.mj_step
    ticks = []
    t0 = time.perf_counter()
    for u in commands:
        t1 = time.perf_counter()
        d.ctrl[pos] = u
        d.ctrl[vel] = u
        for _ in range(n):
            step(m, d)
        ticks.append(time.perf_counter() - t1)
    return time.perf_counter() - t0, ticks, sim.state_sha256()


TRIM = 0.02  # the slowest 2 % of each part's calls (another process had the core) are left out of its mean


def _per_tick(calls: list[float], ticks: int) -> float:
    """Time [s] a part takes per tick: the mean of its calls but the slowest ``TRIM``, times
    its calls per tick (a part need not run every tick)."""
    if not calls:
        return 0.0
    kept = sorted(calls)[: max(1, round(len(calls) * (1.0 - TRIM)))]
    return sum(kept) / len(kept) * len(calls) / ticks


def _chan_dubey_hook(ctl) -> tuple[Any, str]:
    """What computes the step's Chan-Dubey weights in this revision: W_B^-1/2 in one loop
    (``ChanDubey.inv_sqrt_weights``), W_B (``ChanDubey.weights``), or the function."""
    cd = getattr(ctl, "_chan_dubey", None)
    if cd is None:
        return controller_module, "chan_dubey_weights"
    return cd, "inv_sqrt_weights" if hasattr(cd, "inv_sqrt_weights") else "weights"


def _parts_pass(track, seconds: float) -> tuple[dict[str, float], dict[str, float]]:
    """Time per tick [us] of the parts of a control step and of a tick (:func:`_per_tick`)."""
    s = session_from_track(track)
    ctl, sim = s.controller, s.sim
    spent: dict[str, list[float]] = {}
    hooks = {  # name: (object, attribute); a revision without one of them times it as zero
        "tick": (s, "tick"),
        "control": (ctl, "step"),
        "estimator": (ctl.est, "update"),
        "kinematics": (ctl.kin, "update"),
        "task_rows": (ctl.kin, "task_rows"),
        "refs": (ctl, "_refs"),
        "modes": (controller_module, "next_mode"),
        "chan_dubey": _chan_dubey_hook(ctl),
        "pdik": (controller_module, "pdik_weighted"),
        "sim_step": (sim, "step"),
        "sole_wrench": (sim, "_wrench_floats"),
        "sensors": (sim, "sensors"),
        "support": (s, "_support"),
        "measure": (s, "_measure"),
    }
    patches = {k: (obj, name, getattr(obj, name)) for k, (obj, name) in hooks.items() if hasattr(obj, name)}
    with _timing(list(patches.values()), spent, list(patches)):
        s.run_until(seconds, stop_after_fall=0.0)
    n = len(spent["tick"])
    mean = {k: _per_tick(spent.get(k, []), n) * 1e6 for k in hooks}
    control = {
        "model": mean["kinematics"] + mean["task_rows"],
        "pdik": mean["pdik"] + mean["chan_dubey"],
        "references_and_modes": mean["refs"] + mean["modes"],
        "estimator": mean["estimator"] - mean["kinematics"],
    }
    control["rest"] = mean["control"] - sum(control.values())
    wrench = mean["sole_wrench"]
    tick = {
        "physics": mean["sim_step"] - wrench,
        "sole_wrench": wrench,
        "sensors": mean["sensors"],
        "controller": mean["control"],
        "metrics": mean["support"] + mean["measure"],
    }
    tick["rest"] = mean["tick"] - sum(tick.values())
    return {k: round(v, 1) for k, v in control.items()}, {k: round(v, 1) for k, v in tick.items()}


class _Runs:
    """What the rounds of one robot (or track) measured, pooled."""

    def __init__(self, track, robot: str) -> None:
        self.track, self.robot = track, robot
        self.control: list[float] = []
        self.sim_step: list[float] = []
        self.physics: list[float] = []
        self.replay_wall: list[float] = []
        self.physics_wall: list[float] = []
        self.split: list[tuple[dict, dict]] = []
        self.ticks, self.dt, self.nv, self.fall = 0, 0.0, 0, None

    def round(self, seconds: float, parts: bool) -> None:
        """One round of the four passes (see the module's docstring)."""
        spent, commands, final_hash, self.fall = _timed_pass(self.track, seconds)
        self.control += spent["control"]
        self.replay_wall.append(_replay_pass(self.track, seconds))
        session = session_from_track(self.track)
        n = session.sim.cfg.substeps
        self.sim_step += [t / n for t in spent["sim_step"]]
        wall, ticks, physics_hash = _physics_pass(session, commands)
        if physics_hash != final_hash:
            raise RuntimeError("the physics-only pass did not reproduce the replay's trajectory: bench is broken")
        self.physics_wall.append(wall)
        self.physics += [t / n for t in ticks]
        self.ticks, self.dt, self.nv = len(commands), session.sim.dt, session.robot.model.nv
        if parts:
            self.split.append(_parts_pass(self.track, seconds))

    def result(self, rounds: int) -> dict:
        simulated = self.ticks * self.dt
        control_us, physics_us, sim_us = (
            _stats([t * 1e6 for t in x]) for x in (self.control, self.physics, self.sim_step)
        )
        replay_rt = simulated / float(np.median(self.replay_wall))
        physics_rt = simulated / float(np.median(self.physics_wall))
        return {
            "control_step_us": control_us,
            "physics_step_us": physics_us,
            "sim_step_us": sim_us,
            "headless_realtime_factor": round(replay_rt, 2),
            "physics_only_realtime_factor": round(physics_rt, 2),
            "ratios": {
                "control_step_in_physics_steps": round(control_us["median"] / physics_us["median"], 2),
                "replay_fraction_of_physics_bound": round(replay_rt / physics_rt, 3),
                "control_step_in_sim_steps": round(control_us["median"] / sim_us["median"], 2),
            },
            "control_step_parts_us": _median_parts([p[0] for p in self.split]),
            "tick_parts_us": _median_parts([p[1] for p in self.split]),
            "simulated_s": round(simulated, 3),
            "fall_time_s": self.fall,
            "rounds": rounds,
            "robot": self.robot,
            "velocity_dof": self.nv,
            "track": pathlib.Path(self.track).stem,
            "machine": f"{platform.machine()} {platform.processor() or ''}".strip()
            + f", python {platform.python_version()}, mujoco {mujoco.__version__}",
        }


def run_bench(
    seconds: float = 6.0, track: str | None = None, robot: str = "biped", rounds: int = 3, parts: bool = True
) -> dict:
    """Time the control step and its parts, the physics step, the headless replay and the
    physics-only bound of ``robot``'s ``lift_hold_right`` (or ``track``), alternated
    ``rounds`` times (see the module's docstring); ``parts`` False leaves out the parts pass.
    A run that falls is timed up to the fall (after it the controller commands nothing)."""
    runs = _Runs(track or shipped_tracks(robot) / BENCH_TRACK, robot)
    for _ in range(rounds):
        runs.round(seconds, parts)
    return runs.result(rounds)


def bench_robots(names: str) -> list[str]:
    """``--robot``'s robots: one name, names separated by commas, or ``all``."""
    from app.robots import available_robots

    known = list(available_robots())
    robots = known if names == "all" else [n.strip() for n in names.split(",") if n.strip()]
    unknown = [n for n in robots if n not in known]
    if unknown or not robots:
        raise AppError(f"bench --robot {names!r}: unknown robot {unknown}; choose from {known}, or all")
    return robots


def run_bench_robots(robots: list[str], seconds: float = 6.0, rounds: int = 3, parts: bool = True) -> dict:
    """:func:`run_bench` of several robots side by side: each round runs every robot's passes
    in turn, so that their ratios see the same machine; ``control_step_vs_first`` is each
    robot's median control step over the first robot's."""
    runs = [_Runs(shipped_tracks(r) / BENCH_TRACK, r) for r in robots]
    for _ in range(rounds):
        for r in runs:
            r.round(seconds, parts)
    results = [r.result(rounds) for r in runs]
    first = results[0]["control_step_us"]["median"]
    return {
        "robots": results,
        "control_step_vs_first": {r["robot"]: round(r["control_step_us"]["median"] / first, 2) for r in results},
    }


def _median_parts(rounds: list[dict[str, float]]) -> dict[str, float]:
    return {k: round(float(np.median([r[k] for r in rounds])), 1) for k in rounds[0]} if rounds else {}


def format_bench(r: dict) -> str:
    c, p, s, q = r["control_step_us"], r["physics_step_us"], r["sim_step_us"], r["ratios"]
    fall = f", fell at {r['fall_time_s']:g} s: timed up to the fall" if r.get("fall_time_s") is not None else ""
    lines = [
        f"robot         {r['robot']} ({r['velocity_dof']} velocity DOF), track {r['track']}{fall}",
        f"control step  median {c['median']} us, p99 {c['p99']} us (sensing to u_d) "
        f"= {q['control_step_in_physics_steps']} physics steps",
        f"physics step  median {p['median']} us, p99 {p['p99']} us (1 ms of MuJoCo: mj_step)",
        f"  with the sole wrench  median {s['median']} us (Simulation.step per physics step; "
        f"control step = {q['control_step_in_sim_steps']} of these)",
        f"replay        {r['headless_realtime_factor']}x realtime, {100 * q['replay_fraction_of_physics_bound']:.0f} % "
        f"of the physics-only {r['physics_only_realtime_factor']}x ({r['simulated_s']:g} s simulated, "
        f"medians of {r['rounds']} alternated rounds)",
    ]
    if r["control_step_parts_us"]:
        lines += [
            f"control step, mean per step [us] (each part timed, its slowest {TRIM:.0%} of calls left out):",
            *(f"  {k:22s} {v:7.1f}  {CONTROL_PARTS[k]}" for k, v in r["control_step_parts_us"].items()),
            "tick (5 ms simulated), mean [us] (each part timed, as above):",
            *(f"  {k:22s} {v:7.1f}  {TICK_PARTS[k]}" for k, v in r["tick_parts_us"].items()),
        ]
    lines.append(f"machine       {r['machine']}")
    return "\n".join(lines)


def format_bench_robots(r: dict) -> str:
    """:func:`format_bench` of each robot, then the ratios side by side."""
    runs = r["robots"]
    first = runs[0]["robot"]
    lines = [format_bench(x) + "\n" for x in runs]
    lines.append(f"side by side ({runs[0]['rounds']} alternated rounds):")
    lines.append(f"  {'robot':8s} {'DOF':>4s} {'control/physics':>16s} {'replay/bound':>13s} {'control/' + first:>16s}")
    for x in runs:
        q = x["ratios"]
        lines.append(
            f"  {x['robot']:8s} {x['velocity_dof']:4d} {q['control_step_in_physics_steps']:16.2f} "
            f"{q['replay_fraction_of_physics_bound']:13.1%} {r['control_step_vs_first'][x['robot']]:16.2f}"
        )
    return "\n".join(lines)
