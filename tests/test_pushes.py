"""Pushes (issue 18): a force on the robot's base for a while, from a track's ``/push``
channel or the live mailbox, applied by the session on simulation time, recorded in
``/push`` so that a recorded push replays bit for bit; and their validation."""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pytest

from app.recorder.recorder import Recorder
from app.replay.loading import load_recording
from app.replay.verify import replay_file
from app.session.capture import catching_step
from app.session.loop import Session, SessionConfig
from app.session.pointers import parse_pointer
from app.session.pushes import PUSH_TOPIC, InvalidPush, Push, parse_push
from app.session.sources import PointerMailbox, SampleSource
from app.tracks.builder import TrackBuilder
from app.tracks.mcap_reader import read_mcap
from controller import ControllerConfig

CFG = SessionConfig.seeded(ControllerConfig.default(), 0, "flat")


def _com_velocity(s: Session) -> np.ndarray:
    """The true COM velocity (x, y) [m/s] of the whole robot, from MuJoCo."""
    sim = s.sim
    mujoco.mj_subtreeVel(sim.model, sim.data)  # the root's subtree: the whole robot
    return sim.data.subtree_linvel[sim.base_body][:2].copy()


def test_a_push_acts_on_the_base_for_its_duration_and_moves_the_com_by_its_impulse() -> None:
    b = TrackBuilder().hold(1.0).push((150.0, 0.0, 0.0), 0.1).hold(1.5)
    s = Session(SampleSource(b.samples, b.pushes), CFG)
    applied = []
    s.listeners.append(lambda ss, out: applied.append((round(out.t, 3), ss.push_force[0])))
    s.run_until(1.0)
    v0 = _com_velocity(s)
    s.run_until(1.1)
    dv = _com_velocity(s) - v0
    s.run_until(b.t)
    on = [t for t, f in applied if f == 150.0]
    assert on[0] == 1.0 and len(on) == 20  # 20 control periods of 5 ms from its start
    assert s.sim.data.xfrc_applied[s.sim.base_body].tolist() == [0.0] * 6  # and then nothing
    mass = float(s.sim.model.body_subtreemass[s.sim.base_body])
    assert 0.3 * 15.0 / mass < dv[0] < 15.0 / mass  # 15 N s, less what the feet hold back (58 % left)
    assert abs(dv[1]) < 0.1 * 15.0 / mass
    assert not s.metrics.fell and s.pushes == b.pushes


def test_a_recorded_live_push_replays_bit_for_bit(tmp_path) -> None:
    """A push from the mailbox (the page or a device) with a force no decimal rounding keeps,
    during a step: the recording's ``/push`` holds it at its tick and ``--verify`` replays it
    bit for bit; without the channel the replay diverges."""
    track = TrackBuilder().hold(0.3).step("r", 0.1, -0.16, wait=0.6, pause=0.6).samples
    t_sim = [0.0]
    mailbox = PointerMailbox(clock=lambda: t_sim[0])
    session = Session(mailbox, CFG)
    path = tmp_path / "push.mcap"
    rec = Recorder(session, path)
    session.listeners.append(rec)
    i, pushed = 0, False
    while session.time < track[-1].t + 0.3:
        t_sim[0] = session.time
        while i < len(track) and track[i].t <= session.time + 1e-9:
            x = track[i]
            mailbox.offer(x.side, parse_pointer(json.dumps({"position": list(x.position)})), "browser")
            i += 1
        if not pushed and session.time >= 1.2:  # the right foot in the air
            pushed = True
            mailbox.offer_push(Push((40.0 / 3.0, -100.0 / 7.0, 0.1), 0.0731), "browser")
        session.tick()
    rec.close()
    assert len(session.pushes) == 1 and 1.2 <= session.pushes[0].t < 1.21
    pushes = read_mcap(path, {PUSH_TOPIC}).messages[PUSH_TOPIC]
    assert len(pushes) == 1 and parse_push(pushes[0][1]).force == (40.0 / 3.0, -100.0 / 7.0, 0.1)
    summary = replay_file(path, verify=True)
    assert summary["verified"] is True, summary.get("divergence")
    # the same pointers, configuration and length without the push: another run
    cfg, source, _ = load_recording(path)
    plain = Session(SampleSource([x for side in ("l", "r") for x in source.samples[side]]), cfg)
    plain.run_until(session.time - 1e-6)
    assert plain.sim.state_sha256() != summary["final_state_sha256"] == session.sim.state_sha256()


