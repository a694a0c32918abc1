"""Stairs (``Deviations.ground_map`` and ``com_height_follows_ground``): the ground under a
point as known from the footprints, and the Controller's COM height reference and landing
approach on made-up readings."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_controller_controller import MG_CELL, Harness, _raised_right_foot

from controller import ControllerConfig, Mode
from controller.ground import Footprint, GroundMap, ground_under
from controller.references import clamp_to_workspace

L, W = 0.30, 0.24


def test_ground_is_known_inside_a_footprint_grown_by_the_margin_and_the_newest_wins() -> None:
    prints = [Footprint(np.array([0.0, 0.16, 0.0]), 0.0), Footprint(np.array([0.4, 0.16, 0.08]), 0.0)]
    assert ground_under(np.array([0.0, 0.16]), prints, L, W, 0.02) == 0.0
    assert ground_under(np.array([0.4 + 0.15 + 0.019, 0.16]), prints, L, W, 0.02) == pytest.approx(0.08)  # toe + margin
    assert ground_under(np.array([0.4 + 0.15 + 0.021, 0.16]), prints, L, W, 0.02) is None  # past it: unknown
    assert ground_under(np.array([0.0, 0.16 - 0.12 - 0.021]), prints, L, W, 0.02) is None  # beside the sole: unknown
    newer = [*prints, Footprint(np.array([0.05, 0.16, 0.3]), 0.0)]  # the same place stood on again, higher
    assert ground_under(np.array([0.02, 0.16]), newer, L, W, 0.02) == pytest.approx(0.3)


def test_a_turned_footprint_is_its_turned_rectangle() -> None:
    prints = [Footprint(np.array([0.0, 0.0, 0.1]), math.pi / 2)]  # length along y now
    assert ground_under(np.array([0.0, 0.14]), prints, L, W, 0.0) == pytest.approx(0.1)  # 0.14 < L/2 along it
    assert ground_under(np.array([0.11, 0.0]), prints, L, W, 0.0) == pytest.approx(0.1)
    assert ground_under(np.array([0.13, 0.0]), prints, L, W, 0.0) is None  # 0.13 > W/2 across it


def test_the_ground_map_keeps_a_footprint_per_touchdown_and_lets_a_grounded_sole_settle() -> None:
    g = GroundMap()
    yaw = {"l": 0.0, "r": 0.0}
    g.update({"l": np.array([0.0, 0.16, 0.0]), "r": np.array([0.0, -0.16, 0.0])}, yaw, None, grounded=True)
    assert [f.centre[1] for f in g.footprints] == [0.16, -0.16]  # both soles at the first update
    g.update({"l": np.array([0.0, 0.16, 0.0]), "r": np.array([0.01, -0.16, 0.0])}, yaw, None, grounded=True)
    assert g.footprints[1].centre[0] == 0.01  # in D a grounded sole's print follows its estimate
    g.update({"l": np.array([0.0, 0.16, 0.0]), "r": np.array([0.3, -0.16, 0.08])}, yaw, None, grounded=False)
    assert len(g.footprints) == 2 and g.footprints[1].centre[0] == 0.01  # a lifted sole leaves its print
    g.update({"l": np.array([0.0, 0.16, 0.0]), "r": np.array([0.35, -0.16, 0.08])}, {"l": 0.0, "r": 0.4}, "r", False)
    assert len(g.footprints) == 3 and g.footprints[2].yaw == 0.4  # a touchdown: a new print, with its heading
    assert g.ground_under(np.array([0.35, -0.16]), L, W, 0.0) == pytest.approx(0.08)
    assert g.ground_under(np.array([0.0, -0.16]), L, W, 0.0) == 0.0  # the old print is still known ground
    for i in range(2 * GroundMap.MAX_FOOTPRINTS):
        g.update({"l": np.array([0.0, 0.16, 0.0]), "r": np.array([float(i), -0.16, 0.0])}, yaw, "r", False)
    assert len(g.footprints) == GroundMap.MAX_FOOTPRINTS  # the oldest are dropped
    g.update({"l": np.array([0.02, 0.16, 0.0]), "r": np.array([500.0, -0.16, 0.0])}, yaw, None, grounded=True)
    assert g.footprints[-1].centre[0] == 500.0  # the right sole's current print, after the drops
    assert g.ground_under(np.array([0.02, 0.16]), L, W, 0.0) == 0.0  # and the left one's, still known


def test_the_workspace_height_bound_never_pushes_a_sole_into_the_tread_it_lifts_off() -> None:
    """Stepping down: the trailing sole 0.35 m behind and 0.08 m above the support sole."""
    target = np.array([-0.35, 0.16, 0.31])
    low, acted = clamp_to_workspace(target, np.zeros(3), 0.0, 0.25, 0.7, 0.05)
    assert acted and low[2] == pytest.approx(0.05)  # below the tread at 0.08 it stands on
    kept, _ = clamp_to_workspace(target, np.zeros(3), 0.0, 0.25, 0.7, 0.05, lowest_top=0.08 + 0.05)
    assert kept[2] == pytest.approx(0.13)


def _standing_on(h: Harness, dz: float) -> None:
    """Move the estimator's anchor (the left sole, the support) to z = ``dz``: both soles'
    estimates rise by ``dz``, as after a step onto a tread that high."""
    h.ctl.est.anchor = np.array([0.0, 0.16, dz])


def test_the_com_height_reference_follows_the_support_sole_and_holds_through_double_support() -> None:
    h = Harness(ControllerConfig.default())
    out = h.step()
    assert out.mode is Mode.D
    h_g = 0.765
    ref0 = h.ctl._refs(h.ctl.estimate).p_gz_ref
    assert ref0 == pytest.approx(h_g, abs=1e-6)  # the first level: the mean of the soles (0)
    h.to_single_support_left()
    _standing_on(h, 0.08)  # the support sole is now 8 cm up (the robot stepped onto a tread)
    refs = []
    for _ in range(100):  # 0.5 s in SL
        out = h.step(2 * MG_CELL, 0.0)
        refs.append(h.ctl.support_level.level)
    rate = 0.2 * 0.005
    assert refs[0] == pytest.approx(rate, abs=1e-9)  # toward it at ground_level_rate
    assert refs[-1] == pytest.approx(0.08, abs=1e-9)
    paper = Harness(ControllerConfig.paper())
    paper.to_single_support_left()
    paper.ctl.est.anchor = np.array([0.0, 0.16, 0.08])
    paper.step(2 * MG_CELL, 0.0)
    assert paper.ctl._refs(paper.ctl.estimate).p_gz_ref == pytest.approx(h_g)  # (15b) as printed


def test_over_unknown_ground_the_swing_sole_descends_at_unknown_ground_speed() -> None:
    dev = ControllerConfig.default().dev
    h = Harness(ControllerConfig.default())
    h.to_single_support_left()
    h.q = _raised_right_foot()  # risen clear (lowered before that, the step would be a late one)
    h.ctl.set_pointer("r", np.array([0.25, -0.16, -0.3]))  # far below, where no sole has stood
    out = h.step(2 * MG_CELL, 0.0)
    assert h.ctl.workspace.ground_target is None
    for _ in range(40):
        out = h.step(2 * MG_CELL, 0.0)
    assert out.v_sd[2] == pytest.approx(-dev.unknown_ground_speed)
    h.ctl.set_pointer("r", np.array([0.0, -0.16, -0.3]))  # back over its own footprint: known ground
    out = h.step(2 * MG_CELL, 0.0)
    assert h.ctl.workspace.ground_target == pytest.approx(h.ctl.footprints[1].centre[2])  # the right sole's first print
    height = out.swing[2] - h.ctl.workspace.ground_target
    assert out.v_sd[2] >= -(dev.landing_speed + dev.landing_approach_gain * max(height, 0.0)) - 1e-9


def test_in_single_support_the_level_is_not_below_the_one_the_swing_sole_lifted_off_from() -> None:
    """Stepping down: the swing sole left a tread 0.08 m above the support sole, so the COM
    stays at that tread's level until it has come down (in D it then follows the soles)."""
    h = Harness(ControllerConfig.default())
    h.to_single_support_left()
    h.ctl.swing.z_liftoff = 0.08  # as if the right sole had lifted off a tread 8 cm up
    for _ in range(100):
        h.step(2 * MG_CELL, 0.0)
    assert h.ctl.support_level.level == pytest.approx(0.08, abs=1e-9)
