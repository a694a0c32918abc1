"""The paper's configuration (``ControllerConfig.paper()``, every deviation off) on the
scenarios 2 and 3, as the README reports them: it lifts as fast as the paper says, and then
the reasons for the deviations show (the drifting torso of ``torso_weight_single``, the
chattering touchdown of ``touchdown_hysteresis``)."""

from __future__ import annotations

from app.paper.scenarios import run_track
from controller import ControllerConfig


def test_scenario2_paper_configuration_lifts_within_0_55_s_then_falls_on_one_leg() -> None:
    session, _ = run_track("scenario2_lift", ControllerConfig.paper())
    m = session.metrics
    assert len(m.time_to_lift_s) == 1 and 0.3 <= m.time_to_lift_s[0] <= 0.55  # paper: about 0.5 s
    t_sl = next(t for t, mode in m.modes if mode == "SL")
    assert m.fell and m.fall_time_s > t_sl  # it falls in single support, after the lift


def _stays_in_sr(tel) -> list[tuple[float, float]]:
    """Each stay in SR: its duration [s] and how far the swing (left) sole rose meanwhile [m]."""
    stays, start = [], None
    for i, mode in enumerate(tel.mode):
        if mode == "SR" and start is None:
            start = i
        elif mode != "SR" and start is not None:
            z = [tel.soles[k]["l"][2] for k in range(start, i + 1)]
            stays.append((tel.t[i] - tel.t[start], max(z) - z[0]))
            start = None
    return stays


def test_scenario3_paper_configuration_falls_after_a_chattering_touchdown() -> None:
    """The paper's touchdown rule (a force threshold, no hysteresis) reads the load the lifting
    sole still carries at e_TS (100-185 N) as a landing: every stay in SR that ends, ends in
    e_SDR within a few control steps, before the sole has left the floor; and the robot falls
    at each timing. What the rule does, not how often one contact solver lets it fire
    before the fall."""
    spurious = 0
    for timing in ("1.2s", "1.7s", "2.2s"):
        session, tel = run_track(f"scenario3_switch_{timing}", ControllerConfig.paper())
        assert "SR" in tel.mode and session.metrics.fell, timing
        for duration, rise in _stays_in_sr(tel):
            assert duration < 0.1 and rise < 0.005, (timing, duration, rise)  # "landed" without having lifted
            spurious += 1
    assert spurious >= 1