def test_a_push_pressed_just_before_a_reset_never_reaches_the_new_robot() -> None:
    mailbox = PointerMailbox(clock=lambda: 0.0)
    mailbox.offer_push(Push((0.0, 300.0, 0.0), 0.1), "browser")
    mailbox.clear()  # what a reset does between two ticks (app/live/live_app.py)
    session = Session(mailbox)
    session.run_until(0.2)
    assert session.pushes == [] and session.push_force == (0.0, 0.0, 0.0)
    mailbox.offer_push(Push((0.0, 300.0, 0.0), 0.1), "browser")  # after it: applied at the next tick
    session.tick()
    assert len(session.pushes) == 1 and session.push_force == (0.0, 300.0, 0.0)


@pytest.mark.parametrize(
    ("message", "says"),
    [
        (b"{not json", "not JSON"),
        ({"force": [1, 2]}, 'needs "force"'),
        ({"force": [1, 2], "duration": 0.1}, "three finite numbers"),
        ({"force": [1, "a", 2], "duration": 0.1}, "three finite numbers"),
        ({"force": [1e9, 0, 0], "duration": 0.1}, "over 2000 N"),
        ({"force": [100, 0, 0], "duration": 0}, "must be in (0, 2] s"),
        ({"force": [100, 0, 0], "duration": 5}, "must be in (0, 2] s"),
        ({"force": [100, 0, 0], "duration": True}, "a number of seconds"),
        (b"x" * 2000, "over 1024"),
    ],
)
def test_a_bad_push_is_refused_with_a_reason(message, says) -> None:
    with pytest.raises(InvalidPush) as exc:
        parse_push(message if isinstance(message, bytes) else json.dumps(message))
    assert says in str(exc.value)


# ------------------------------------------------------------------ the capture point and the catching step


def _feet(half: float = 0.16) -> dict[str, np.ndarray]:
    return {"l": np.array([0.0, half, 0.0]), "r": np.array([0.0, -half, 0.0])}


def test_the_catching_step_goes_with_the_foot_on_the_side_the_capture_point_left_toward() -> None:
    yaw = {"l": 0.0, "r": 0.0}
    left = catching_step(np.array([0.02, 0.40]), _feet(), yaw, 0.16)
    assert left.side == "l" and left.position[1] > 0.40 and abs(left.position[0] - 0.02) < 0.01
    right = catching_step(np.array([0.0, -0.35]), _feet(), yaw, 0.16)
    assert right.side == "r" and right.position[1] < -0.35
    ahead = catching_step(np.array([0.30, 0.05]), _feet(), yaw, 0.16)  # straight ahead: the further foot
    assert ahead.side == "r" and ahead.position[0] > 0.30
    assert ahead.position[1] <= 0.16 - 2 * 0.16 + 1e-9  # never across the other sole: a stance width beside it
    far = catching_step(np.array([2.0, 0.0]), _feet(), yaw, 0.16)
    assert np.linalg.norm(np.subtract(far.position, _feet()[far.side][:2])) == pytest.approx(0.45)  # within reach
    turned = catching_step(np.array([0.0, 0.4]), _feet(), {"l": 0.3, "r": 0.3}, 0.16)
    assert turned.yaw == 0.3  # it keeps its heading
    for xi in ([0.30, 0.05], [0.0, -0.35], [-0.3, 0.0]):  # in single support the lifted foot steps, wherever
        assert catching_step(np.array(xi), _feet(), yaw, 0.16, swing="l").side == "l"


