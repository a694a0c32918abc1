"""`serve --robot NAME`: the page drives the robot it was started with, drawn from its own meshes."""

from __future__ import annotations

import numpy as np
import pytest
from browser import wait_for

from app.errors import TrackError
from app.live.server import LiveServer, LiveSettings, free_port
from app.paths import shipped_tracks

pytestmark = pytest.mark.serial  # a live server in realtime, a network: the realtime lane (scripts/test.sh)


@pytest.fixture(scope="module")
def g1(tmp_path_factory):
    server = LiveServer(LiveSettings(robot="g1"), port=free_port(), record_dir=tmp_path_factory.mktemp("rec")).start()
    wait_for(lambda: server.app.loop.snapshot is not None and server.app.loop.snapshot.t > 0.3, 60, "the G1 to run")
    yield server
    server.stop()


def test_the_page_draws_the_robots_own_meshes(g1):
    sim = g1.app.loop.session.sim
    assert g1.app.loop.session.cfg.robot == "g1" and sim.robot.name == "g1"
    drawn = {m.name for m in g1.ui._meshes}
    assert {"pelvis", "left_ankle_roll_link", "right_ankle_roll_link", "torso_link"} <= drawn, sorted(drawn)
    assert sum(len(m.faces) for m in g1.ui._meshes) > 10_000  # the URDF's visual meshes (merged), not boxes


def test_the_gizmos_sit_on_its_soles_and_the_footprint_is_its_own(g1):
    sim = g1.app.loop.session.sim
    for side in ("l", "r"):
        handle = np.asarray(g1.ui.gizmos.feet[side].move.position)
        assert np.abs(handle - sim.sole_position(side)).max() < 0.01, (side, handle, sim.sole_position(side))
    sole = g1.app.loop.session.description.robot.leg("l").sole  # the G1's 0.17 x 0.05 m, not the biped's
    assert g1.ui.page.sole_half == pytest.approx((sole.length / 2, sole.width / 2))


def test_it_lists_its_own_tracks_and_refuses_another_robots_file_in_one_line(g1):
    listed = {n.removeprefix("track: ") for n in g1.ui.page.recordings()}
    assert listed == {p.stem for p in shipped_tracks("g1").glob("*.mcap")}
    with pytest.raises(TrackError) as err:
        g1.app.start_replay(shipped_tracks("biped") / "walk_forward_6.mcap")
    assert "\n" not in str(err.value) and "--robot biped" in str(err.value), err.value


def test_a_reset_keeps_the_robot(g1):
    g1.app.reset(LiveSettings(robot="g1", body_rotator=False))
    wait_for(lambda: not g1.app.loop.session.cfg.controller.rotator.enabled, 30, "the reset")
    assert g1.app.loop.session.cfg.robot == "g1" and g1.ui.page.running().robot == "g1"
