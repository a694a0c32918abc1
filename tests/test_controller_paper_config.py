"""The paper's configuration (``ControllerConfig.paper()``, every deviation off) on the
scenarios 2 and 3, as the README reports them: it lifts as fast as the paper says, and then
the reasons for the deviations show (the drifting torso of ``torso_weight_single``, the
chattering touchdown of ``touchdown_hysteresis``)."""

from __future__ import annotations

import pytest

from app.paper.scenarios import run_track
from controller import ControllerConfig


def test_scenario2_paper_configuration_lifts_within_0_55_s_then_falls_on_one_leg() -> None:
    session, _ = run_track("scenario2_lift", ControllerConfig.paper())
    m = session.metrics
    assert len(m.time_to_lift_s) == 1 and 0.3 <= m.time_to_lift_s[0] <= 0.55  # paper: about 0.5 s
    t_sl = next(t for t, mode in m.modes if mode == "SL")
    assert m.fell and m.fall_time_s > t_sl  # it falls in single support, after the lift


@pytest.mark.parametrize("timing", ["1.2s", "1.7s", "2.2s"])
def test_scenario3_paper_configuration_falls_after_a_chattering_touchdown(timing: str) -> None:
    session, tel = run_track(f"scenario3_switch_{timing}", ControllerConfig.paper())
    m = session.metrics
    assert "SR" in tel.mode and m.fell
    assert sum(mode == "SR" for _, mode in m.modes) >= 3  # e_SDR fires on one sample, again and again