def test_the_capture_point_leaves_the_feet_under_a_push_and_the_state_says_where_to_step() -> None:
    from app.live.runner import LiveLoop
    from app.live.ui import catch_text
    from app.live.zenoh_state import state_message

    b = TrackBuilder().hold(1.0).push((0.0, 1000.0, 0.0), 0.1).hold(1.0)  # 100 N s: beyond any step
    s = Session(SampleSource(b.samples, b.pushes), CFG)
    loop = LiveLoop(s)
    assert loop.snapshot.capture.step is None and loop.snapshot.capture.margin > 0.1  # standing: well inside
    outside = None
    while s.time < 1.6 and outside is None:
        loop._tick(0.0)
        c = loop.snapshot.capture
        if c.step is not None:
            outside = loop.snapshot
    assert outside is not None and outside.capture.margin < 0.0 and outside.capture.step.side == "l"
    assert outside.push_force == (0.0, 1000.0, 0.0) or outside.t > 1.1
    msg = state_message(outside, {}, {}, {})
    assert msg["capture"]["step"]["side"] == "left" and msg["capture"]["margin_m"] < 0.0
    assert "Step the left foot" in catch_text(outside)


@pytest.mark.parametrize(
    ("direction", "force", "seed"),
    [("forward", 250.0, 0), ("forward", 250.0, 3), ("back", 250.0, 1), ("back", 250.0, 4), ("left", 550.0, 2)],
)
def test_a_push_noticed_by_the_com_velocity_is_withstood_where_the_shifter_alone_falls(direction, force, seed) -> None:
    """``Deviations.push_velocity_band``: standing, a 0.1 s push of 25 N s ahead or back (55
    N s left) throws the robot whose COM shifter runs on its own v_Gd alone, and not once
    (37) follows the COM's velocity the push changed."""
    from app.push_limits import trial

    cfg = SessionConfig.seeded(ControllerConfig.default(), seed, "flat")
    assert cfg.controller.dev.push_velocity_band == pytest.approx(0.25, abs=0.001)
    assert trial("double", direction, force, 0.1, cfg).withstood
    off = dataclasses.replace(cfg, controller=cfg.controller.with_dev(push_velocity_band=None))
    assert not trial("double", direction, force, 0.1, off).withstood


def test_push_limits_brackets_the_largest_push_withstood_and_prints_a_table(capsys) -> None:
    from app.cli import main
    from app.push_limits import format_push_limits, push_limits, trial

    one = {"generators": ("shifter",), "phases": ("double",), "directions": ("left",)}
    r = push_limits(max_force=800.0, resolution=100.0, **one)
    (row,) = r["rows"]
    force = row["impulse_ns"]["left"] / 0.1
    assert 0.0 < force < 800.0 and not row["beyond"]["left"]
    assert trial("double", "left", force, 0.1, CFG).withstood  # what it says it withstood, it withstands
    assert not trial("double", "left", force + 100.0, 0.1, CFG).withstood  # and a little more throws it
    assert "| COM shifter | double support |" in format_push_limits(r)
    assert main(["push-limits", "--directions", "sideways"]) == 2
    assert "unknown direction sideways" in capsys.readouterr().err


class _Operator:
    """Pointers an operator moves between ticks (a pointer source), and one push."""

    def __init__(self, push: Push) -> None:
        self.targets = {"l": np.array([0.0, 0.16, 0.0]), "r": np.array([0.0, -0.16, 0.0])}
        self.pending = [push]

    def poll(self, t: float) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self.targets.items()}

    def poll_yaw(self, t: float) -> dict[str, float | None]:
        return {}

    def poll_pushes(self, t: float) -> list[Push]:
        due = [p for p in self.pending if p.t <= t + 1e-9]
        self.pending = [p for p in self.pending if p.t > t + 1e-9]
        return due


