"""What a live session is built from (:class:`LiveSettings`), and the page's names for the COM
generators. Shared by the app and the page; imports neither."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from app.errors import UnknownChoiceError
from app.robots import DEFAULT_ROBOT, available_robots
from app.session.loop import SessionConfig
from app.sim.terrain import TERRAINS
from controller import ControllerConfig
from controller.model import ModelErrors

COM_GENERATORS = {"com_shifter": "COM shifter (paper)", "preview": "preview control, N = 240"}
CONFIGS = ("default", "paper")
SPEEDS = (0.25, 4.0)  # a replay's speed range (a live session always runs at 1x)


@dataclass(frozen=True)
class LiveSettings:
    """What a live session is built from; changing any of it restarts the robot."""

    terrain: str = "flat"
    config: str = "default"  # "default" or "paper"
    seed: int = 0
    model_errors: bool = True
    body_rotator: bool = True
    com_generator: str = "com_shifter"
    robot: str = DEFAULT_ROBOT  # a description in assets/robots/ (fixed for a server: its page draws it)

    def check(self) -> LiveSettings:
        """These settings, or :class:`UnknownChoiceError` naming the choices of a field outside them."""
        for name, value, choices in (
            ("terrain", self.terrain, tuple(TERRAINS)),
            ("configuration", self.config, CONFIGS),
            ("COM generator", self.com_generator, tuple(COM_GENERATORS)),
            ("robot", self.robot, tuple(available_robots())),
        ):
            if value not in choices:
                raise UnknownChoiceError(f"unknown {name} {value!r}: choose one of {', '.join(choices)}")
        if not all(isinstance(v, bool) for v in (self.model_errors, self.body_rotator)):
            raise UnknownChoiceError("model errors and body rotator are on or off (true or false)")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise UnknownChoiceError(f"the seed is a whole number, not {self.seed!r}")
        return self

    def session_config(self) -> SessionConfig:
        ctl = ControllerConfig.paper() if self.config == "paper" else ControllerConfig.default()
        ctl = ctl.with_(
            rotator=dataclasses.replace(ctl.rotator, enabled=self.body_rotator),
            com_generator=self.com_generator,
            preview_n=240,
        )
        cfg = SessionConfig.seeded(ctl, self.seed, self.terrain, self.robot)
        return cfg if self.model_errors else dataclasses.replace(cfg, model_errors=ModelErrors.off())

    @classmethod
    def of_session(cls, cfg: SessionConfig) -> LiveSettings:
        """What the page's settings show of a session built otherwise (a replay, with its
        own configuration): its terrain, body rotator, COM generator and model errors."""
        return cls(
            terrain=cfg.sim.terrain or "flat",
            seed=cfg.sim.seed,
            model_errors=cfg.model_errors.seed is not None,
            body_rotator=cfg.controller.rotator.enabled,
            com_generator=cfg.controller.com_generator,
            robot=cfg.robot,
        )
