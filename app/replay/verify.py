"""Replaying a recording headless and comparing every tick with its recorded ``/state``
(``biped-teleop replay FILE --verify``), and the summary it prints."""

from __future__ import annotations

import json
import pathlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from app.errors import TrackError
from app.recorder.metadata import versions
from app.recorder.recorder import Recorder
from app.recorder.state import STATE_TOPIC, StateEncoder
from app.replay.behaviour import Behaviour, compare, describe, version_differences
from app.replay.loading import SETTLE_S, load_contents
from app.session.loop import Session, SessionConfig
from app.session.pointers import CHANNEL, RejectCounter
from app.session.pushes import PUSH_TOPIC
from app.tracks.mcap_reader import read_mcap
from controller import ControllerConfig


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


@dataclass
class Verifier:
    """Listener comparing each replayed tick's ``/state`` with the recorded one."""

    recorded: list[tuple[int, bytes]]
    encoder: StateEncoder | None = None
    compared: int = 0
    checkpoints: int = 0
    divergence: dict | None = None
    first_tick: int = 0  # the session tick of the first recorded state
    behaviour: Behaviour = field(default_factory=Behaviour)  # of the replayed ticks the file has

    def __call__(self, session: Session, out) -> None:
        if self.encoder is None:
            self.encoder = StateEncoder(session)
            # a recording of a session taken over from a replay has its state from a later tick on
            self.first_tick = json.loads(self.recorded[0][1])["tick"] if self.recorded else 0
        data = self.encoder.encode(session, out)
        i = self.encoder.tick - 1 - self.first_tick
        if not 0 <= i < len(self.recorded):
            return
        self.behaviour.add_bytes(data)
        if self.divergence is not None:
            return
        ns, rec = self.recorded[i]
        self.compared += 1
        if rec == data:
            self.checkpoints += b"state_sha256" in data
            return
        a, b = _flatten(json.loads(rec)), _flatten(json.loads(data))
        for key in a:
            if key in b and a[key] != b[key]:
                self.divergence = {
                    "tick": i + self.first_tick,
                    "t": round(ns * 1e-9, 4),
                    "quantity": key,
                    "recorded": a[key],
                    "replayed": b[key],
                }
                return
        self.checkpoints += "state_sha256" in a and "state_sha256" in b  # differs only in fields one lacks

    def result(self) -> dict:
        verified = self.divergence is None and self.compared == len(self.recorded) and self.compared > 0
        return {
            "verified": verified,
            "compared_ticks": self.compared,
            "recorded_ticks": len(self.recorded),
            "state_hash_checkpoints": self.checkpoints,
            "first_divergence": self.divergence,
        }


# ---------------------------------------------------------------------------- replay
def replay_file(
    path: str | pathlib.Path,
    settings: list[str] | None = None,
    cfg: SessionConfig | None = None,
    controller: ControllerConfig | None = None,
    verify: bool = False,
    out: str | pathlib.Path | None = None,
    progress: Callable[[float, float], None] | None = None,
    robot: str | None = None,
) -> dict:
    """Re-simulate a recording (or a pointer track) headless; the summary dictionary.

    A recording runs for its recorded length (up to the cut of a truncated one) with its
    recorded configuration; a track for its pointers plus :data:`SETTLE_S`. ``verify``
    compares with the recorded ``/state`` tick by tick; ``out`` records the new run.
    ``robot``: the robot asked for (None: the file's own; another robot's file is refused).
    """
    rejects = RejectCounter()
    contents = read_mcap(path, topics={*CHANNEL.values(), STATE_TOPIC, PUSH_TOPIC})
    cfg_used, source, info = load_contents(contents, settings, cfg, rejects, controller, robot)
    states = contents.messages.get(STATE_TOPIC, [])
    if verify and not states:
        raise TrackError(f"{path}: nothing to verify against: it has no {STATE_TOPIC} channel (a plain pointer track)")
    session = Session(source, cfg_used)
    verifier = Verifier(states) if verify else None
    if verifier is not None:
        session.listeners.append(verifier)
    recorder = None
    if out is not None:
        note = f"replay of {pathlib.Path(path).name}" + (f" with --set {' '.join(settings)}" if settings else "")
        recorder = Recorder(session, out, note=note)
        session.listeners.append(recorder)
    if states:
        # the recorded ticks ran at times t_0 = 0 ... t_n; tick until the last one has run
        duration = states[-1][0] * 1e-9 + 0.5 * cfg_used.controller.dt
        stop_after_fall = None if verify else SETTLE_S
    else:
        duration = source.duration + SETTLE_S
        stop_after_fall = SETTLE_S
    t0 = time.perf_counter()
    try:
        session.run_until(duration, stop_after_fall=stop_after_fall, progress=progress)
    finally:
        if recorder is not None:
            recorder.close()
    wall = time.perf_counter() - t0
    summary: dict = {
        "track": str(path),
        "kind": info["kind"],
        "robot": cfg_used.robot,
        "duration_s": round(session.time, 4),
    }
    summary.update(session.metrics.summary())
    summary["rejected_messages"] = rejects.total
    summary["realtime_factor"] = round(session.time / wall, 2) if wall > 0 else None
    summary["final_state_sha256"] = session.sim.state_sha256()
    summary.update({k: info[k] for k in ("truncated", "cut_at_s", "cut_reason") if k in info})
    if info.get("settings"):
        summary["settings"] = info["settings"]
    if info["notes"]:
        summary["notes"] = info["notes"]
    differences = version_differences(info.get("versions") or {}, versions()) if info["kind"] == "recording" else []
    if differences:
        summary["versions_differ"] = differences
        if verifier is None:
            summary.setdefault("notes", []).append(
                "recorded with other versions (" + "; ".join(differences) + "): not a bit-exact replay"
            )
    if verifier is not None:
        summary.update(verifier.result())
        end = info.get("end") or {}
        recorded_final = end.get("final_state_sha256")
        if recorded_final and verifier.compared == len(states):
            summary["final_state_matches"] = recorded_final == summary["final_state_sha256"]
            summary["verified"] = summary["verified"] and summary["final_state_matches"]
        summary["behaviour"] = compare(Behaviour.of(states), verifier.behaviour)
        if summary["verified"]:
            summary["verdict"] = "bit-exact"
        elif differences and summary["behaviour"]["matches"]:
            summary["verdict"] = "behaviour-matches"
        else:
            summary["verdict"] = "diverged"
    if recorder is not None:
        summary["out"] = str(recorder.path)
        summary["out_error"] = None if recorder.error is None else str(recorder.error)
    return summary