def _catching_step(cfg: SessionConfig, force: tuple[float, float, float], until: float | None = None):
    """Standing, a 0.1 s push at 1.5 s; the operator sees the footprint the page shows
    (``LiveLoop``'s snapshot), reacts 0.15 s later and carries that foot to it in 0.2 s
    (lifted 5 cm on the way), then lowers it 3 cm under the floor. Runs to the
    touchdown (``until`` None) or to ``until`` [s]. Returns the time the footprint showed, the
    time of the lift-off, of the touchdown and the capture point's margin [m] against both
    soles then (None: not reached), when the robot fell (None: it did not) and the soles'
    largest tilt [rad] at the end."""
    from app.live.runner import LiveLoop

    op = _Operator(Push(force, 0.1, 1.5))
    s = Session(op, cfg)
    loop, out, reaction, carry = LiveLoop(s), [None], 0.15, 0.2
    s.listeners.append(lambda ss, o: out.__setitem__(0, o))
    seen = plan = lift = landed = None
    while s.time < (3.5 if until is None else until) and not s.metrics.fell and (landed is None or until is not None):
        loop._tick(0.0)
        c, o = loop.snapshot.capture, out[0]
        if seen is None and c.step is not None and s.time >= 1.5:
            seen = (s.time, c.step)
        if seen is not None and plan is None and s.time >= seen[0] + reaction:
            plan = (s.time, seen[1].side, op.targets[seen[1].side].copy(), np.array([*seen[1].position, 0.0]))
        if plan is not None:
            t0, side, start, goal = plan
            f = min(1.0, (s.time - t0) / carry)
            x, y, _ = start + (goal - start) * f
            op.targets[side] = np.array([x, y, 0.05 * min(1.0, 4.0 * f) if f < 1.0 else -0.03])
            if lift is None and o.mode.single:
                lift = s.time
            if landed is None and o.event in ("e_SDL", "e_SDR"):
                landed = (s.time, c.margin)  # the capture point against both soles now
    fell_at = s.time if s.metrics.fell else None
    d = s.sim.data
    tilt = max(float(np.arccos(np.clip(d.site_xmat[s.sim.sole_site[k]][8], -1.0, 1.0))) for k in ("l", "r"))
    return seen and seen[0], lift, landed, fell_at, tilt


@pytest.mark.parametrize(("force", "seed"), [((350.0, 0.0, 0.0), 0), ((-350.0, 0.0, 0.0), 1)])
def test_a_catching_step_lifts_at_once_and_lands_with_the_capture_point_inside_the_new_stance(force, seed) -> None:
    """``Deviations.catch_lift`` and ``catch_swing``: standing, a 35 N s push ahead or back
    (beyond the double-support limit, 29.3 / 28.1 N s) throws the robot whatever it does;
    an operator who steps to the footprint shown 0.15 s after it appears, carrying the foot
    there in 0.2 s, gets a lift within 0.05 s of raising the pointer and a touchdown with the
    capture point back inside the soles. Without the two rules the transfer waits for a ZMP
    the fall holds at the toes (or heels) and the foot never lands before the fall."""
    cfg = SessionConfig.seeded(ControllerConfig.default(), seed, "flat")
    seen, lift, landed, _, _ = _catching_step(cfg, force)
    assert seen is not None and 1.5 < seen < 1.75  # the footprint shows within 0.25 s of the push
    assert lift is not None and lift - (seen + 0.15) < 0.05
    assert landed is not None and landed[0] - seen < 0.75 and landed[1] > 0.0
    off = dataclasses.replace(cfg, controller=cfg.controller.with_dev(catch_lift=False, catch_swing=False))
    _, _, landed_off, fell_off, _ = _catching_step(off, force)
    assert fell_off is not None and (landed_off is None or landed_off[1] < 0.0)


@pytest.mark.parametrize("seed", [0, 2])
def test_an_operator_who_steps_to_the_footprint_shown_after_a_push_beyond_the_double_support_limit_recovers(seed):
    """Issue 18's goal, with ``Deviations.catch_stance``: standing, pushed 35 N s ahead (beyond
    the double-support limit of 29.3 N s), the operator steps to the footprint the page
    shows (0.15 s to react, 0.2 s to carry the foot there) and the robot stands 3.5 s after
    the push, both soles flat again. Without the rule it falls 1.4-1.5 s after the touchdown:
    D holds the rear sole as it landed, rolled onto its toe, against the one the COM shifter
    takes as fixed, and the two rock on their toes and heels until the robot tips over."""
    cfg = SessionConfig.seeded(ControllerConfig.default(), seed, "flat")
    seen, _, landed, fell, tilt = _catching_step(cfg, (350.0, 0.0, 0.0), until=5.0)
    assert seen is not None and landed is not None and landed[0] - seen < 0.75
    assert fell is None and tilt < 0.02
    off = dataclasses.replace(cfg, controller=cfg.controller.with_dev(catch_stance=False))
    _, _, landed_off, fell_off, _ = _catching_step(off, (350.0, 0.0, 0.0), until=5.0)
    assert landed_off is not None and fell_off is not None
