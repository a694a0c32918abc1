"""``biped-teleop device keyboard``: the pointers from a terminal (curses), for people without a 3D mouse.

Keys: Tab (or l / r) selects the foot; arrows or w a s d move it (forward, left, back,
right, 2 cm); PgUp / PgDn or + / - raise and lower it 1 cm; space lifts it 6 cm or puts it
down (pressing 2 cm into the ground, which lands a swing foot); q / e turn it (5 degrees);
0 puts the selected pointer back on its foot; Esc or x quits. The screen shows the robot's
mode and status from ``PREFIX/state``. Both pointers are published at 20 Hz.
"""

from __future__ import annotations

import curses
import math
import os
import time

from app.devices.link import DeviceLink
from app.devices.pad import STEP, STEP_YAW, STEP_Z, PointerPad
from app.errors import AppError
from app.session.pointers import SIDE_NAME

RATE_HZ = 20.0
NO_STATE = 3  # _main gave up waiting for the state
HELP = (
    "Tab/l/r: foot   arrows, w a s d: move   PgUp/PgDn, +/-: up/down",
    "space: lift/put down   q/e: turn   0: back onto the foot   Esc/x: quit",
)


def apply_key(pad: PointerPad, key: int | str, state: dict | None = None) -> bool:
    """Apply one key to ``pad``; False for quit."""
    k = key if isinstance(key, str) else (chr(key) if 0 <= key < 256 else key)
    moves = {
        curses.KEY_UP: (STEP, 0, 0),
        "w": (STEP, 0, 0),
        curses.KEY_DOWN: (-STEP, 0, 0),
        "s": (-STEP, 0, 0),
        curses.KEY_LEFT: (0, STEP, 0),
        "a": (0, STEP, 0),
        curses.KEY_RIGHT: (0, -STEP, 0),
        "d": (0, -STEP, 0),
        curses.KEY_PPAGE: (0, 0, STEP_Z),
        "+": (0, 0, STEP_Z),
        "=": (0, 0, STEP_Z),
        curses.KEY_NPAGE: (0, 0, -STEP_Z),
        "-": (0, 0, -STEP_Z),
    }
    if k in ("\x1b", "x", "X"):
        return False
    if k in moves:
        pad.move(*moves[k])
    elif k == "\t":
        pad.switch()
    elif k in ("l", "r"):
        pad.select(k)
    elif k == " ":
        pad.toggle_raise()
    elif k == "q":
        pad.turn(STEP_YAW)
    elif k == "e":
        pad.turn(-STEP_YAW)
    elif k == "0" and state is not None:
        side = pad.selected
        fresh = PointerPad.from_state(state)
        pad.position[side], pad.ground[side], pad.raised[side] = fresh.position[side], fresh.ground[side], False
    return True


def _fmt(v) -> str:
    return "-" if v is None else "(" + ", ".join(f"{float(x):+.3f}" for x in v) + ")"


def _draw(scr, link: DeviceLink, pad: PointerPad | None, state: dict | None) -> None:
    scr.erase()
    age = link.state_age()
    lines = [f"biped-teleop keyboard device '{link.name}' -> {', '.join(link.connect) or 'config'}  [{link.prefix}]"]
    if state is None:
        lines.append(f"waiting for {link.prefix}/state (is biped-teleop serve running?)")
    else:
        stale = age is not None and age > 1.0
        lines.append(
            f"mode {state['mode']}  t {state['t']:.2f} s  {'FALLEN ' if state.get('fallen') else ''}"
            f"{f'(no state for {age:.0f} s) ' if stale else ''}{state.get('status', '')}"
        )
        pointers = state.get("pointers", {})
        for side, name in SIDE_NAME.items():
            own = pointers.get(name, {}).get("source", "?")
            mine = pad is not None and pad.selected == side
            pos, yaw = (pad.position[side], pad.yaw[side]) if pad is not None else (None, 0.0)
            lines.append(
                f"{'>' if mine else ' '} {name:5s} by {own:18s} pointer {_fmt(pos)} {math.degrees(yaw):+4.0f} deg"
                f"  foot {_fmt(state['feet'][name])}"
            )
        rej = state.get("rejected") or {}
        if rej:
            lines.append("refused: " + ", ".join(f"{k} {v}" for k, v in sorted(rej.items())))
    lines += ["", *HELP]
    h, w = scr.getmaxyx()
    for i, line in enumerate(lines[: h - 1]):
        scr.addnstr(i, 0, line, w - 1)
    scr.refresh()


def run_keyboard(link: DeviceLink, wait_s: float = 30.0) -> int:
    """The curses client; returns the exit code."""
    if not os.isatty(0) or not os.isatty(1):
        raise AppError("device keyboard needs a terminal (run it in a terminal, not through a pipe)")
    os.environ.setdefault("ESCDELAY", "25")
    rc = curses.wrapper(_main, link, wait_s)
    if rc == NO_STATE:
        raise AppError(f"no {link.prefix}/state after {wait_s:g} s: start biped-teleop serve, or check --connect")
    return rc


def _main(scr, link: DeviceLink, wait_s: float) -> int:
    curses.curs_set(0)
    scr.keypad(True)
    scr.timeout(int(1000 / RATE_HZ))
    pad: PointerPad | None = None
    deadline = time.monotonic() + wait_s
    next_send = time.monotonic()
    while True:
        state = link.state()
        if pad is None and state is not None:
            pad = PointerPad.from_state(state)
        if pad is None and time.monotonic() > deadline:
            return NO_STATE
        _draw(scr, link, pad, state)
        key = scr.getch()
        if key != -1 and pad is not None and not apply_key(pad, key, state):
            return 0
        if key in (27, ord("x")) and pad is None:
            return 0
        now = time.monotonic()
        if pad is not None and (key != -1 or now >= next_send):
            for side, (pos, yaw) in pad.messages().items():
                link.send(side, pos, yaw)
            next_send = now + 1.0 / RATE_HZ
