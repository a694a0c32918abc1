"""Time series of a run for plots: what the controller saw and commanded, step by step."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.session.loop import Session
from controller.output import ControlOutput


@dataclass
class Telemetry:
    """Listener that records one row per control step (attach with ``attach``)."""

    t: list[float] = field(default_factory=list)
    mode: list[str] = field(default_factory=list)
    zmp: list[np.ndarray] = field(default_factory=list)
    zmp_ref: list[np.ndarray] = field(default_factory=list)
    ct_zmp: list[np.ndarray] = field(default_factory=list)
    com: list[np.ndarray] = field(default_factory=list)
    swing_ref: list[np.ndarray] = field(default_factory=list)
    soles: list[dict[str, np.ndarray]] = field(default_factory=list)
    events: list[tuple[float, str]] = field(default_factory=list)

    def attach(self, session: Session) -> Telemetry:
        session.listeners.append(self)
        return self

    def __call__(self, session: Session, out: ControlOutput) -> None:
        self.t.append(out.t)
        self.mode.append(out.mode.value)
        self.zmp.append(out.zmp.copy())
        self.zmp_ref.append(out.zmp_ref.copy())
        self.ct_zmp.append(out.ct_zmp.copy())
        self.com.append(out.com.copy())
        self.swing_ref.append(out.swing_ref.copy())
        self.soles.append({s: session.sim.sole_position(s) for s in ("l", "r")})
        if out.event:
            self.events.append((out.t, out.event))

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.array(getattr(self, k)) for k in ("t", "zmp", "zmp_ref", "ct_zmp", "com", "swing_ref")}

    def event_times(self, name: str) -> list[float]:
        return [t for t, e in self.events if e == name]
