"""The one simulation loop: simulation, controller and a pointer source, on simulation time.

A headless replay, the browser and a Zenoh device feed all drive the same :class:`Session`
through a :class:`~app.session.sources.PointerSource`. The session knows no file format and
no transport, and never reads the wall clock; a realtime server only decides *when* to call
``tick``.

Pushes (:mod:`app.session.pushes`) come from the source's ``poll_pushes`` when it has one:
each acts on the robot's base body (MuJoCo's ``xfrc_applied``, at its centre of mass) over
the control periods whose start lies in ``[t, t + duration)`` of simulation time, and
:attr:`Session.pushes` keeps every push applied, in order, for a recorder's ``/push``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from app.robots import DEFAULT_ROBOT, load_robot
from app.robots.sizes import robot_dimensions
from app.session.metrics import RunMetrics, convex_hull_xy
from app.session.pushes import Push
from app.session.sources import PointerSource
from app.sim.simulation import SimConfig, Simulation
from controller import Controller, ControllerConfig
from controller.model import ModelErrors, RobotModel
from controller.modes import Mode
from controller.output import ControlOutput
from controller.rotations import wrap_angle
from controller.sensors import SensorReading

SOLE_CONTACT_N = 20.0  # a sole carrying more than this [N] is part of the support polygon
NO_FORCE = (0.0, 0.0, 0.0)
ZMP_MIN_LOAD_N = 100.0  # below this total load (a bounce) the cells' ZMP is noise, not measured


@dataclass(frozen=True)
class SessionConfig:
    """Everything that defines a run: the robot (a description's name, ``assets/robots/``),
    controller, simulation and model-error settings. The controller's size-tied parameters
    are set for the robot by :meth:`sized` (a :class:`Session` does it when they are not)."""

    controller: ControllerConfig = field(default_factory=ControllerConfig.default)
    sim: SimConfig = field(default_factory=SimConfig)
    model_errors: ModelErrors = field(default_factory=ModelErrors)
    robot: str = DEFAULT_ROBOT

    @classmethod
    def seeded(
        cls, controller: ControllerConfig, seed: int = 0, terrain: str | None = None, robot: str = DEFAULT_ROBOT
    ) -> SessionConfig:
        """One seed for both the sensor noise and the model errors; ``terrain`` None: the
        track's own (``app.replay.replay.session_from_track``), else flat."""
        return cls(controller, SimConfig(terrain=terrain, seed=seed), ModelErrors(seed=seed), robot).sized()

    def sized(self) -> SessionConfig:
        """This configuration with the controller sized for the robot
        (:meth:`ControllerConfig.sized_for`; unchanged when it already is)."""
        if self.controller.robot == self.robot:
            return self
        body = robot_dimensions(self.robot)
        return dataclasses.replace(self, controller=self.controller.sized_for(body, self.robot))


class Session:
    """Simulation + controller + pointer source, advanced one control period per ``tick``."""

    def __init__(self, source: PointerSource, cfg: SessionConfig | None = None) -> None:
        self.cfg = (cfg or SessionConfig()).sized()
        self.description = load_robot(self.cfg.robot)
        self.sim = Simulation(self.cfg.sim, self.description)
        self.robot = RobotModel(self.description.robot, self.cfg.model_errors)
        self.controller = Controller(self.robot, self.cfg.controller)
        self.source = source
        self.metrics = RunMetrics()
        self.listeners: list[Callable[[Session, ControlOutput], None]] = []
        self.reading: SensorReading | None = None  # what the controller read at the last tick
        self._block_names = {b.name for b in self.sim.blocks}
        self._swing_yaw_ref = 0.0  # the controller's last swing heading reference [rad]
        self.pushes: list[Push] = []  # every push applied so far, in order of its start
        self._acting: list[Push] = []  # the pushes not over yet
        self._force = NO_FORCE  # on the base body now [N]
        self._block_top = {self.sim.model.geom(b.name).id: 2.0 * b.half[2] for b in self.sim.blocks}

    @property
    def time(self) -> float:
        return self.sim.time

    def tick(self) -> ControlOutput:
        """Read sensors and pointers, run the controller, advance the physics 5 ms."""
        sim, ctl = self.sim, self.controller
        yaws = self.source.poll_yaw(sim.time) if hasattr(self.source, "poll_yaw") else {}
        for side, p in self.source.poll(sim.time).items():
            ctl.set_pointer(side, p, yaws.get(side))
        self._push(sim.time)
        prev_mode = ctl.mode
        reading = self.reading = sim.sensors()
        loaded = {side: sim.mean_normal_force(side) > SOLE_CONTACT_N for side in ("l", "r")}
        support = self._support(reading, loaded)  # at the instant the controller senses
        out = ctl.step(reading)
        sim.step(out.u)
        self._measure(out, prev_mode, *support, loaded)
        for fn in self.listeners:
            fn(self, out)
        return out

    @property
    def push_force(self) -> tuple[float, float, float]:
        """The force [N] (world frame) on the base body over the current control period."""
        return self._force

    def _push(self, t: float) -> None:
        """Take the pushes that start now and set the base body's applied force for this period."""
        poll = getattr(self.source, "poll_pushes", None)
        new = poll(t) if poll is not None else ()
        if new:
            self.pushes.extend(new)
            self._acting.extend(new)
        if not self._acting and self._force == NO_FORCE:
            return
        self._acting = [p for p in self._acting if p.t + p.duration - 1e-9 > t]
        fx = fy = fz = 0.0
        for p in self._acting:
            if p.active(t):
                fx, fy, fz = fx + p.force[0], fy + p.force[1], fz + p.force[2]
        if (fx, fy, fz) != self._force:
            self._force = (fx, fy, fz)
            self.sim.data.xfrc_applied[self.sim.base_body, :3] = self._force

    def run_until(
        self,
        t_end: float,
        stop_after_fall: float | None = 0.5,
        progress: Callable[[float, float], None] | None = None,
    ) -> None:
        """Tick until simulation time ``t_end`` (or ``stop_after_fall`` s after a fall);
        ``progress(t, t_end)`` is called once a simulated second."""
        next_report = self.sim.time
        while self.sim.time < t_end - 1e-9:
            self.tick()
            m = self.metrics
            if m.fell and stop_after_fall is not None and self.sim.time >= m.fall_time_s + stop_after_fall:
                break
            if progress is not None and self.sim.time >= next_report:
                progress(self.sim.time, t_end)
                next_report += 1.0

    def _support(self, reading: SensorReading, loaded: dict[str, bool]) -> tuple[list | None, np.ndarray | None]:
        """True support polygon (the ``loaded`` soles: mean force over the last period above
        ``SOLE_CONTACT_N``) and the load-cell ZMP placed with the true cell positions, so
        the margin measures the sensors against the real feet, not the estimator's drift."""
        left, right = loaded["l"], loaded["r"]
        if not (left or right):
            return None, None
        sides = ("l", "r") if left and right else ("l",) if left else ("r",)
        pts = self.sim.cell_xy_view(sides)
        if len(sides) == 1:
            forces = reading.cells_left if left else reading.cells_right
            f0, f1, f2, f3 = forces.tolist()
            total = f0 + f1 + f2 + f3  # numpy's sum of fewer than 8 items: in order
        else:
            forces = np.concatenate([reading.cells_left, reading.cells_right])
            total = forces.sum()
        zmp = forces.dot(pts) / total if total > ZMP_MIN_LOAD_N else None  # .dot: the values of @
        return convex_hull_xy(pts.tolist()), zmp

    RISER_DEPTH = 0.005  # a sole contact this far [m] below a block's top is on its side (a riser, an edge)

    def _riser_contacts(self, pairs: list[list[int]]) -> int:
        """Soles touching a block below its top face: a toe or heel struck a riser or an edge."""
        sim, top = self.sim, self._block_top
        soles = set(sim.sole_geom.values())
        hit, pos = 0, None
        for i, (g1, g2) in enumerate(pairs):
            block = g1 if g1 in top else g2 if g2 in top else None
            if block is not None and (g2 if block == g1 else g1) in soles:
                pos = sim.data.contact.pos if pos is None else pos
                hit += bool(pos[i][2] < top[block] - self.RISER_DEPTH)
        return hit

    def _measure(
        self,
        out: ControlOutput,
        prev_mode: Mode,
        poly: list | None,
        zmp: np.ndarray | None,
        loaded: dict[str, bool],
    ) -> None:
        """Falls, support margin, single-support ZMP error, obstacle contacts, landings, and
        where the soles and the torso's heading are."""
        sim, m = self.sim, self.metrics
        pairs = sim.contact_pairs()
        foreign = sim.foreign_contacts(pairs)
        if foreign and not m.fell:
            self.controller.declare_fall("a link other than the soles touched the ground")
            m.record_fall(sim.time, f"contact {foreign[0][0]}/{foreign[0][1]}")
        elif out.fell and not m.fell:
            m.record_fall(sim.time, "torso tilt or COM height beyond the fall limits")
        hits = risers = 0
        if self._block_names:
            hits = sum(bool(sim.sole_touches(s, pairs) & self._block_names) for s in ("l", "r"))
            risers = self._riser_contacts(pairs)
        m.update(
            out, poly, zmp, hits, single_support=prev_mode.single and out.mode.single and not loaded[out.mode.other]
        )
        m.sole_riser_contacts += risers
        if out.event in ("e_SDL", "e_SDR") and prev_mode.single:
            side = prev_mode.other
            target = self.controller.pointer[side]
            if target is not None:
                m.record_landing(float(np.linalg.norm(sim.sole_position(side)[:2] - target[:2])))
                # the heading asked for (the pointer's yaw, else the one the controller held)
                asked = self.controller.pointer_yaw[side]
                asked = self._swing_yaw_ref if asked is None else asked
                m.record_landing_yaw(wrap_angle(sim.heading(sim.sole_site[side]) - asked))
        if out.mode.single:
            self._swing_yaw_ref = out.yaw_s_ref
        m.record_pose(sim.sole_position("l"), sim.sole_position("r"), sim.heading(sim.imu_site))
