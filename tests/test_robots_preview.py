"""Preview control (N = 240, scenario 2's comparison) lifts a foot on the G1 and the Talos.

It fell on both before: the follow of the estimated COM's velocity
(``Deviations.com_velocity_follow_tau``, sized on for the robots with less ZMP room than the
paper's) moved v_Gd off the plan preview control integrates from its own cart-table state, and
nothing brought the COM back. Closed loop on the robots' shipped ``scenario2_lift`` track
(about 2 s each).
"""

from __future__ import annotations

import numpy as np
import pytest

from app.paths import shipped_tracks
from app.replay.replay import session_from_track
from app.session.loop import SessionConfig
from controller import ControllerConfig

N = 240


@pytest.mark.parametrize(("robot", "seed"), [("talos", 0), ("talos", 3), ("g1", 1), ("g1", 4)])
def test_preview_control_lifts_after_its_fifo_delay_and_holds(robot: str, seed: int) -> None:
    cfg = ControllerConfig.default().with_(com_generator="preview", preview_n=N)
    session = session_from_track(
        shipped_tracks(robot) / "scenario2_lift.mcap", SessionConfig.seeded(cfg, seed, None, robot)
    )
    c = session.controller
    gap: list[float] = []  # the commanded v_Gd against the preview's own cart-table velocity [m/s]
    session.listeners.append(lambda s, out: gap.append(float(np.max(np.abs(c.v_gd - c.preview.x[:, 1])))))
    session.run_until(session.source.duration + 0.3)
    lifts = session.metrics.time_to_lift_s
    delay = N * cfg.dt  # a change of the reference reaches the FIFO's head N T later
    assert not session.metrics.fell
    assert len(lifts) == 1 and delay < lifts[0] < delay + 0.2, lifts
    assert c.mode.single  # still standing on one foot when the track ends
    assert max(gap) < 0.01  # v_Gd is the preview's plan (followed, it ran 0.05-0.3 m/s off it)
