"""``biped-teleop device spacemouse``: a 3Dconnexion SpaceMouse through ``pyspacemouse``.

Translation moves the selected pointer (full deflection: ``SPEED`` m/s), twist turns it,
the first button switches feet and the second lifts or puts down the selected pointer.
``pyspacemouse`` is an optional extra (``pip install pyspacemouse``, with ``libhidapi`` and a
udev rule for ``hidraw`` on Linux); without it, or without a device, the command says which
and exits non-zero.
"""

from __future__ import annotations

import importlib
import time

from app.devices.link import DeviceLink
from app.devices.pad import PointerPad
from app.errors import AppError

SPEED = 0.25  # [m/s] at full deflection
TURN_SPEED = 1.0  # [rad/s] at full twist
DEADBAND = 0.08  # deflections below this (of 1) are noise
RATE_HZ = 50.0  # pointer messages a second


class SpaceMouseError(AppError):
    """No pyspacemouse, or no SpaceMouse."""


def open_spacemouse():
    """The ``pyspacemouse`` module with a device open, or :class:`SpaceMouseError` saying what is missing."""
    try:
        psm = importlib.import_module("pyspacemouse")
    except ImportError as exc:
        raise SpaceMouseError(
            f"device spacemouse needs the optional package pyspacemouse ({exc.__class__.__name__}: {exc}); "
            "install it with `pip install pyspacemouse` (and libhidapi), or use `biped-teleop device keyboard`"
        ) from None
    try:
        ok = psm.open()
    except Exception as exc:  # hidapi missing, permissions
        raise SpaceMouseError(
            f"cannot open a SpaceMouse: {exc.__class__.__name__}: {exc} (libhidapi? udev rule?)"
        ) from None
    if not ok:
        raise SpaceMouseError("no SpaceMouse found: plug one in (and check the hidraw permissions)")
    return psm


def _dead(v: float) -> float:
    return 0.0 if abs(v) < DEADBAND else (v - DEADBAND * (1 if v > 0 else -1)) / (1 - DEADBAND)


class SpaceMouseMapper:
    """SpaceMouse readings to pointer-pad actions (pure logic, testable without a device)."""

    def __init__(self, pad: PointerPad) -> None:
        self.pad = pad
        self._buttons: list[int] = []

    def apply(self, state, dt: float) -> None:
        """One reading: ``state.x, .y, .z`` in [-1, 1] (x right, y forward, z up on the
        device), ``state.yaw`` (twist) and ``state.buttons`` (or ``.button``)."""
        dx, dy, dz = _dead(state.y), -_dead(state.x), _dead(state.z)
        if dx or dy or dz:
            self.pad.move(dx * SPEED * dt, dy * SPEED * dt, dz * SPEED * dt)
        yaw = _dead(getattr(state, "yaw", 0.0))
        if yaw:
            self.pad.turn(-yaw * TURN_SPEED * dt)
        buttons = list(getattr(state, "buttons", None) or getattr(state, "button", None) or [])
        pressed = [b and not (i < len(self._buttons) and self._buttons[i]) for i, b in enumerate(buttons)]
        self._buttons = buttons
        if len(pressed) > 0 and pressed[0]:
            self.pad.switch()
        if len(pressed) > 1 and pressed[1]:
            self.pad.toggle_raise()


def run_spacemouse(link: DeviceLink, psm, wait_s: float = 30.0, print_fn=print) -> int:
    """Drive the pointers with ``psm`` (from :func:`open_spacemouse`) until Ctrl-C."""
    state = link.wait_for_state(wait_s)
    if state is None:
        raise AppError(f"no {link.prefix}/state after {wait_s:g} s: start biped-teleop serve, or check --connect")
    mapper = SpaceMouseMapper(PointerPad.from_state(state))
    print_fn(f"SpaceMouse drives the {mapper.pad.selected} pointer as device {link.name}; Ctrl-C quits")
    last = time.monotonic()
    next_send = last
    try:
        while True:
            reading = psm.read()  # one HID report per call: read in a tight loop, or old reports linger
            now = time.monotonic()
            if reading is not None:
                mapper.apply(reading, min(now - last, 0.05))
            last = now
            if now >= next_send:
                for side, (pos, yaw) in mapper.pad.messages().items():
                    link.send(side, pos, yaw)
                next_send = now + 1.0 / RATE_HZ
            time.sleep(0.001)
    except KeyboardInterrupt:
        return 0
    finally:
        close = getattr(psm, "close", None)
        if close is not None:
            close()