def format_summary(s: dict) -> str:
    fell = f"yes, at {s['fall_time_s']:.2f} s ({s['fall_reason']})" if s["fell"] else "no"
    lines = [f"versions differ   {'; '.join(s['versions_differ'])}"] if s.get("versions_differ") else []
    lines += [
        f"{s.get('kind', 'track'):<16} {s['track']}",
        f"simulated        {s['duration_s']:.2f} s at {s['realtime_factor']}x realtime",
    ]
    if s.get("truncated"):
        lines.append(f"truncated        cut at {s.get('cut_at_s')} s ({s.get('cut_reason')}): replayed what it holds")
    if s.get("settings"):
        lines.append(f"settings         {' '.join(s['settings'])}")
    lines += [
        f"fell             {fell}",
        f"steps            {s['steps']}",
        f"modes            {' '.join(m for _, m in s['modes'])}",
        f"time to lift     {', '.join(f'{x:.3f}' for x in s['time_to_lift_s']) or '-'} s",
        f"landing error    {', '.join(f'{x * 100:.1f}' for x in s['landing_error_m']) or '-'} cm",
        f"min ZMP margin   {s['min_zmp_margin_m']} m",
        f"max ZMP error SS {s['max_zmp_error_single_support_m']} m",
        f"rejected msgs    {s['rejected_messages']}",
        f"final state      {s['final_state_sha256'][:16]}...",
    ]
    if "verified" in s:
        lines.append(f"verified         {_verdict_line(s)}")
    for n in s.get("notes", []):
        lines.append(f"note             {n}")
    if s.get("out"):
        lines.append(f"written          {s['out']}" + (f" ({s['out_error']})" if s.get("out_error") else ""))
    return "\n".join(lines)


def _verdict_line(s: dict) -> str:
    """The ``verified`` line: bit-exact, or not and what the behaviour says."""
    behaviour = describe(s["behaviour"])
    if s["verified"]:
        extra = ", final state identical" if s.get("final_state_matches") else ""
        checkpoints = f"{s['state_hash_checkpoints']} full-state hash checkpoints{extra}"
        return f"yes: {s['compared_ticks']} ticks identical ({checkpoints})"
    if s.get("versions_differ"):
        head = "not bit-exact (" + "; ".join(s["versions_differ"]) + "); "
        return head + behaviour if s["verdict"] == "behaviour-matches" else "NO: " + head + behaviour
    d = s["first_divergence"]
    if d:
        where = f"first divergence at tick {d['tick']} (t = {d['t']} s), {d['quantity']}: "
        return f"NO: {where}recorded {d['recorded']}, replayed {d['replayed']}; {behaviour}"
    return f"NO: compared {s['compared_ticks']} of {s['recorded_ticks']} recorded ticks; {behaviour}"


EXIT_CODES = {"bit-exact": 0, "diverged": 1, "behaviour-matches": 3}  # 2: a bad file or argument
