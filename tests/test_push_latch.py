"""The push latch of ``Deviations.push_velocity_band`` (:class:`controller.com_velocity.PushLatch`):
set by a gap between the COM's velocity and v_Gd above the band, held through smaller ones,
released only once they agree within a fifth of it (no chatter at the band's edge)."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from controller.com_velocity import PushLatch


@given(st.floats(0.05, 1.0), st.lists(st.floats(0.0, 2.0), max_size=60))
def test_the_latch_sets_above_the_band_and_releases_only_well_inside_it(band: float, gaps: list[float]) -> None:
    latch = PushLatch(band)
    for gap in gaps:
        before = latch.on
        on = latch.update(gap)
        if gap > band:
            assert on
        elif gap <= 0.2 * band:
            assert not on
        else:
            assert on == before  # between release and band: it keeps what it was
