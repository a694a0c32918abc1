"""What a replay can promise: the versions a recording was made with against the running ones,
and, where they differ, its behaviour instead of its bits.

The same recording replays bit for bit on the same machine with the same versions. Another
MuJoCo (its contact solver), NumPy, Pinocchio, Python or platform moves the trajectory by
round-off that grows, so ``replay --verify`` then compares what an operator would call the
same run: the same modes in the same order, the same steps, each landing within
:data:`LANDING_TOL_M` and each landed sole's heading within :data:`HEADING_TOL_RAD` of the
recorded one, and a fall only where one was recorded.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

# The versions that change a replay's bits (python, numpy, mujoco, pin, the platform) and the
# project's own commit (its controller); mcap and the package version do not.
COMPARED_VERSIONS = ("python", "numpy", "mujoco", "pin", "platform", "git_commit")
LANDING_TOL_M = 0.01
HEADING_TOL_RAD = 0.02


def version_differences(recorded: dict[str, str], here: dict[str, str]) -> list[str]:
    """One phrase per compared version that differs ("mujoco 4.0.0 recorded, 4.1.0 here");
    a version that either side does not know (an empty git commit outside a checkout) is
    not compared."""
    out = []
    for key in COMPARED_VERSIONS:
        a, b = recorded.get(key) or "", here.get(key) or ""
        if a and b and a != b:
            name = "commit" if key == "git_commit" else key
            a, b = (a[:12], b[:12]) if key == "git_commit" else (a, b)
            out.append(f"{name} {a} recorded, {b} here")
    return out


@dataclass
class Landing:
    """A touchdown (e_SDL/e_SDR): the landed sole's centre (x, y) [m] and heading [rad], if
    the file has headings (format 2)."""

    side: str
    x: float
    y: float
    yaw: float | None


@dataclass
class Behaviour:
    """What a run did, from its ``/state`` messages: modes in order (repeats merged),
    landings, and the first fall."""

    modes: list[str] = field(default_factory=list)
    landings: list[Landing] = field(default_factory=list)
    fell_at: float | None = None

    def add(self, state: dict) -> None:
        mode = state["mode"]
        if not self.modes or self.modes[-1] != mode:
            self.modes.append(mode)
        if state.get("event") in ("e_SDL", "e_SDR"):
            side = state["event"][-1].lower()
            foot = state[f"foot_{side}"]
            yaw = state.get("sole_yaw", {}).get(side)
            self.landings.append(Landing(side, foot["x"], foot["y"], yaw))
        if state["fell"] and self.fell_at is None:
            self.fell_at = state["t"]

    def add_bytes(self, data: bytes) -> None:
        self.add(json.loads(data))

    @classmethod
    def of(cls, states: list[tuple[int, bytes]]) -> Behaviour:
        b = cls()
        for _, data in states:
            b.add_bytes(data)
        return b


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def compare(recorded: Behaviour, replayed: Behaviour) -> dict:
    """Whether ``replayed`` behaves as ``recorded``, with the measured differences and, when
    it does not, each reason."""
    reasons = []
    if recorded.modes != replayed.modes:
        reasons.append(f"modes differ: recorded {' '.join(recorded.modes)}; replayed {' '.join(replayed.modes)}")
    if len(recorded.landings) != len(replayed.landings):
        reasons.append(f"{len(replayed.landings)} steps replayed, {len(recorded.landings)} recorded")
    dist, heading = [], []
    for i, (a, b) in enumerate(zip(recorded.landings, replayed.landings, strict=False)):
        if a.side != b.side:
            reasons.append(f"step {i + 1} lands the {b.side} foot, the recording the {a.side}")
            continue
        dist.append(math.hypot(a.x - b.x, a.y - b.y))
        if a.yaw is not None and b.yaw is not None:
            heading.append(abs(_wrap(a.yaw - b.yaw)))
    worst_d, worst_h = max(dist, default=0.0), max(heading, default=0.0)
    if worst_d > LANDING_TOL_M:
        reasons.append(f"a landing {100 * worst_d:.1f} cm from the recorded one (tolerance {100 * LANDING_TOL_M:g} cm)")
    if worst_h > HEADING_TOL_RAD:
        reasons.append(f"a landed heading {worst_h:.3f} rad from the recorded one (tolerance {HEADING_TOL_RAD} rad)")
    if (recorded.fell_at is None) != (replayed.fell_at is None):
        rec = "no fall" if recorded.fell_at is None else f"a fall at {recorded.fell_at:.2f} s"
        rep = "no fall" if replayed.fell_at is None else f"a fall at {replayed.fell_at:.2f} s"
        reasons.append(f"{rep} replayed, {rec} recorded")
    return {
        "matches": not reasons,
        "steps": len(replayed.landings),
        "recorded_steps": len(recorded.landings),
        "max_landing_difference_m": round(worst_d, 6),
        "max_heading_difference_rad": round(worst_h, 6) if heading else None,
        "fell": replayed.fell_at is not None,
        "reasons": reasons,
    }


def describe(result: dict) -> str:
    """``behaviour matches: 6 steps, landings within 0.4 cm`` or why it does not."""
    if not result["matches"]:
        return "behaviour differs: " + "; ".join(result["reasons"])
    text = f"behaviour matches: {result['steps']} steps"
    if result["steps"]:
        text += f", landings within {100 * result['max_landing_difference_m']:.1f} cm"
        if result["max_heading_difference_rad"] is not None:
            text += f", headings within {result['max_heading_difference_rad']:.3f} rad"
    return text + (", the same fall" if result["fell"] else ", no fall")
