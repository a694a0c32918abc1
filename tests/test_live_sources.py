"""The live pointer mailbox and sample timing, without a server."""

from __future__ import annotations

import numpy as np

from app.session.pointers import PointerMessage
from app.session.sources import PointerMailbox, PointerSample, SampleSource


def test_a_pointer_far_out_of_the_workspace_is_clamped_onto_it_and_counted():
    mb = PointerMailbox(clock=lambda: 0.0)
    assert mb.offer("r", PointerMessage(np.array([5.0, -0.16, 3.0])), "browser")
    x, _, z = mb.poll(0.0)["r"]
    assert x == mb.workspace.reach and z == mb.workspace.z_max  # on the box around the robot
    assert mb.rejects.by_reason() == {"outside workspace (clamped)": 1}
    assert mb.offer("r", PointerMessage(np.array([0.1, -0.16, 0.05])), "browser")  # inside: unchanged
    np.testing.assert_array_equal(mb.poll(0.0)["r"], [0.1, -0.16, 0.05])
    assert mb.rejects.total == 1


def test_a_recorded_sample_applies_at_the_tick_it_was_recorded_on():
    """Recordings stamp samples in whole nanoseconds, while the simulation clock is a float sum
    of 1 ms steps: over a minute the two drift apart by more than 1e-12 s, and a sample must
    still apply on its own tick, not the next (or a replay diverges)."""
    t, ticks = 0.0, []
    for k in range(60_000):
        t += 0.001
        if k % 5 == 4:
            ticks.append(t)
    late = 0
    for t_tick in ticks[::37]:
        stamp = round(t_tick * 1e9) * 1e-9
        source = SampleSource([PointerSample(stamp, "r", (0.0, -0.16, 0.1))])
        late += "r" not in source.poll(t_tick)
    assert late == 0, f"{late} samples applied a tick late"


def test_the_live_snapshot_of_a_lifted_foot_has_the_ground_under_its_target():
    """The page draws the landing footprint at the ground under the swing target: over the
    ground its sole stood on, that ground (the real simulator and controller, the live loop's
    tick; a rename once made every such tick raise)."""
    from app.live.runner import LiveLoop
    from app.session.loop import Session, SessionConfig
    from app.tracks.generator import lift_and_hold
    from controller import ControllerConfig

    b = lift_and_hold(hold=0.5)
    s = Session(SampleSource(b.samples), SessionConfig.seeded(ControllerConfig.default(), 0))
    loop = LiveLoop(s)
    grounds = []
    while s.time < 2.4:
        loop._tick(0.0)
        if s.controller.mode.single:
            assert s.controller.workspace.ground_target is not None  # known: the sole stood there
            grounds.append(loop.snapshot.swing_ground)
    assert grounds and max(abs(g) for g in grounds) < 0.01, grounds[:3]
